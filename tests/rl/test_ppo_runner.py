"""PPO on the env through rsl-rl 5.5.1: the runner dict, 2 learning iterations, atomic checkpoints, resume,
and ``squid/scripts/train.py`` end to end in a subprocess with ``SQUID_LOGS_DIR`` moved to a temporary folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from legged_gym_style_configs.go2.go2_config import Go2FlatCfgPPO
from squid.rl.base import NonFiniteLoss
from squid.rl.config import ppo_runner_dict
from squid.rl.runner import SquidOnPolicyRunner
from squid.utils.checkpoint import atomic_torch_save

REPO = Path(__file__).resolve().parents[2]
TRAIN_PY = REPO / "squid" / "scripts" / "train.py"


def _make_runner(env, log_dir=None):
    return SquidOnPolicyRunner(env, ppo_runner_dict(Go2FlatCfgPPO()), log_dir=log_dir, device="cpu")


def _linear_shapes(module):
    return [tuple(m.weight.shape) for m in module.modules() if isinstance(m, torch.nn.Linear)]


def test_the_runner_is_built_as_the_ppo_config_says(env):
    """Every section of the PPO config reaches the rsl-rl objects it describes (sizes, activation, rates, rollout)."""
    cfg = Go2FlatCfgPPO()
    cfg.policy.actor_hidden_dims, cfg.policy.critic_hidden_dims = [32, 16], [24]
    cfg.policy.activation, cfg.policy.init_noise_std = "elu", 0.5
    cfg.algorithm.learning_rate, cfg.runner.num_steps_per_env = 3.0e-4, 5
    d = ppo_runner_dict(cfg)
    json.dumps(d)  # the dict is logged as the run's config: plain values only
    runner = SquidOnPolicyRunner(env, d, log_dir=None, device="cpu")
    policy_dim, critic_dim = env.get_observations()["policy"].shape[-1], env.get_observations()["critic"].shape[-1]
    assert _linear_shapes(runner.alg.actor) == [(32, policy_dim), (16, 32), (env.num_actions, 16)]
    assert _linear_shapes(runner.alg.critic) == [(24, critic_dim), (1, 24)]
    assert any(isinstance(m, torch.nn.ELU) for m in runner.alg.actor.modules())
    assert runner.alg.optimizer.param_groups[0]["lr"] == 3.0e-4
    torch.testing.assert_close(runner.alg.actor.distribution.std_param, torch.full((env.num_actions,), 0.5))
    assert runner.alg.storage.num_transitions_per_env == 5


def test_rsl_rl_runs_two_iterations_and_saves(env, tmp_path):
    runner = _make_runner(env, str(tmp_path))
    # tanh MLPs of the paper, sized from the env's observation groups: policy 48 -> 12 actions, critic 55 -> 1
    assert _linear_shapes(runner.alg.actor)[0] == (512, 48) and _linear_shapes(runner.alg.actor)[-1] == (12, 128)
    assert _linear_shapes(runner.alg.critic)[0] == (512, 55) and _linear_shapes(runner.alg.critic)[-1] == (1, 128)
    assert any(isinstance(m, torch.nn.Tanh) for m in runner.alg.actor.modules())
    before = {k: v.clone() for k, v in runner.alg.actor.state_dict().items()}
    steps_before = env.common_step_counter
    runner.learn(num_learning_iterations=2)
    assert env.common_step_counter - steps_before == 2 * 24
    assert runner.current_learning_iteration == 2  # the next iteration to run
    after = runner.alg.actor.state_dict()
    assert any(not torch.equal(before[k], after[k]) for k in before), "two PPO updates changed no weight"
    assert all(torch.isfinite(v).all() for v in after.values())
    names = sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".pt")
    assert names == ["model_0.pt", "model_1.pt"]
    assert torch.load(tmp_path / "model_1.pt", weights_only=False)["iter"] == 1
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name]


def _small_runner_dict():
    """The Go2 runner dict with a short rollout and one epoch: enough to move weights and optimizer state."""
    train_cfg = Go2FlatCfgPPO()
    train_cfg.runner.num_steps_per_env = 4
    train_cfg.algorithm.num_learning_epochs = 1
    train_cfg.algorithm.num_mini_batches = 1
    return ppo_runner_dict(train_cfg)


@pytest.fixture(scope="module")
def trained(go2_env):
    """A runner after one (short) PPO iteration, as after iteration 7; shared by the checkpoint tests."""
    with torch.inference_mode():
        go2_env.reset_idx(torch.ones(go2_env.num_envs, dtype=torch.bool))
    runner = SquidOnPolicyRunner(go2_env, _small_runner_dict(), log_dir=None, device="cpu")
    runner.learn(num_learning_iterations=1)  # no log dir: nothing is written, weights and optimizer move
    runner.current_learning_iteration = 8  # the next iteration: its checkpoint is model_7.pt
    return runner


def test_checkpoint_restores_iteration_weights_and_optimizer(trained, env, tmp_path):
    a = trained
    path = str(tmp_path / "model_7.pt")
    a.save(path)
    assert sorted(os.listdir(tmp_path)) == ["model_7.pt"]  # atomic: no temporary file left behind
    b = SquidOnPolicyRunner(env, _small_runner_dict(), log_dir=None, device="cpu")
    assert b.current_learning_iteration == 0
    assert any(not torch.equal(v, a.alg.actor.state_dict()[k]) for k, v in b.alg.actor.state_dict().items())
    b.load(path)
    assert b.current_learning_iteration == 8  # model_7 holds iteration 7 done: the next one is 8
    for model in ("actor", "critic"):
        sa, sb = getattr(a.alg, model).state_dict(), getattr(b.alg, model).state_dict()
        assert sa.keys() == sb.keys()
        for k in sa:
            assert torch.equal(sa[k], sb[k]), f"{model}.{k}"
    oa, ob = a.alg.optimizer.state_dict(), b.alg.optimizer.state_dict()
    assert oa["param_groups"] == ob["param_groups"]
    for k in oa["state"]:
        for name, value in oa["state"][k].items():
            assert torch.equal(value, ob["state"][k][name]), (k, name)
    obs = env.get_observations()
    torch.testing.assert_close(a.get_inference_policy()(obs), b.get_inference_policy()(obs), rtol=0, atol=0)


def test_release_checkpoint_drops_the_optimizer_and_still_loads_and_resumes(trained, env, tmp_path):
    from squid.utils.release import release_checkpoint

    path = str(tmp_path / "model_7.pt")
    trained.save(path)
    before, after = release_checkpoint(path)
    assert after < before
    saved = torch.load(path, weights_only=False)
    assert "optimizer_state_dict" not in saved and saved["iter"] == 7 and "env_state" in saved["infos"]
    b = SquidOnPolicyRunner(env, _small_runner_dict(), log_dir=None, device="cpu")
    b.load(path)
    assert b.current_learning_iteration == 8
    obs = env.get_observations()
    torch.testing.assert_close(trained.get_inference_policy()(obs), b.get_inference_policy()(obs), rtol=0, atol=0)
    assert not b.alg.optimizer.state_dict()["state"]  # Adam starts fresh
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        release_checkpoint(str(tmp_path / "missing.pt"))
    torch.save({"x": 1}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="not a training checkpoint"):
        release_checkpoint(str(tmp_path / "other.pt"))


def test_a_failing_save_leaves_the_previous_checkpoint_intact(trained, tmp_path, monkeypatch):
    a = trained
    path = tmp_path / "model_7.pt"
    a.save(str(path))
    old = path.read_bytes()

    def broken_save(obj, f, *args, **kwargs):
        with open(f, "wb") as fh:  # a disk that fills up half-way through the write
            fh.write(b"partial")
        raise OSError("No space left on device")

    monkeypatch.setattr(torch, "save", broken_save)
    monkeypatch.setattr(a, "current_learning_iteration", 9)
    with pytest.raises(OSError, match="No space"):
        a.save(str(path))
    assert path.read_bytes() == old
    assert sorted(os.listdir(tmp_path)) == ["model_7.pt"]
    monkeypatch.undo()
    assert torch.load(path, weights_only=False)["iter"] == 7
    atomic_torch_save({"x": 1}, str(path))  # and a working save still replaces it
    assert torch.load(path, weights_only=False) == {"x": 1}


def test_train_resume_without_runs_names_the_experiment(tmp_path, monkeypatch):
    """train(): the resume lookup fails with a FileNotFoundError naming the experiment and the logs root."""
    from squid.rl import training
    from squid.utils.helpers import get_args

    monkeypatch.setenv("SQUID_LOGS_DIR", str(tmp_path))

    def fake_make_env(task, args=None, env_cfg=None, train_cfg=None):  # skip the 10 s env build
        from squid.envs import task_registry
        from squid.utils.helpers import apply_args

        e, t = task_registry.get_cfgs(task)
        apply_args(e, t, args)
        return object(), e, t

    monkeypatch.setattr(training, "make_env", fake_make_env)
    with pytest.raises(FileNotFoundError) as err:
        training.train(get_args("t", argv=["--resume", "--experiment_name", "nothing_here"]))
    assert "nothing_here" in str(err.value) and str(tmp_path) in str(err.value)
    assert not (tmp_path / "nothing_here").exists() or not any((tmp_path / "nothing_here").iterdir())


# ------------------------------------------------------------------------------------------------ train.py
def _train_py(logs: Path, *argv: str, timeout: int = 240) -> subprocess.CompletedProcess:
    env = {**os.environ, "SQUID_LOGS_DIR": str(logs)}
    return subprocess.run([sys.executable, str(TRAIN_PY), *argv], cwd=str(REPO), env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_train_py_with_an_unknown_task_names_the_registered_ones(tmp_path):
    proc = _train_py(tmp_path, "--task=go2_flatt", "--device", "cpu", timeout=120)
    assert proc.returncode != 0
    last = [line for line in proc.stderr.splitlines() if line.strip()][-1]
    assert "go2_flatt" in last and "go2_flat" in last.replace("go2_flatt", ""), proc.stderr[-2000:]
    assert not any(tmp_path.iterdir()), "a failed start must not leave run folders behind"


def test_train_py_trains_saves_config_and_checkpoints_then_resumes(tmp_path):
    flags = ("--task=go2_flat", "--num_envs", "4", "--device", "cpu", "--max_iterations", "2",
             "train.runner.exact_resume=True")
    first = _train_py(tmp_path, *flags)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    runs = sorted((tmp_path / "go2_flat").iterdir())
    assert len(runs) == 1
    run1 = runs[0]
    cfg = json.loads((run1 / "config.json").read_text())
    assert cfg["task"] == "go2_flat"
    assert cfg["env_cfg"]["env"]["num_envs"] == 4 and cfg["env_cfg"]["sim"]["device"] == "cpu"
    assert cfg["env_cfg"]["control"]["stiffness"] == {"joint": 20.0}
    assert cfg["train_cfg"]["runner"]["max_iterations"] == 2
    assert (run1 / "model_1.pt").is_file()
    assert torch.load(run1 / "model_1.pt", weights_only=False)["iter"] == 1
    assert str(run1) in first.stdout

    second = _train_py(tmp_path, *flags, "--resume")
    assert second.returncode == 0, second.stdout[-3000:] + second.stderr[-3000:]
    runs = sorted((tmp_path / "go2_flat").iterdir())
    assert len(runs) == 2 and runs[0] == run1, "a resumed run writes into a new run folder"
    run2 = runs[1]
    assert str(run1 / "model_1.pt") in second.stdout  # resumed from the latest checkpoint of the latest run
    assert "(exactly: envs and generators as saved)" in second.stdout  # the same flags: the same env config
    its = sorted(int(p.stem.split("_")[1]) for p in run2.glob("model_*.pt"))
    assert its and max(its) > 1, f"checkpoints of the resumed run: {its}"
    resumed = torch.load(run2 / f"model_{max(its)}.pt", weights_only=False)
    assert resumed["iter"] == max(its)
    assert json.loads((run2 / "config.json").read_text())["train_cfg"]["runner"]["resume"] is True
    assert not list(tmp_path.rglob("*.tmp*"))


def test_train_py_max_time_stops_early_with_a_resumable_checkpoint(tmp_path):
    """--max_time: learning stops after the first iteration past the budget and saves that iteration."""
    proc = _train_py(tmp_path, "--task=go2_flat", "--num_envs", "4", "--device", "cpu", "--max_iterations", "50",
                     "--max_time", "0.01", "train.runner.save_interval=1000")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (run,) = sorted((tmp_path / "go2_flat").iterdir())
    assert [p.name for p in run.glob("model_*.pt")] == ["model_0.pt"], "only the budget's checkpoint is written"
    assert torch.load(run / "model_0.pt", weights_only=False)["iter"] == 0
    assert "time budget of 0 s used up" in proc.stdout


@pytest.mark.parametrize("update_graph", [True, False])  # squid.rl.ppo_update's update, rsl-rl's PPO.update
def test_a_diverged_update_stops_the_run_with_the_last_good_weights_saved(go2_env, tmp_path, monkeypatch,
                                                                          update_graph):
    """The second update turns a weight into NaN: the run stops naming iteration 1, model_0 holds finite weights."""
    from rsl_rl.algorithms import PPO

    from squid.rl.ppo_update import PPOUpdate

    owner = PPOUpdate if update_graph else PPO
    original, calls = owner.update, []

    def diverging_update(self):
        out = original(self)
        calls.append(1)
        if len(calls) == 2:
            alg = self.alg if update_graph else self
            with torch.no_grad():
                next(alg.actor.parameters()).fill_(float("nan"))
        return out

    monkeypatch.setattr(owner, "update", diverging_update)
    runner = SquidOnPolicyRunner(go2_env, {**_small_runner_dict(), "update_graph": update_graph},
                                 log_dir=str(tmp_path), device="cpu")
    with pytest.raises(NonFiniteLoss, match="iteration 1: PPO update gave a non-finite weight") as err:
        runner.learn(num_learning_iterations=3)
    assert "model_0.pt" in str(err.value)
    saved = torch.load(tmp_path / "model_0.pt", weights_only=True)
    assert saved["iter"] == 0 and all(torch.isfinite(v).all() for v in saved["actor_state_dict"].values())
    assert all(torch.isfinite(p).all() for p in runner.alg.actor.parameters()), "the good weights are restored"
    assert not (tmp_path / "model_1.pt").exists()
