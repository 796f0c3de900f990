"""``squid.rl.ppo_update.PPOUpdate`` against rsl-rl 5.5.1's own ``PPO.update``: the same rollouts, seeds and
weights give the same weights, Adam state, normaliser statistics, learning rates and logged losses, update after
update; the pieces the CUDA graph relies on (snapshot/restore of a warm-up, re-adopting rebound tensors,
portable checkpoints) on the CPU; and on CUDA the captured graph against rsl-rl.
"""

from __future__ import annotations

import copy

import pytest
import torch
from rsl_rl.algorithms import PPO
from tensordict import TensorDict

from squid.rl.ppo_update import PPOUpdate, unsupported

NUM_ENVS, STEPS, NUM_ACTIONS = 32, 6, 4


class _Env:
    num_envs, num_actions = NUM_ENVS, NUM_ACTIONS


def _obs(gen: torch.Generator, device) -> TensorDict:
    return TensorDict({"policy": torch.randn(NUM_ENVS, 7, generator=gen).to(device),
                       "critic": torch.randn(NUM_ENVS, 9, generator=gen).to(device)}, batch_size=[NUM_ENVS])


def _ppo(device="cpu", **algorithm) -> PPO:
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(0)
    dist = {"class_name": "GaussianDistribution", "init_std": 1.0, "std_type": "scalar"}
    cfg = {"num_steps_per_env": STEPS, "multi_gpu": None, "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
           "algorithm": {"class_name": "PPO", "num_learning_epochs": 3, "num_mini_batches": 4, "learning_rate": 3e-3,
                         "schedule": "adaptive", "desired_kl": 0.01, **algorithm},
           "actor": {"class_name": "MLPModel", "hidden_dims": [32, 16], "activation": "elu", "obs_normalization": True,
                     "distribution_cfg": dist},
           "critic": {"class_name": "MLPModel", "hidden_dims": [32], "activation": "elu", "obs_normalization": True}}
    return PPO.construct_algorithm(_obs(gen, device), _Env(), cfg, device)


def _rollout(alg: PPO, seed: int) -> None:
    """Fill the storage as the runner does: act, step (random observations and rewards), returns."""
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    device = alg.device
    obs = _obs(gen, device)
    with torch.inference_mode():
        for _ in range(STEPS):
            alg.act(obs)
            obs = _obs(gen, device)
            rewards = torch.randn(NUM_ENVS, generator=gen).to(device)
            dones = (torch.rand(NUM_ENVS, generator=gen) < 0.1).float().to(device)
            alg.process_env_step(obs, rewards, dones, {"time_outs": torch.zeros(NUM_ENVS, device=device)})
        alg.compute_returns(obs)


def _state(alg: PPO) -> dict:
    out = {f"actor.{k}": v for k, v in alg.actor.state_dict().items()}
    out.update({f"critic.{k}": v for k, v in alg.critic.state_dict().items()})
    for i, s in enumerate(alg.optimizer.state.values()):
        out.update({f"adam{i}.{k}": v.detach().cpu().float() for k, v in s.items()})
    return out


def _compare(alg_ref: PPO, alg_new: PPO, updates: int, rtol=1e-5, atol=1e-6, lr_rel=1e-6) -> list[float]:
    """Run ``updates`` rollouts + updates on both (rsl-rl's / ``PPOUpdate``); return the learning rates seen."""
    fast, rates = PPOUpdate(alg_new), []
    for u in range(updates):
        _rollout(alg_ref, 100 + u)
        _rollout(alg_new, 100 + u)
        torch.manual_seed(7 + u)
        ref = alg_ref.update()
        torch.manual_seed(7 + u)
        new = fast.update()
        assert new.keys() == ref.keys()
        for k in ref:
            assert new[k] == pytest.approx(ref[k], rel=1e-4, abs=1e-6), (u, k)
        assert alg_new.learning_rate == pytest.approx(alg_ref.learning_rate, rel=lr_rel), u
        a, b = _state(alg_ref), _state(alg_new)
        assert a.keys() == b.keys()
        for k in a:
            torch.testing.assert_close(b[k].to(a[k].device), a[k], rtol=rtol, atol=atol, msg=f"update {u}: {k}")
        rates.append(alg_ref.learning_rate)
    return rates


@pytest.mark.parametrize("algorithm", [
    {},  # the project's PPO settings (adaptive schedule, clipped value loss)
    {"normalize_advantage_per_mini_batch": True, "use_clipped_value_loss": False},
    {"schedule": "fixed"},
])
def test_the_read_free_update_is_rsl_rls_update(algorithm):
    ref = _ppo(**algorithm)
    rates = _compare(ref, copy.deepcopy(ref), updates=3)
    if algorithm.get("schedule") != "fixed":
        assert len(set(rates)) > 1, f"the adaptive schedule never changed the learning rate: {rates}"


def test_the_adaptive_rate_clamps_as_rsl_rl_does():
    """A KL far above the target cuts the rate by 1.5 per mini-batch down to 1e-5, one far below it raises the
    rate up to 1e-2 (12 mini-batches: both bounds are reached)."""
    for lr, desired_kl, bound in ((2e-5, 1e-12, 1e-5), (9e-3, 1e3, 1e-2)):
        ref = _ppo(learning_rate=lr, desired_kl=desired_kl)
        assert _compare(ref, copy.deepcopy(ref), updates=1) == [pytest.approx(bound, rel=1e-12)]


def test_what_it_does_not_cover_is_named():
    alg = _ppo()
    assert unsupported(alg) is None
    alg.use_mixed_precision = True
    assert unsupported(alg) == "mixed precision"
    with pytest.raises(ValueError, match="mixed precision"):
        PPOUpdate(alg)


def test_the_step_draws_no_random_numbers():
    """A CUDA graph cannot hold rsl-rl's action draw (its std check reads the host): the update's only random
    draw is its mini-batch permutation, so the generator ends where one ``randperm`` leaves it."""
    alg = _ppo()
    _rollout(alg, 1)
    n = NUM_ENVS * STEPS // alg.num_mini_batches * alg.num_mini_batches
    torch.manual_seed(3)
    torch.randperm(n)
    expected = torch.get_rng_state()
    torch.manual_seed(3)
    PPOUpdate(alg).update()
    assert torch.equal(torch.get_rng_state(), expected)


def test_a_failed_capture_stops_with_the_switch_named(monkeypatch):
    """No eager fallback after a failed capture (torch's CUDA generator stays in its capture state): the update
    stops before it changes anything, naming train.runner.update_graph."""
    alg = _ppo()
    _rollout(alg, 1)
    fast = PPOUpdate(alg)
    fast.use_graph = True  # the CPU never captures: pretend, and make the capture fail as on the H200

    def fail():
        raise RuntimeError("CUDA error: operation not permitted when stream is capturing\nmore")
    monkeypatch.setattr(fast, "_capture", fail)
    before = {k: v.clone() for k, v in _state(alg).items()}
    with pytest.raises(RuntimeError, match=r"capture of the mini-batch step failed \(CUDA error: operation not "
                       r"permitted when stream is capturing\).*train.runner.update_graph=False"):
        fast.update()
    for k, v in _state(alg).items():
        torch.testing.assert_close(v, before[k], msg=k)


def test_an_actor_it_does_not_mirror_is_named():
    """The step sets the actor's distribution as MLPModel's forward does; another forward would be skipped."""
    alg = _ppo()
    alg.actor.__class__ = type("OtherActor", (type(alg.actor),), {"forward": lambda self, *a, **k: None})
    assert "OtherActor" in unsupported(alg)


def test_a_warm_up_is_undone_and_a_fresh_adam_stays_fresh():
    """What the capture does on CUDA: step on a snapshot, restore it; Adam state born in the warm-up is zeroed,
    and the next update equals rsl-rl's from the untouched state."""
    ref = _ppo()
    alg = copy.deepcopy(ref)
    fast = PPOUpdate(alg)
    _rollout(ref, 1)
    _rollout(alg, 1)
    assert not alg.optimizer.state  # fresh Adam
    mini = NUM_ENVS * STEPS // alg.num_mini_batches
    fast._allocate_batch(fast._flat_rollout(alg.storage), mini)
    before = {k: v.clone() for k, v in _state(alg).items()}
    snap = fast._snapshot()
    for _ in range(3):
        fast._step(zero_grad=True)
    assert alg.optimizer.state and not torch.equal(_state(alg)["actor.mlp.0.weight"], before["actor.mlp.0.weight"])
    fast._restore(snap)
    for k, v in _state(alg).items():
        if k.startswith("adam"):
            assert not v.any(), k  # exp_avg, exp_avg_sq and step all back to a fresh Adam's zeros
        else:
            torch.testing.assert_close(v, before[k], rtol=0, atol=0)
    torch.manual_seed(3)
    ref.update()
    torch.manual_seed(3)
    fast.update()
    for k, v in _state(ref).items():
        torch.testing.assert_close(_state(alg)[k], v, rtol=1e-5, atol=1e-6, msg=k)


def test_rebound_tensors_are_copied_back_into_the_captured_ones():
    """rsl-rl's normaliser assigns a new ``_std`` every update: the graph's tensor must get its values."""
    alg = _ppo()
    fast = PPOUpdate(alg)
    fast._captured = {k: t for k, (_, _, t) in fast._tensors_read().items()}
    normalizer = alg.actor.obs_normalizer
    captured_std = normalizer._std
    normalizer.update(torch.randn(64, 7) * 3 + 1)
    assert normalizer._std is not captured_std
    new_std = normalizer._std.clone()
    fast._readopt()
    assert normalizer._std is captured_std and torch.equal(captured_std, new_std)


def test_checkpoints_stay_plain_adam_state():
    """A capturable optimizer's state dict (tensor rate, ``capturable``) is written as a plain Adam's."""
    alg = _ppo()
    _rollout(alg, 0)
    PPOUpdate(alg).update()
    sd = alg.optimizer.state_dict()
    sd["param_groups"][0]["lr"] = torch.tensor(2e-3)
    sd["param_groups"][0]["capturable"] = True
    plain = PPOUpdate.portable(sd)
    group = plain["param_groups"][0]
    assert type(group["lr"]) is float and group["lr"] == pytest.approx(2e-3) and group["capturable"] is False
    assert all(s["step"].device.type == "cpu" for s in plain["state"].values())
    fresh = _ppo()
    fresh.optimizer.load_state_dict(plain)
    _rollout(fresh, 1)
    fresh.update()  # rsl-rl's own update runs on the loaded state


def test_the_runner_uses_it_only_when_asked(env):
    from legged_gym_style_configs.go2.go2_config import Go2FlatCfgPPO
    from squid.rl.config import ppo_runner_dict
    from squid.rl.runner import SquidOnPolicyRunner

    cfg = ppo_runner_dict(Go2FlatCfgPPO())
    assert cfg["update_graph"] is False  # off until a card has run the graph (legged_robot_config.py)
    assert SquidOnPolicyRunner(env, cfg, device="cpu").fast_update is None
    assert isinstance(SquidOnPolicyRunner(env, {**cfg, "update_graph": True}, device="cpu").fast_update, PPOUpdate)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_the_cuda_graph_update_is_rsl_rls_update(capsys):
    ref = _ppo("cuda:0")
    new = copy.deepcopy(ref)
    _compare(ref, new, updates=3, rtol=1e-4, atol=1e-5, lr_rel=1e-5)  # a float32 rate against rsl-rl's float64
    assert "one replay matches the eager step" in capsys.readouterr().out
