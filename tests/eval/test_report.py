"""Report from synthetic trials: per-cell table, intervals, figures and the ablation chart."""

import csv
import os

import matplotlib.image as plt_image
import numpy as np
import pytest

from squid.eval.figures import inverted_scores
from squid.eval.report import summarize, write_report


def _trials(policy, successes, n=10, cls="circle", band="low"):
    ok = np.arange(n) < successes
    return {"policy": np.full(n, policy, dtype=object), "tunnel_class": np.full(n, cls, dtype=object),
            "band": np.full(n, band, dtype=object), "trial": np.arange(n), "col": np.arange(n) % 5,
            "speed": np.full(n, 0.5), "success": ok, "failed": ~ok, "reason": np.where(ok, 0, 1), "timeout": np.zeros(n, bool),
            "truncated": np.zeros(n, bool), "time": np.full(n, 9.0), "progress": np.where(ok, 5.4, 2.4),
            "start": np.full(n, 0.4), "course_length": np.full(n, 5.6), "num_blocks": np.full(n, 3),
            "collisions": np.full(n, 10.0), "energy": np.full(n, 100.0), "steps": np.full(n, 450)}


def _png(path):
    """Return the RGB pixels of a written figure; a blank image fails."""
    image = plt_image.imread(path)[..., :3]
    assert image.std() > 0.01, f"{path} is blank"
    return image


def _cat(parts):
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def test_summary_of_known_counts():
    (row,) = summarize(_trials("a", 7))
    assert row["success"] == 0.7 and row["success_count"] == 7
    assert row["success_lo"] == pytest.approx(0.3968, abs=1e-3) and row["success_hi"] == pytest.approx(0.8922, abs=1e-3)
    assert row["realworld_success"] == 0.7  # 5.4 / 5.6 >= 0.8, 2.4 / 5.6 < 0.8
    assert row["time_per_segment"] == pytest.approx(3.0)
    d = 7 * 5.0 + 3 * 2.0  # distances travelled from the spawn
    assert row["collisions_per_m"] == pytest.approx(100.0 / d) and row["energy_per_m"] == pytest.approx(1000.0 / d)
    assert row["fail_contact"] == 3


def test_inverted_scores_make_the_best_one():
    s = inverted_scores({"a": 2.0, "b": 4.0, "c": float("nan")})
    assert s["a"] == 1.0 and s["b"] == 0.5 and np.isnan(s["c"])


def test_write_report_with_ablations(tmp_path):
    parts = [_trials(p, k, cls=c, band=b) for p, k in (("squid", 7), ("single_teacher", 3))
             for c in ("circle", "gap") for b in ("low", "high")]
    paths = write_report(str(tmp_path), _cat(parts), {"name": "t"}, ablations=["single_teacher"])
    assert sorted(paths) == ["fig_ablations", "fig_radar", "fig_success", "markdown", "results", "trials"]
    assert all(os.path.dirname(p) == str(tmp_path) for p in paths.values())
    # figure layouts follow the cells (matplotlib's figsize x dpi 120): a panel per class, a radar per band,
    # a bar for the reference policy and one per ablation
    assert _png(paths["fig_success"]).shape[:2] == (384, 2 * 432)
    assert _png(paths["fig_radar"]).shape[:2] == (432, 2 * 432)
    assert _png(paths["fig_ablations"]).shape[:2] == (384, int((1.4 * 2 + 1.5) * 120))
    with open(paths["trials"]) as f:
        assert len(list(csv.DictReader(f))) == len(parts) * 10
    with open(paths["results"]) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8 and [r["band"] for r in rows[:2]] == ["low", "high"]
    md = (tmp_path / "results.md").read_text()
    assert "| squid | circle | low | 10 | 70 [40, 89]" in md and "| single_teacher | 40 | 30 [" in md


def test_without_ablations_there_is_no_ablation_chart(tmp_path):
    paths = write_report(str(tmp_path), _trials("squid", 7), {"name": "t"})
    assert "fig_ablations" not in paths and not (tmp_path / "ablations.png").exists()
