"""Trial layout and seeds (identical courses and commands across policies) and policy observation checks."""

import json
import types

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from squid.eval.kinds import parse_policy_arg
from squid.eval.policies import PPOKind, load_policy_run, make_kind
from squid.eval.protocol import Protocol, eval_env_cfg, make_layout, trial_speeds
from squid.runs.run import Run
from squid.utils.config import class_to_dict


def _run(tmp_path, name="a", env_changes=(), task="squid_circle", algorithm=None):
    """Write a run folder (config.json only) whose env config has ``env_changes`` applied; return its Run."""
    from squid.envs import task_registry
    from squid.utils.config import apply_overrides

    env_cfg, train_cfg = task_registry.get_cfgs(task)
    apply_overrides(env_cfg, list(env_changes))
    config = {"task": task, "env_cfg": class_to_dict(env_cfg), "train_cfg": class_to_dict(train_cfg)}
    if algorithm:
        config["train_cfg"]["algorithm"]["class_name"] = algorithm
    d = tmp_path / name
    d.mkdir()
    (d / "config.json").write_text(json.dumps(config))
    return Run(run_dir=str(d), checkpoint=None, config=config, label=name)


def test_layout_puts_trial_t_on_column_t_mod_k():
    lay = make_layout(12, ["low", "high"], seed=0, max_variants=5)
    assert lay.num_cols == 5 and len(lay.row) == 24
    assert list(lay.row[:12]) == [0] * 12 and list(lay.row[12:]) == [1] * 12
    assert list(lay.col[:12]) == [t % 5 for t in range(12)]
    assert np.array_equal(lay.speed[:12], lay.speed[12:])  # trial t has the same command in every band
    assert make_layout(2, ["low"], 0).num_cols == 2  # never more columns than trials


def test_trial_speeds_are_a_function_of_the_seed():
    a, b = trial_speeds(50, 0, 0.3, 0.8), trial_speeds(50, 0, 0.3, 0.8)
    assert np.array_equal(a, b) and a.min() >= 0.3 and a.max() <= 0.8
    assert not np.array_equal(a, trial_speeds(50, 1, 0.3, 0.8))
    assert np.array_equal(trial_speeds(10, 0, 0.3, 0.8), a[:10])  # more trials extend, never reshuffle


def test_trial_seeds_give_identical_courses_across_policies(tmp_path):
    from squid.envs.squid.tunnel_terrain import TunnelTerrain

    # an expert, and a two-layer-map ablation trained on one fixed short course with its own seed and episode length
    runs = [_run(tmp_path, "expert"), _run(tmp_path, "ablation", [
        "height_scan.ceiling_layer=True", "tunnel.num_cols=1", "tunnel.seed=7", "tunnel.num_blocks=2",
        "env.episode_length_s=5.0", "commands.ranges.lin_vel_x=[0.5, 0.5]"])]
    proto = Protocol(classes=["circle"], bands=["low", "high"], trials=3, seed=4)
    lay = make_layout(proto.trials, proto.bands, proto.seed)
    cfgs = [eval_env_cfg(r, make_kind(r), "circle", lay, proto, len(lay.row)) for r in runs]
    for section in ("tunnel", "commands", "termination", "domain_rand", "noise"):
        assert class_to_dict(getattr(cfgs[0], section)) == class_to_dict(getattr(cfgs[1], section)), section
    assert cfgs[0].env.episode_length_s == cfgs[1].env.episode_length_s == 20.0
    assert cfgs[0].seed == cfgs[1].seed == 4
    assert cfgs[1].height_scan.ceiling_layer and not cfgs[0].height_scan.ceiling_layer  # the policy's own sensing
    t0, t1 = (TunnelTerrain(c.tunnel, torch.device("cpu")) for c in cfgs)
    assert (t0.num_rows, t0.num_cols) == (2, 3)
    assert torch.equal(t0.length, t1.length) and torch.equal(t0.cl_points, t1.cl_points)
    assert np.array_equal(t0.mesh_trimesh.vertices, t1.mesh_trimesh.vertices)
    assert list(t0.band_index[:, 0].tolist()) == [0, 2]  # rows are the requested Table II bands


def test_overrides_cannot_break_the_layout(tmp_path):
    run = _run(tmp_path)
    proto = Protocol(classes=["gap"], bands=["medium"], trials=2, overrides=["env.tunnel.num_cols=9",
                                                                              "env.env.episode_length_s=1.0"])
    cfg = eval_env_cfg(run, make_kind(run), "gap", make_layout(2, ["medium"], 0), proto, 2)
    assert cfg.tunnel.num_cols == 2 and cfg.tunnel.tunnel_classes == ["gap"] and cfg.tunnel.curriculum is False
    assert cfg.env.episode_length_s == 1.0 and cfg.env.num_envs == 2


def test_student_runs_get_the_depth_camera(tmp_path):
    run = _run(tmp_path, "student", task="squid_mixed", algorithm="DAgger")
    assert run.kind == "student"
    cfg = eval_env_cfg(run, make_kind(run), "circle", make_layout(2, ["low"], 0), Protocol(classes=["circle"]), 2)
    assert cfg.depth.enable


def test_policy_argument_syntax(tmp_path):
    assert parse_policy_arg("squid=student:logs/x") == ("squid", "student", "logs/x")
    assert parse_policy_arg("logs/x") == (None, None, "logs/x")
    assert parse_policy_arg("c:/x") == (None, None, "c:/x")  # not a registered kind: part of the path
    with pytest.raises(FileNotFoundError, match="not a run folder"):
        load_policy_run(str(tmp_path / "missing"))


def _fake_ppo(tmp_path, obs_dim):
    """Return a Run with a real actor checkpoint taking ``obs_dim`` values from the 'policy' group."""
    from rsl_rl.models import MLPModel

    from squid.envs import task_registry
    from squid.rl.config import ppo_runner_dict

    run = _run(tmp_path, f"ppo{obs_dim}")
    cfg = ppo_runner_dict(task_registry.get_cfgs("squid_circle")[1])
    actor_cfg = {k: v for k, v in cfg["actor"].items() if k != "class_name"}
    actor = MLPModel(TensorDict({"policy": torch.zeros(2, obs_dim)}, batch_size=[2]), cfg["obs_groups"], "actor", 12,
                     **actor_cfg)
    run.checkpoint = str(tmp_path / f"model{obs_dim}.pt")
    torch.save({"actor_state_dict": actor.state_dict()}, run.checkpoint)
    return run


def _fake_env(groups: dict):
    obs = TensorDict({k: torch.zeros(2, d) for k, d in groups.items()}, batch_size=[2])
    return types.SimpleNamespace(device="cpu", num_actions=12, num_envs=2, get_observations=lambda: obs)


def test_observation_set_mismatch_is_a_clear_error(tmp_path):
    run = _fake_ppo(tmp_path, 164)
    actor = PPOKind(run).build(_fake_env({"policy": 164, "critic": 170}))
    assert actor(_fake_env({"policy": 164}).get_observations()).shape == (2, 12)
    with pytest.raises(ValueError, match=r"observation set mismatch.*takes 164.*gives 272"):
        PPOKind(run).build(_fake_env({"policy": 272}))  # e.g. an env with the two-layer map
    with pytest.raises(ValueError, match=r"no observation group\(s\) \['policy'\]"):
        PPOKind(run).build(_fake_env({"student": 45}))


def test_student_kind_loads_a_distill_checkpoint_and_checks_its_inputs(tmp_path):
    pytest.importorskip("squid.distill.student")
    from squid.distill.student import StudentPolicy
    from squid.eval.policies import StudentKind

    run = _run(tmp_path, "stud", task="squid_mixed", algorithm="DAgger")
    run.config["train_cfg"].update({"obs": {"student_groups": ["student"], "depth_group": "depth"},
                                    "student": {"rnn_hidden_dim": 16, "mlp_hidden_dims": [16], "depth_latent_dim": 8}})
    student = StudentPolicy(45, (1, 48, 64), 12, rnn_hidden_dim=16, mlp_hidden_dims=[16], depth_latent_dim=8)
    run.checkpoint = str(tmp_path / "student.pt")
    torch.save({"student_state_dict": student.state_dict()}, run.checkpoint)

    def env(proprio):
        obs = TensorDict({"student": torch.zeros(2, proprio), "depth": torch.ones(2, 1, 48, 64)}, batch_size=[2])
        return types.SimpleNamespace(device="cpu", num_actions=12, num_envs=2, get_observations=lambda: obs)

    actor = StudentKind(run).build(env(45))
    with torch.inference_mode():
        assert actor(env(45).get_observations()).shape == (2, 12)
    assert actor.hidden.abs().sum() > 0
    actor.reset(torch.tensor([True, False]))
    assert actor.hidden[:, 0].abs().sum() == 0 and actor.hidden[:, 1].abs().sum() > 0
    with pytest.raises(ValueError, match="observation set mismatch"):
        StudentKind(run).build(env(48))  # e.g. a student trained with base linear velocity
