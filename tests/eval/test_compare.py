"""Student against teachers: counts per class and band from a written report, pooled over bands, bad labels refused."""

import numpy as np
import pytest

from squid.eval.compare import compare, main, markdown, read_results
from squid.eval.report import write_report

# (policy, class) -> successes in bands low, medium, high out of 4 trials each
WINS = {("student", "circle"): (4, 2, 0), ("circle", "circle"): (4, 4, 1),
        ("student", "gap"): (3, 3, 3), ("gap", "gap"): (4, 2, 0), ("circle", "gap"): (0, 0, 0)}


def _trials():
    cols = {k: [] for k in ("policy", "tunnel_class", "band", "trial", "success")}
    for (pol, cls), wins in WINS.items():
        for band, k in zip(("low", "medium", "high"), wins):
            for t in range(4):
                for name, v in zip(cols, (pol, cls, band, t, t < k)):
                    cols[name].append(v)
    n = len(cols["policy"])
    ok = np.array(cols["success"], bool)
    return {"policy": np.array(cols["policy"]), "tunnel_class": np.array(cols["tunnel_class"]),
            "band": np.array(cols["band"]), "trial": np.array(cols["trial"], dtype=np.int64),
            "col": np.zeros(n, np.int64), "speed": np.full(n, 0.5), "success": ok, "failed": ~ok,
            "reason": np.where(ok, 0, 1).astype(np.int64), "timeout": np.zeros(n, bool), "truncated": np.zeros(n, bool),
            "time": np.full(n, 9.0), "progress": np.where(ok, 5.0, 1.0), "start": np.zeros(n),
            "course_length": np.full(n, 5.0), "num_blocks": np.full(n, 3, np.int64), "collisions": np.ones(n),
            "energy": np.full(n, 100.0), "steps": np.full(n, 400, np.int64)}


@pytest.fixture
def folder(tmp_path):
    write_report(str(tmp_path), _trials(), {"name": "t"})
    return str(tmp_path)


def test_counts_per_band_and_pooled(folder):
    table = compare(read_results(folder), "student", {"circle": "circle", "gap": "gap"})
    got = {(r["tunnel_class"], r["band"]): (r["teacher_success"], r["student_success"]) for r in table}
    assert got[("circle", "medium")] == ((4, 4), (2, 4))
    assert got[("circle", "all")] == ((9, 12), (6, 12))
    assert got[("gap", "all")] == ((6, 12), (9, 12))
    ratios = {(r["tunnel_class"], r["band"]): r["ratio"] for r in table}
    assert ratios[("gap", "all")] == pytest.approx(1.5) and np.isnan(ratios[("gap", "high")])  # teacher 0/4
    md = markdown(table)
    assert "| circle | **all** | circle | 9/12 (75 %) | 6/12 (50 %) | 0.67 |" in md
    assert "| gap | high | gap | 0/4 (0 %) | 3/4 (75 %) | - |" in md


def test_cli_defaults_to_the_evaluated_experts(folder, capsys):
    main([folder])
    out = capsys.readouterr().out
    assert "| gap | **all** | gap |" in out and "| triangle |" not in out


def test_unknown_labels_are_named(folder):
    with pytest.raises(ValueError, match=r"\['pupil'\].*evaluated"):
        compare(read_results(folder), "pupil", {"circle": "circle"})
    with pytest.raises(SystemExit):
        main([folder, "--teachers", "tube=circle"])
    with pytest.raises(FileNotFoundError, match="no results.csv"):
        read_results(folder + "/nowhere")
