"""Real-world scenarios: the CLI, the scenario protocol and env config, the scenario terrain, and a tiny CPU run.

The tiny run evaluates the 1-iteration squid_circle policy (conftest's ``tiny_run``) on the three scenarios with 2
trials and 30 steps, with the depth camera on so that the LiDAR-like noise model is checked in the env.
"""

import csv
import math
import os

import numpy as np
import pytest
import torch

from squid.eval.evaluate import evaluate, parse_args
from squid.tunnels import SCENARIOS, CourseOptions

TIMEOUT_OVERRIDE = "env.env.episode_length_s=0.5"


def test_cli_scenarios_default_to_ten_trials_and_reject_unknown_names():
    args = parse_args(["--policies", "x", "--scenarios", "real_circle", "real_gap"])
    assert args.scenarios == ["real_circle", "real_gap"] and args.trials == 10
    assert parse_args(["--policies", "x", "--scenarios", "all"]).scenarios == list(SCENARIOS)
    assert parse_args(["--policies", "x"]).trials == 50 and parse_args(["--policies", "x"]).scenarios == []
    assert parse_args(["--policies", "x", "--scenarios", "real_gap", "--trials", "3"]).trials == 3
    with pytest.raises(SystemExit):
        parse_args(["--policies", "x", "--scenarios", "real_square"])


def test_scenario_env_config(tiny_run):
    from squid.eval.policies import load_policy_run, make_kind
    from squid.eval.protocol import Protocol, eval_env_cfg, make_layout
    from squid.eval.scenarios import scenario_protocol

    run = load_policy_run(tiny_run)
    p = scenario_protocol(Protocol(classes=["circle"], trials=10), "real_triangle")
    assert p.classes == ["triangle"] and p.bands == ["real_triangle"] and p.max_variants == 1 and p.trials == 10
    layout = make_layout(p.trials, p.bands, p.seed, p.max_variants)
    assert layout.num_cols == 1 and np.all(layout.row == 0) and np.all(layout.col == 0)
    assert len(np.unique(layout.speed)) == 10  # trials differ in their command, not their course
    cfg = eval_env_cfg(run, make_kind(run), "triangle", layout, p, 10)
    t = cfg.tunnel
    assert t.scenario == "real_triangle" and t.num_rows == 1 and t.bands == [] and t.num_cols == 1
    assert cfg.depth.noise_model == "lidar" and cfg.depth.augment
    assert cfg.sim.nconmax >= 256 and cfg.sim.njmax >= 1024
    p2 = scenario_protocol(Protocol(classes=["circle"], overrides=["env.depth.noise_model=default"]), "real_gap")
    assert eval_env_cfg(run, make_kind(run), "gap", layout, p2, 10).depth.noise_model == "default"  # override wins
    plain = eval_env_cfg(run, make_kind(run), "circle", make_layout(2, ["low"], 0), Protocol(classes=["circle"]), 2)
    assert plain.tunnel.scenario == "" and plain.depth.noise_model == "default"  # class x band runs unchanged


def test_scenario_terrain_one_row_of_fixed_courses():
    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg
    from squid.envs.squid.tunnel_terrain import TunnelTerrain

    tc = TunnelRobotCfg().tunnel
    assert tc.scenario == ""
    tc.scenario, tc.num_cols, tc.num_rows, tc.num_blocks = "real_triangle", 2, 6, 3
    terrain = TunnelTerrain(tc, torch.device("cpu"))
    assert (terrain.num_rows, terrain.num_cols) == (1, 2) and terrain.bands is None
    assert torch.all(terrain.class_index == 0) and torch.all(terrain.band_index == 2)  # triangle, high band
    opt = CourseOptions()
    np.testing.assert_allclose(terrain.length.numpy(), opt.entry_length + opt.lead_length + 3.0 + opt.exit_length, rtol=1e-6)
    # the walkway moves up the 40 deg floor by w; the uphill foot (w + 0.19 m across) sits (w + 0.19) tan(40) higher
    floor = terrain.cl_floor[0, 0].numpy()
    w = terrain.cl_points[0, 0, :, 1].numpy() - terrain.grid.origins[0, 0][1]  # the course runs along +x
    assert np.all(np.isfinite(floor)) and np.all(w > 0.0)
    np.testing.assert_allclose(floor, (w + 0.19) * math.tan(math.radians(40)), atol=0.01)


def test_tiny_scenario_evaluation_end_to_end(tiny_run, tmp_path):
    from squid.envs.sensors.depth_augment import noise_model_cfg

    seen = []

    def on_env(env, actor):
        aug = env.depth_augmentation.cfg
        seen.append((env.terrain.scenario, env.terrain.num_rows, env.terrain.num_cols,
                     aug == noise_model_cfg("lidar", env.cfg.depth.max_range), float(env.course_length[0])))

    argv = ["--policies", f"tiny={tiny_run}", "--scenarios", "real_circle", "real_triangle", "real_gap",
            "--trials", "2", "--max_steps", "30", "--name", "rw", "--out_root", str(tmp_path), TIMEOUT_OVERRIDE,
            "env.depth.enable=True"]
    paths = evaluate(parse_args(argv), on_env=on_env)
    assert [s[0] for s in seen] == ["real_circle", "real_triangle", "real_gap"]
    opt = CourseOptions()
    length = opt.entry_length + opt.lead_length + 3.0 + opt.exit_length  # the approach, three 1 m segments, the exit
    assert all(s[1:4] == (1, 1, True) and s[4] == pytest.approx(length) for s in seen), seen
    out = tmp_path / "rw"
    for f in ("trials.csv", "results.csv", "results.md", "scenarios.png"):
        assert (out / f).is_file() and os.path.getsize(out / f) > 0, f
    assert set(paths) == {"trials", "results", "markdown", "fig_scenarios"}
    with open(out / "trials.csv") as f:
        trials = list(csv.DictReader(f))
    assert [(t["scenario"], int(t["trial"])) for t in trials] == [(s, k) for s in SCENARIOS for k in (0, 1)]
    assert {t["tunnel_class"] for t in trials} == {"circle", "triangle", "gap"}
    for t in trials:
        assert float(t["course_length"]) == pytest.approx(length) and int(t["num_blocks"]) == 3
        assert 0.0 < float(t["time"]) <= 0.5 + 0.021  # every trial ended (time-out or an early failure) in 30 steps
        assert int(t["truncated"]) == 0
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["scenario"] for r in rows] == list(SCENARIOS) and all(int(r["trials"]) == 2 for r in rows)
    for r in rows:
        covered = np.mean([float(t["progress"]) / length for t in trials if t["scenario"] == r["scenario"]])
        assert float(r["covered_fraction"]) == pytest.approx(covered, abs=1e-4)
        assert float(r["realworld_success"]) == 0.0  # 0.5 s cannot cover 80 % of 4.3 m
        assert 0.0 <= float(r["realworld_success_lo"]) <= float(r["realworld_success_hi"]) <= 1.0
    assert {r["scenario"]: float(r["paper_realworld_success"]) for r in rows} == {
        "real_circle": 0.7, "real_triangle": 0.6, "real_gap": 0.8}
    md = (out / "results.md").read_text()
    assert "| tiny | real_triangle | equilateral triangle, edge 0.60 m, floor inclined 40 deg | 2 |" in md
