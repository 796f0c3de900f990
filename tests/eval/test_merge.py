"""Merging per-class result folders: the merged report equals one over all trials; bad inputs are refused."""

import csv
import shutil

import numpy as np
import pytest

from squid.eval.merge import merge, read_meta, read_trials
from squid.eval.report import TRIAL_FIELDS, concat, summarize, write_report

OK = {("a", "circle"): [1, 1, 0], ("a", "gap"): [1, 0, 0], ("b", "circle"): [1, 1, 1], ("b", "gap"): [0, 0, 1]}


def _trials(cls):
    """Two policies x one class x band 'low' x 3 trials, with hand-chosen values (<= 6 decimals)."""
    ok = np.array([OK[p, cls] for p in ("a", "b")], dtype=bool).ravel()
    n = len(ok)
    return {"policy": np.array(["a"] * 3 + ["b"] * 3), "tunnel_class": np.array([cls] * n),
            "band": np.array(["low"] * n), "trial": np.tile(np.arange(3, dtype=np.int64), 2),
            "col": np.tile(np.array([0, 1, 0], dtype=np.int64), 2), "speed": np.tile([0.3125, 0.5, 0.75], 2),
            "success": ok, "failed": ~ok, "reason": np.where(ok, 0, np.tile([1, 2, 3], 2)).astype(np.int64),
            "timeout": np.zeros(n, bool), "truncated": np.array([0, 0, 0, 0, 0, 1], bool),
            "time": np.where(ok, 9.25, 4.5), "progress": np.where(ok, 5.4, np.tile([1.2, 2.4, 3.125], 2)),
            "start": np.full(n, 0.4), "course_length": np.full(n, 5.6), "num_blocks": np.full(n, 3, dtype=np.int64),
            "collisions": np.arange(n, dtype=float) * 1.5, "energy": np.linspace(80.0, 130.0, n),
            "steps": np.full(n, 450, dtype=np.int64), "passable": np.array([1, 1, 0, 1, 1, 0], bool),
            "section": np.where(ok, "exit", np.tile(["block 1", "lead_in", "passage 2-3"], 2))}


@pytest.fixture
def folders(tmp_path):
    out = []
    for cls in ("circle", "gap"):
        meta = {"name": cls, "policies": "a (ppo: x), b (ppo: y)", "ablations": "b (ppo: y)", "classes": cls,
                "trials per cell": 3, "seed": 3, "wall time [s]": 12.5 if cls == "circle" else 7.25, "host": cls}
        write_report(str(tmp_path / cls), _trials(cls), meta, ablations=["b"], seed=3)
        out.append(str(tmp_path / cls))
    return out


def test_read_trials_round_trips_exactly(tmp_path):
    t = _trials("circle")
    write_report(str(tmp_path), t, {"name": "t"})
    back = read_trials(str(tmp_path / "trials.csv"))
    assert list(back) == list(TRIAL_FIELDS)
    for k in TRIAL_FIELDS:
        assert back[k].dtype.kind == t[k].dtype.kind, k
        np.testing.assert_array_equal(back[k], t[k], err_msg=k)
    assert str(summarize(back)) == str(summarize(t))  # str: NaN time/segment compares equal


def test_merge_equals_summary_of_all_trials(tmp_path, folders):
    paths = merge(folders, str(tmp_path / "merged"))
    with open(paths["results"]) as f:
        got = list(csv.DictReader(f))
    want = summarize(concat([_trials("circle"), _trials("gap")]), seed=3)  # the sources' seed
    assert len(got) == 4 and [(r["policy"], r["tunnel_class"]) for r in got] == [
        ("a", "circle"), ("a", "gap"), ("b", "circle"), ("b", "gap")]
    assert got == [{k: str(v) for k, v in r.items()} for r in want]
    assert [r["success"] for r in want] == pytest.approx([2 / 3, 1 / 3, 1.0, 1 / 3])
    assert "fig_ablations" in paths  # ablations taken from the sources' meta
    meta = read_meta(paths["markdown"])
    assert meta["name"] == "merged" and meta["sources"] == "circle, gap" and meta["classes"] == "circle, gap"
    assert meta["wall time [s]"] == "19.8" and meta["trials per cell"] == "3" and meta["seed"] == "3"
    assert "host" not in meta  # differs between the sources
    np.testing.assert_array_equal(read_trials(paths["trials"])["success"],
                                  np.concatenate([_trials("circle")["success"], _trials("gap")["success"]]))


def test_duplicate_trials_name_the_folder(tmp_path, folders):
    dup = tmp_path / "circle_again"
    shutil.copytree(folders[0], dup)
    with pytest.raises(ValueError, match="circle_again.*already in .*circle"):
        merge(folders + [str(dup)], str(tmp_path / "merged"))


def test_replace_takes_a_later_folders_cells_whole(tmp_path, folders):
    """--replace: the circle cells re-evaluated (policy a only) replace a's circle trials; b's circle ones stay."""
    t = _trials("circle")
    a = t["policy"] == "a"
    redo = {k: v[a] for k, v in t.items()}
    redo["success"] = np.array([0, 0, 0], bool)
    write_report(str(tmp_path / "redo"), redo, {"name": "redo", "seed": 3})
    paths = merge(folders + [str(tmp_path / "redo")], str(tmp_path / "merged"), replace=True)
    back = read_trials(paths["trials"])
    cell = (back["policy"] == "a") & (back["tunnel_class"] == "circle")
    assert cell.sum() == 3 and not back["success"][cell].any(), "a's circle trials are the re-evaluated ones"
    assert len(back["policy"]) == 12, "nothing else dropped: b's circle and both gap cells are kept"
    with pytest.raises(ValueError, match="already in"):  # without --replace the repeat is refused
        merge(folders + [str(tmp_path / "redo")], str(tmp_path / "merged2"))


def test_folder_without_trials_is_refused(tmp_path, folders):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="empty: no trials.csv"):
        merge(folders + [str(tmp_path / "empty")], str(tmp_path / "merged"))
    assert not (tmp_path / "merged").exists()


def test_merge_says_how_far_cut_short_sources_got(tmp_path):
    out = []
    for cls, done in (("circle", "2 of 2"), ("gap", "1 of 2")):
        write_report(str(tmp_path / cls), _trials(cls), {"name": cls, "runs done": done}, seed=3)
        out.append(str(tmp_path / cls))
    meta = read_meta(merge(out, str(tmp_path / "merged"))["markdown"])
    assert meta["runs done"] == "circle: 2 of 2, gap: 1 of 2"


def test_checkpoints_are_shown_as_the_repo_names_them(tmp_path, monkeypatch):
    from squid.eval.evaluate import _shown

    monkeypatch.setenv("SQUID_LOGS_DIR", str(tmp_path / "squid_logs"))  # the GPU machine's logs root
    assert _shown(str(tmp_path / "squid_logs" / "squid_gap" / "r" / "model_3.pt")) == "logs/squid_gap/r/model_3.pt"
    assert _shown(str(tmp_path / "elsewhere.pt")) == str(tmp_path / "elsewhere.pt")


def test_the_passable_mark_reaches_the_results_table(tmp_path):
    t = _trials("circle")
    write_report(str(tmp_path), t, {"name": "t"})
    rows = summarize(t)
    for r in rows:
        sel = (t["policy"] == r["policy"]) & (t["band"] == r["band"])
        assert r["passable"] == pytest.approx(t["passable"][sel].mean())
    text = (tmp_path / "results.md").read_text()
    assert "passable courses % |" in text
