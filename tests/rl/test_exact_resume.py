"""An exact resume: 4 PPO iterations in one go equal 2, a resume from model_1.pt, and 2 more, bit for bit (CPU).

The resumed runner works on an env in another state (the one that ran the 4 iterations), so every piece of
state the continuation needs must come from the checkpoint: the envs' exact state (robots, episode buffers,
observations, MuJoCo's warm start), the generators (torch, numpy, python, the env's) and the next iteration.
"""

from __future__ import annotations

import torch

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO
from squid.rl.config import ppo_runner_dict
from squid.rl.runner import SquidOnPolicyRunner


def _env():
    """A 2-env go2_flat on the CPU with the task's own noise and randomisation (more state to get right)."""
    from squid.envs.base.legged_robot import LeggedRobot

    cfg = Go2FlatCfg()
    cfg.env.num_envs, cfg.sim.device, cfg.seed = 2, "cpu", 3
    return LeggedRobot(cfg)


def _runner(env, log_dir):
    train = Go2FlatCfgPPO()
    train.runner.num_steps_per_env = 4
    train.algorithm.num_learning_epochs, train.algorithm.num_mini_batches = 2, 2
    train.runner.exact_resume = True
    return SquidOnPolicyRunner(env, ppo_runner_dict(train), log_dir=str(log_dir), device="cpu")


def _assert_same_training_state(a: dict, b: dict) -> None:
    for key in ("actor_state_dict", "critic_state_dict"):
        for name, value in a[key].items():
            assert torch.equal(value, b[key][name]), f"{key}.{name}: max diff {(value - b[key][name]).abs().max()}"
    oa, ob = a["optimizer_state_dict"], b["optimizer_state_dict"]
    assert oa["param_groups"] == ob["param_groups"]
    for k, state in oa["state"].items():
        for name, value in state.items():
            assert torch.equal(value, ob["state"][k][name]), f"optimizer {k}.{name}"


def test_four_iterations_equal_two_then_resume_then_two(tmp_path):
    env_a = _env()
    straight = _runner(env_a, tmp_path / "straight")
    straight.learn(4, init_at_random_ep_len=True)
    first = _runner(_env(), tmp_path / "first")
    first.learn(2, init_at_random_ep_len=True)
    saved = torch.load(tmp_path / "first" / "model_1.pt", weights_only=True)
    assert "exact_env_state" in saved["infos"] and set(saved["infos"]["rng"]) == {"global", "env", "alg"}
    assert "exact_env_state" not in torch.load(tmp_path / "first" / "model_0.pt", weights_only=True)["infos"]

    resumed = _runner(env_a, tmp_path / "resumed")  # env_a is 2 iterations further than the checkpoint
    resumed.load(str(tmp_path / "first" / "model_1.pt"))
    assert resumed.resumed_exactly and resumed.current_learning_iteration == 2
    resumed.learn(2, init_at_random_ep_len=not resumed.resumed_exactly)  # as train.py does
    a = torch.load(tmp_path / "straight" / "model_3.pt", weights_only=True)
    b = torch.load(tmp_path / "resumed" / "model_3.pt", weights_only=True)
    assert a["iter"] == b["iter"] == 3
    _assert_same_training_state(a, b)
    for k, v in a["infos"]["exact_env_state"]["physics"].items():  # and the envs end where they would have
        assert torch.equal(v, b["infos"]["exact_env_state"]["physics"][k]), k


def test_a_release_checkpoint_drops_the_exact_state_but_keeps_the_generators(tmp_path):
    """The exact state serves a resume on the machine that trained; committed checkpoints stay small."""
    from squid.utils.release import release_checkpoint

    runner = _runner(_env(), tmp_path)
    runner.learn(1)
    path = str(tmp_path / "model_0.pt")
    assert "exact_env_state" in torch.load(path, weights_only=True)["infos"]
    before, after = release_checkpoint(path)
    infos = torch.load(path, weights_only=True)["infos"]
    assert after < before and "exact_env_state" not in infos and "rng" in infos and "env_state" in infos
