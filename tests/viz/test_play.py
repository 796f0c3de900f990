"""play.py end to end on the CPU: a tiny checkpoint made here, a headless .rrd read back, exports, errors.

The checkpoint is a freshly initialised policy saved by ``SquidOnPolicyRunner.save`` into a run folder under
``SQUID_LOGS_DIR=tmp``, so nothing depends on committed logs. One env (for the checkpoint and the export
check) and one script run (``squid/scripts/play.py --save``) are built per module: about 45 s on 2 idle cores.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import torch
from play_helpers import read_back, run_play

NUM_ENVS = 2
STEPS = 6
RUN_NAME = "2026-01-01_00-00-00"
ITERATION = 3


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """Return (logs_root, run_dir, env, runner): a go2_flat run folder with config.json and model_3.pt."""
    from squid.envs import task_registry
    from squid.runs.config import save_run_config
    from squid.utils.release import release_checkpoint
    from squid.rl.runner import SquidOnPolicyRunner
    from squid.rl.config import ppo_runner_dict
    from squid.rl.training import make_env

    root = tmp_path_factory.mktemp("logs")
    run_dir = root / "go2_flat" / RUN_NAME
    run_dir.mkdir(parents=True)
    env_cfg, train_cfg = task_registry.get_cfgs("go2_flat")
    env_cfg.env.num_envs = NUM_ENVS
    env_cfg.sim.device = "cpu"
    env, env_cfg, train_cfg = make_env("go2_flat", env_cfg=env_cfg, train_cfg=train_cfg)
    save_run_config(str(run_dir), "go2_flat", env_cfg, train_cfg)
    torch.manual_seed(0)
    runner = SquidOnPolicyRunner(env, ppo_runner_dict(train_cfg), log_dir=None, device="cpu")
    with torch.no_grad():  # a non-trivial normaliser, so the export check covers it
        runner.alg.actor.obs_normalizer._mean.uniform_(-0.5, 0.5)
        runner.alg.actor.obs_normalizer._std.uniform_(0.5, 2.0)
    runner.current_learning_iteration = ITERATION + 1  # the next iteration: model_3.pt holds iteration 3 done
    runner.save(str(run_dir / f"model_{ITERATION}.pt"))
    release_checkpoint(str(run_dir / f"model_{ITERATION}.pt"))  # committed checkpoints carry no optimizer state
    return root, run_dir, env, runner


@pytest.fixture(scope="module")
def played(tiny_run, tmp_path_factory):
    """Run ``squid/scripts/play.py --save`` headless on the tiny run; return (rrd path, stdout)."""
    root, run_dir, _, _ = tiny_run
    rrd = tmp_path_factory.mktemp("play") / "rec.rrd"
    args = ["--task=go2_flat", f"--num_envs={NUM_ENVS}", f"--steps={STEPS}", "--device=cpu"]
    return run_play(args, root, rrd, timeout=240)


def test_play_writes_rrd_with_expected_entities_and_frames(played):
    from squid.viz.rerun_logger import ENTITY_PATHS

    rrd, stdout = played
    assert f"rerun {rrd}" in stdout  # the script says how to open what it wrote
    entities = read_back(rrd)
    assert entities["/world/ground"][0] and entities["/world/env_0/robot/base/box"][0]
    for body, prim in (("FL_calf", "capsule"), ("FL_foot", "sphere"), ("FL_hip", "cylinder"), ("FL_thigh", "box")):
        assert entities[f"/world/env_1/robot/{body}/{prim}"][0], (body, prim)
    for i in range(NUM_ENVS):
        for template in ENTITY_PATHS:
            path = "/" + template.format(i=i)
            assert path in entities, path
            static, steps = entities[path]
            assert not static and steps == list(range(STEPS)), (path, steps)
    # reward terms of the task are logged per step (scales from the go2_flat config)
    assert entities["/scalars/env_0/reward/tracking_lin_vel"][1] == list(range(STEPS))
    assert not any(p.startswith("/world/tunnel") for p in entities)  # the flat task has no tunnel


def test_recording_renders_to_png(played, tmp_path):
    from squid.viz.render_frames import read_recording, render_frames

    rrd, _ = played
    data = read_recording(str(rrd))
    assert data.envs == list(range(NUM_ENVS)) and list(data.steps) == list(range(STEPS))
    base_box = data.primitives[(0, "base")][0]
    assert base_box["kind"] == "box" and np.all(base_box["half_sizes"] > 0.0)
    assert np.all(np.abs(data.poses[(0, "base")][1][:, 2] - 0.3) < 0.2)  # the base is near standing height
    out = render_frames(str(rrd), str(tmp_path / "f.png"), num_frames=1)
    assert os.path.getsize(out) > 10_000


def test_export_matches_policy(tiny_run, played):
    """The script exported into <run>/exported/; both files reproduce the checkpoint's policy on new inputs."""
    from squid.runs.export import EXPORT_ATOL, check_export
    from squid.runs.policy import StatelessActor

    _, run_dir, env, runner = tiny_run
    paths = {"jit": str(run_dir / "exported" / "policy.pt"), "onnx": str(run_dir / "exported" / "policy.onnx")}
    assert all(os.path.isfile(p) for p in paths.values()) and "exported onnx" in played[1]
    policy = StatelessActor(runner.get_inference_policy(device="cpu"))
    obs = env.get_observations().clone()
    obs["policy"] = torch.randn_like(obs["policy"])  # away from the zero state, where a bug could hide
    errors = check_export(policy, paths, obs)
    assert errors["jit"] <= EXPORT_ATOL and errors["onnx"] <= EXPORT_ATOL
    jit = torch.jit.load(paths["jit"])
    assert not torch.allclose(jit(obs["policy"]), jit(torch.zeros_like(obs["policy"])))


def test_missing_run_or_checkpoint_is_a_clear_error(tiny_run, tmp_path, monkeypatch):
    from squid.runs.policy import load_actor
    from squid.runs.run import find_run_of

    root, run_dir, env, _ = tiny_run
    monkeypatch.setenv("SQUID_LOGS_DIR", str(root))
    assert find_run_of("go2_flat").checkpoint.endswith(f"model_{ITERATION}.pt")  # latest run, latest checkpoint
    with pytest.raises(FileNotFoundError, match=f"run 'nope' not found.*{RUN_NAME}"):
        find_run_of("go2_flat", load_run="nope")
    with pytest.raises(FileNotFoundError, match=rf"model_7.pt not in .*iterations: \[{ITERATION}\]"):
        find_run_of("go2_flat", checkpoint=7)
    with pytest.raises(KeyError, match="unknown task 'no_such_task'.*go2_flat"):
        find_run_of("no_such_task")
    monkeypatch.setenv("SQUID_LOGS_DIR", str(tmp_path / "empty"))
    with pytest.raises(FileNotFoundError, match="no runs of experiment 'go2_flat'"):
        find_run_of("go2_flat")
    # a student run folder with a broken checkpoint: found, and play says plainly what is wrong
    student = tmp_path / "student"
    student.mkdir()
    cfg = json.loads((run_dir / "config.json").read_text())
    cfg["train_cfg"]["algorithm"]["class_name"] = "DAgger"
    (student / "config.json").write_text(json.dumps(cfg))
    (student / "model_0.pt").write_bytes(b"")
    run = find_run_of("go2_flat", load_run=str(student))
    assert run.algorithm == "DAgger"
    with pytest.raises(ValueError, match="cannot read a DAgger student checkpoint"):
        load_actor(run, env)
