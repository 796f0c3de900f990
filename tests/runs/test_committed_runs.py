"""Every committed run under logs/ opens, rebuilds and exports through ``squid.runs`` as it did before.

The reference is built here by hand from the checkpoint (``torch.load`` + rsl-rl's ``MLPModel`` / the
``StudentPolicy`` constructor with the config's own numbers), independent of ``squid.runs.policy``; the actor
that ``load_actor`` rebuilds must give the same actions bit for bit on random observations of the run's sizes.
"""

from __future__ import annotations

import glob
import os
import types

import pytest
import torch
from tensordict import TensorDict

from squid import SQUID_ROOT_DIR
from squid.runs.run import open_run

COMMITTED = sorted(os.path.dirname(p) for p in glob.glob(os.path.join(SQUID_ROOT_DIR, "logs", "*", "*", "config.json")))
NUM_ACTIONS, N = 12, 5


def _label(run_dir: str) -> str:
    return "/".join(run_dir.split(os.sep)[-2:])


def _fake_env(obs: TensorDict):
    """The few env attributes ``load_actor`` reads, around fixed observations."""
    return types.SimpleNamespace(device="cpu", num_actions=NUM_ACTIONS, num_envs=N, get_observations=lambda: obs)


def _reference_ppo(config: dict, state: dict, obs: TensorDict):
    """The PPO actor built straight from config.json's policy section, as rsl-rl's runner builds it."""
    from rsl_rl.models import MLPModel

    p = config["train_cfg"]["policy"]
    dist = {"class_name": "GaussianDistribution", "init_std": p["init_noise_std"], "std_type": "scalar"}
    model = MLPModel(obs, {"actor": config["train_cfg"]["runner"]["obs_groups"]["actor"]}, "actor", NUM_ACTIONS,
                     hidden_dims=p["actor_hidden_dims"], activation=p["activation"],
                     obs_normalization=p["obs_normalization"], distribution_cfg=dist)
    model.load_state_dict(state)
    return model.eval()


def _reference_student(config: dict, state: dict, depth_shape):
    from squid.distill.student import StudentPolicy

    s = config["train_cfg"]["student"]
    proprio = int(state["rnn.weight_ih_l0"].shape[1]) - int(s["depth_latent_dim"])
    model = StudentPolicy(proprio, depth_shape, NUM_ACTIONS, **s)
    model.load_state_dict(state)
    return model.eval(), proprio


def test_there_are_committed_runs_of_both_algorithms():
    kinds = {open_run(d).kind for d in COMMITTED}
    assert {"ppo", "student"} <= kinds, f"committed runs: {COMMITTED}"


@pytest.mark.parametrize("run_dir", COMMITTED, ids=_label)
def test_a_committed_run_rebuilds_its_policy_bit_for_bit(run_dir):
    from squid.runs.policy import StudentActor, load_actor

    run = open_run(run_dir)
    saved = torch.load(run.checkpoint, map_location="cpu", weights_only=True)
    g = torch.Generator().manual_seed(0)
    if run.kind == "ppo":
        state = saved["actor_state_dict"]
        groups = run.config["train_cfg"]["runner"]["obs_groups"]["actor"]
        assert groups == ["policy"]
        obs = TensorDict({"policy": torch.randn(N, state["mlp.0.weight"].shape[1], generator=g)}, batch_size=[N])
        actor = load_actor(run, _fake_env(obs))
        with torch.inference_mode():
            got, want = actor(obs), _reference_ppo(run.config, state, obs)(obs)
    else:
        d = run.config["env_cfg"]["depth"]
        shape = (1, int(d["height"]), int(d["width"]))
        ref, proprio = _reference_student(run.config, saved["student_state_dict"], shape)
        steps = [TensorDict({"student": torch.randn(N, proprio, generator=g),
                             "depth": torch.rand(N, *shape, generator=g)}, batch_size=[N]) for _ in range(3)]
        actor = load_actor(run, _fake_env(steps[0]))
        assert isinstance(actor, StudentActor)
        h, want, got = ref.initial_hidden(N, "cpu"), [], []
        with torch.inference_mode():
            for obs in steps:  # the GRU state is carried through the steps
                a, h = ref(obs["student"], obs["depth"], h)
                want.append(a)
                got.append(actor(obs))
        got, want = torch.stack(got), torch.stack(want)
    assert torch.isfinite(got).all() and got.abs().sum() > 0
    assert torch.equal(got, want), f"{_label(run_dir)}: max diff {(got - want).abs().max()}"


@pytest.mark.parametrize("run_dir", COMMITTED, ids=_label)
def test_a_committed_run_rebuilds_its_env_config(run_dir):
    """config.json gives back the run's env config (the student's with its depth camera) and train config."""
    from squid.runs.config import run_cfgs
    from squid.utils.config import class_to_dict

    run = open_run(run_dir)
    env_cfg, train_cfg = run_cfgs(run.config, run.run_dir)
    env = class_to_dict(env_cfg)
    assert env["env"]["num_envs"] == run.config["env_cfg"]["env"]["num_envs"]
    assert env["control"] == run.config["env_cfg"]["control"]
    assert class_to_dict(train_cfg)["runner"]["experiment_name"] == os.path.basename(os.path.dirname(run_dir))
    if run.kind == "student":
        assert env_cfg.depth.enable and type(train_cfg).__name__ == "SquidStudentCfg"


def test_a_committed_expert_exports_and_its_export_checks(tmp_path):
    """Export through squid.runs.export (TorchScript + ONNX) into a copy of the run; the check passes."""
    import shutil

    from squid.runs.export import EXPORT_ATOL, check_export, export_policy
    from squid.runs.policy import load_actor

    run_dir = next(d for d in COMMITTED if open_run(d).kind == "ppo")
    copy = tmp_path / "run"
    shutil.copytree(run_dir, copy)
    run = open_run(str(copy))
    dim = torch.load(run.checkpoint, weights_only=True)["actor_state_dict"]["mlp.0.weight"].shape[1]
    obs = TensorDict({"policy": torch.randn(3, dim, generator=torch.Generator().manual_seed(1))}, batch_size=[3])
    actor = load_actor(run, _fake_env(obs))
    paths = export_policy(actor, str(copy))
    assert paths == {"jit": str(copy / "exported" / "policy.pt"), "onnx": str(copy / "exported" / "policy.onnx")}
    errors = check_export(actor, paths, obs)
    assert max(errors.values()) <= EXPORT_ATOL
