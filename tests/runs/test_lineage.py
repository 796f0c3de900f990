"""``squid.runs.lineage``: a run's chain of resumed legs, read back from each leg's config.json."""

from __future__ import annotations

import glob
import json
import os

import pytest

from squid.runs.lineage import chain, main, read_leg, table


def _run(root, exp, name, device, envs, last, resumed_from=""):
    d = root / exp / name
    d.mkdir(parents=True)
    cfg = {"task": exp, "env_cfg": {"env": {"num_envs": envs}, "sim": {"device": device}},
           "train_cfg": {"runner": {"num_steps_per_env": 24, "resumed_from": resumed_from}}}
    (d / "config.json").write_text(json.dumps(cfg))
    for it in (last // 2, last):  # an interval checkpoint and the last
        (d / f"model_{it}.pt").write_text("")
    return d


def test_a_chain_is_followed_across_machines_to_its_fresh_start(tmp_path, capsys):
    _run(tmp_path, "squid_gap", "a", "cuda:0", 4096, 300)
    _run(tmp_path, "squid_gap", "b", "cpu", 128, 1000, "/tmp/s13/logs/squid_gap/a/model_300.pt")
    c = _run(tmp_path, "squid_gap", "c", "cuda:0", 8192, 1100, "/tmp/squid_logs/squid_gap/b/model_1000.pt")
    legs, missing = chain(str(c))
    assert [l.run.rsplit("/", 1)[1] for l in legs] == ["a", "b", "c"] and missing == ""
    assert [(l.first, l.last) for l in legs] == [(0, 300), (301, 1000), (1001, 1100)]
    assert legs[1].env_steps == 700 * 128 * 24 and legs[2].env_steps == 100 * 8192 * 24
    main([str(c)])
    out = capsys.readouterr().out
    gpu, cpu = (301 * 4096 + 100 * 8192) * 24 / 1e6, 700 * 128 * 24 / 1e6
    assert f"env-steps: {gpu:.1f} M on the GPU + {cpu:.1f} M on the CPU ({gpu + cpu:.1f} M)" in out
    assert "| b | cpu | 128 | 301-1000 | 2.15 M |" in out


def test_a_branch_from_an_interval_checkpoint_counts_the_legs_up_to_it(tmp_path):
    _run(tmp_path, "x", "a", "cpu", 4, 100)  # model_50 and model_100
    b = _run(tmp_path, "x", "b", "cpu", 4, 90, "/elsewhere/x/a/model_50.pt")
    legs, _ = chain(str(b))
    assert [(l.first, l.last) for l in legs] == [(0, 50), (51, 90)]


def test_a_chain_that_leaves_the_logs_says_where(tmp_path):
    c = _run(tmp_path, "squid_student", "c", "cuda:0", 4096, 773, "/tmp/squid_logs/squid_student/gone/model_629.pt")
    legs, missing = chain(str(c))
    assert len(legs) == 1 and missing.endswith("gone/model_629.pt")
    assert "earlier legs not here: /tmp/squid_logs/squid_student/gone/model_629.pt" in table(str(c))
    assert "in the legs here" in table(str(c))


def test_a_loop_of_resumes_ends(tmp_path):
    _run(tmp_path, "x", "a", "cpu", 4, 10, "/elsewhere/x/b/model_20.pt")
    b = _run(tmp_path, "x", "b", "cpu", 4, 20, "/elsewhere/x/a/model_10.pt")
    legs, missing = chain(str(b))
    assert len(legs) == 2 and missing.endswith("b/model_20.pt")


def test_bad_folders_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="config.json is missing: not a run folder"):
        read_leg(str(tmp_path))
    d = _run(tmp_path, "x", "a", "cpu", 4, 10, "/elsewhere/x/b/checkpoint.bin")
    with pytest.raises(ValueError, match="does not name a model_<it>.pt"):
        read_leg(str(d))


def test_the_committed_student_chain_reads():
    """Every committed run's config.json has what the chain needs (the newest student's here)."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    runs = sorted(glob.glob(os.path.join(root, "logs", "squid_student", "*", "config.json")))
    if not runs:
        pytest.skip("no committed student")
    legs, _ = chain(os.path.dirname(runs[-1]))
    assert legs and all(l.env_steps > 0 for l in legs)
