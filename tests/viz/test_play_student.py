"""play.py on a DAgger student run, on the CPU: a tiny student saved as DAggerRunner does, played headless.

The run folder (``squid_student/<run>`` under a temporary ``SQUID_LOGS_DIR``) holds a ``config.json`` written by
``save_run_config`` with the student config (``algorithm.class_name = "DAgger"``) and a ``model_0.pt`` with
``student_state_dict``, as ``DAggerRunner.save`` writes. One squid_mixed env (small grid, depth on) is built
here and one by the script: about 60-80 s on 2 shared cores.
"""

from __future__ import annotations

import os

import pytest
import torch
from play_helpers import read_back, run_play

NUM_ENVS = 2
STEPS = 5
RUN_NAME = "2026-01-01_00-00-00_tiny"
GRID = {"num_rows": 2, "num_cols": 4, "num_blocks": 2}


@pytest.fixture(scope="module")
def student_run(tmp_path_factory):
    """Return (logs_root, run_dir, env, student): a tiny squid_mixed student run with config.json and model_0.pt."""
    from squid.envs import task_registry

    if "squid_mixed" not in task_registry.names:
        pytest.skip("task squid_mixed is not registered")
    from legged_gym_style_configs.squid.student_config import SquidStudentCfg
    from squid.distill.student import make_student
    from squid.runs.config import save_run_config

    root = tmp_path_factory.mktemp("logs")
    run_dir = root / "squid_student" / RUN_NAME
    run_dir.mkdir(parents=True)
    env_cfg, _ = task_registry.get_cfgs("squid_mixed")
    env_cfg.env.num_envs = NUM_ENVS
    env_cfg.sim.device = "cpu"
    env_cfg.depth.enable = True
    for key, value in GRID.items():
        setattr(env_cfg.tunnel, key, value)
    cfg = SquidStudentCfg()
    s = cfg.student
    s.cnn_channels, s.depth_latent_dim, s.rnn_hidden_dim, s.mlp_hidden_dims = [4, 8, 8], 16, 16, [32]
    env = task_registry.get("squid_mixed").env_class(env_cfg)
    save_run_config(str(run_dir), "squid_mixed", env_cfg, cfg)
    obs = env.get_observations()
    proprio_dim = sum(obs[g].shape[-1] for g in cfg.obs.student_groups)
    torch.manual_seed(0)
    student = make_student(s, proprio_dim, tuple(obs[cfg.obs.depth_group].shape[1:]), env.num_actions)
    with torch.no_grad():  # a non-trivial normaliser, so the export check covers it
        student.obs_normalizer._mean.uniform_(-0.5, 0.5)
        student.obs_normalizer._std.uniform_(0.5, 2.0)
    optimizer = torch.optim.Adam(student.parameters())
    torch.save({"student_state_dict": student.state_dict(), "optimizer_state_dict": optimizer.state_dict(),
                "iter": 0, "infos": {"env_state": env.get_state(), "teachers": []}}, run_dir / "model_0.pt")
    return root, run_dir, env, student


@pytest.fixture(scope="module")
def played(student_run, tmp_path_factory):
    """Run ``play.py --load_run <student run folder>`` without ``--task``; return (rrd, stdout)."""
    root, run_dir, _, _ = student_run
    rrd = tmp_path_factory.mktemp("play") / "student.rrd"
    args = [f"--load_run={run_dir}", f"--num_envs={NUM_ENVS}", f"--steps={STEPS}", "--device=cpu"]
    return run_play(args, root, rrd, timeout=300)


def test_student_play_logs_tunnel_depth_and_height_scan(played):
    from squid.viz.rerun_logger import ENTITY_PATHS

    rrd, stdout = played
    assert f"rerun {rrd}" in stdout and "(model_0.pt)" in stdout
    entities = read_back(rrd)
    assert entities["/world/tunnel/0"][0]  # the tunnel courses: once, static
    for i in range(NUM_ENVS):
        for template in ENTITY_PATHS + ("world/env_{i}/height_scan", "depth/env_{i}/raw", "depth/env_{i}/augmented"):
            path = "/" + template.format(i=i)
            assert path in entities, path
            static, steps = entities[path]
            assert not static and steps == list(range(STEPS)), (path, steps)
    assert entities["/scalars/env_0/reward/collision"][1] == list(range(STEPS))  # env.reward_terms


def test_student_recording_reads_back_sensors(played):
    from squid.viz.render_frames import read_recording

    data = read_recording(str(played[0]))
    raw, aug = data.images[(0, "raw")][1][-1], data.images[(0, "augmented")][1][-1]
    assert raw.shape == aug.shape == (48, 64)
    assert 0.0 < raw.max() <= 3.0 + 1e-4 and 0.0 <= aug.min() and aug.max() <= 1.0  # metres vs normalised
    scan = data.height_scan[0][1][-1]
    assert scan.shape[1] == 3 and len(scan) > 50


def test_student_export_matches_student(student_run, played):
    """The script exported student.pt/.onnx via squid.distill.export; both step like the student on env inputs."""
    from squid.runs.export import EXPORT_ATOL, check_export
    from squid.runs.policy import StudentActor

    _, run_dir, env, student = student_run
    out = run_dir / "exported"
    assert {"student.pt", "student.onnx", "export.json"} <= set(os.listdir(out)) and "exported onnx" in played[1]
    obs = env.get_observations().clone()
    obs["student"] = torch.randn_like(obs["student"])
    policy = StudentActor(student.eval(), {"student_groups": ["student"], "depth_group": "depth"}, NUM_ENVS, "cpu")
    errors = check_export(policy, {"jit": str(out / "student.pt"), "onnx": str(out / "student.onnx")}, obs)
    assert errors["jit"] <= EXPORT_ATOL and errors["onnx"] <= EXPORT_ATOL


def test_student_policy_carries_and_resets_gru_state(student_run, monkeypatch):
    """load_actor rebuilds the student from config.json; its GRU state carries over steps, zeroed on done."""
    from squid.runs.policy import StudentActor, load_actor
    from squid.runs.run import find_run_of

    root, run_dir, env, student = student_run
    monkeypatch.setenv("SQUID_LOGS_DIR", str(root))
    # the three ways to name a student run
    assert find_run_of(None, str(run_dir)).run_dir == str(run_dir)
    assert find_run_of("squid_mixed", RUN_NAME).run_dir == str(run_dir)  # looked up among the student runs
    run = find_run_of(None, None, experiment="squid_student")
    assert run.run_dir == str(run_dir) and run.task == "squid_mixed" and run.algorithm == "DAgger"
    policy = load_actor(run, env)
    assert isinstance(policy, StudentActor)
    obs = env.get_observations()
    with torch.inference_mode():
        h0 = policy.hidden.clone()
        a1 = policy(obs)
        h1 = policy.hidden.clone()
        a2 = policy(obs)
        ref1, ref_h1 = student(*policy.inputs(obs), h0)
        ref2, _ = student(*policy.inputs(obs), ref_h1)
        assert torch.all(h0 == 0) and h1.abs().sum() > 0
        torch.testing.assert_close(a1, ref1)
        torch.testing.assert_close(a2, ref2)  # the state was carried: the second step used h1
        assert not torch.allclose(a1, a2)
        policy.reset(torch.tensor([True, False]))
        assert torch.all(policy.hidden[:, 0] == 0) and policy.hidden[:, 1].abs().sum() > 0


def test_sensor_and_panel_figures_render_from_the_recording(played, tmp_path):
    """render_sensors (depth + height scan) and render_panels write titled, captioned PNGs from the .rrd."""
    import os

    from squid.viz.render_frames import render_panels, render_sensors

    rrd = str(played[0])
    sensors = render_sensors(rrd, str(tmp_path / "s.png"), title="sensors", caption="a caption")
    panels = render_panels([(rrd, "student")], str(tmp_path / "p.png"), title="panels", caption="a caption")
    assert os.path.getsize(sensors) > 10_000 and os.path.getsize(panels) > 10_000
