"""A tiny CPU evaluation end to end: 2 trials, one band, one class, through the CLI's entry point.

The recorded figures must be those of each env's finished first episode: a wrapper around ``env.reset_idx``
snapshots the episode's buffers just before ``step`` resets them, and the records must equal the snapshot.
"""

import csv
import os

import numpy as np
import pytest
import torch

from squid.eval.evaluate import evaluate, parse_args


def test_tiny_evaluation_end_to_end(tiny_run, tmp_path):
    seen = {}

    def on_env(env, actor):
        seen["speeds"] = env.commands[:, 0].clone()
        seen["start"] = env.progress.clone()
        snap = {k: torch.full((env.num_envs,), float("nan")) for k in ("progress", "energy", "collisions", "time")}
        original = env.reset_idx

        def reset_idx(mask):
            first = mask.cpu() & torch.isnan(snap["time"])
            for k, v in (("progress", env.progress), ("energy", env.energy_buf), ("collisions", env.collision_count),
                         ("time", env.episode_length_buf * env.step_dt)):
                snap[k] = torch.where(first, v.float().cpu(), snap[k])
            original(mask)

        env.reset_idx = reset_idx
        seen["snap"] = snap

    # a 1 s episode limit makes every trial end (time-out) within the 60 steps
    argv = ["--policies", f"tiny={tiny_run}", "--classes", "circle", "--bands", "low", "--trials", "2",
            "--max_steps", "60", "--name", "tiny", "--out_root", str(tmp_path), "env.env.episode_length_s=1.0"]
    paths = evaluate(parse_args(argv), on_env=on_env)
    out = tmp_path / "tiny"
    for f in ("trials.csv", "results.csv", "results.md", "success_vs_difficulty.png", "radar.png"):
        assert (out / f).is_file() and os.path.getsize(out / f) > 0, f
    assert "fig_ablations" not in paths
    with open(out / "trials.csv") as f:
        trials = list(csv.DictReader(f))
    assert [int(t["trial"]) for t in trials] == [0, 1] and {t["band"] for t in trials} == {"low"}
    snap = seen["snap"]
    assert not torch.isnan(snap["time"]).any(), "every trial must have finished"
    for i, t in enumerate(trials):
        assert float(t["time"]) == pytest.approx(float(snap["time"][i]), abs=1e-5)
        assert float(t["time"]) == pytest.approx(1.0, abs=0.021)  # the episode, not the respawned one
        assert float(t["progress"]) == pytest.approx(float(snap["progress"][i]), abs=1e-4)
        assert float(t["energy"]) == pytest.approx(float(snap["energy"][i]), rel=1e-4)
        assert float(t["collisions"]) == pytest.approx(float(snap["collisions"][i]), abs=1e-3)
        assert float(t["energy"]) > 0
        assert float(t["start"]) == pytest.approx(float(seen["start"][i]), abs=1e-5)
        assert float(t["speed"]) == pytest.approx(float(seen["speeds"][i]), abs=1e-5)
        assert int(t["timeout"]) + int(t["failed"]) + int(t["success"]) >= 1 and int(t["truncated"]) == 0
    with open(out / "results.csv") as f:
        (row,) = list(csv.DictReader(f))
    assert row["policy"] == "tiny" and row["tunnel_class"] == "circle" and int(row["trials"]) == 2
    assert 0.0 <= float(row["success_lo"]) <= float(row["success"]) <= float(row["success_hi"]) <= 1.0
    assert np.isfinite(float(row["energy_per_m"]))
    assert "| tiny | circle | low | 2 |" in (out / "results.md").read_text()


def test_report_survives_a_crash_in_a_later_run(tiny_run, tmp_path):
    """A run cut short (time limit, lost machine) keeps the report of the policy-class runs it finished."""
    calls = []

    def on_env(env, actor):
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("machine taken back")

    argv = ["--policies", f"first={tiny_run}", f"second={tiny_run}", "--classes", "circle", "--bands", "low",
            "--trials", "1", "--max_steps", "20", "--name", "cut", "--out_root", str(tmp_path),
            "env.env.episode_length_s=0.2"]
    with pytest.raises(RuntimeError, match="taken back"):
        evaluate(parse_args(argv), on_env=on_env)
    out = tmp_path / "cut"
    with open(out / "trials.csv") as f:
        assert {t["policy"] for t in csv.DictReader(f)} == {"first"}
    assert "- runs done: 1 of 2" in (out / "results.md").read_text()
