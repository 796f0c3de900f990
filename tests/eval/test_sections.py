"""Where trials ended: counts by course section, and the rebuild of an old folder's sections from its protocol."""

from collections import Counter

import numpy as np
import torch

from squid.eval.policies import make_kind
from squid.eval.protocol import Protocol, eval_env_cfg, make_layout
from squid.eval.sections import markdown, rebuild_sections, where_ended
from tests.eval.test_protocol import _run


def _trials():
    fails = dict(failed=[1, 1, 0, 0, 1, 0], timeout=[0, 0, 1, 0, 0, 1])
    return {"policy": np.array(["a"] * 6), "tunnel_class": np.array(["circle"] * 6),
            "band": np.array(["low"] * 3 + ["high"] * 3), "failed": np.array(fails["failed"], bool),
            "timeout": np.array(fails["timeout"], bool),
            "section": np.array(["block 2", "lead_in", "block 2", "exit", "passage 1-2", "block 1"])}


def test_counts_by_section_in_course_order():
    rows = where_ended(_trials())
    assert [(r["band"], r["failures"], r["timeouts"]) for r in rows] == [
        ("low", Counter({"block 2": 1, "lead_in": 1}), Counter({"block 2": 1})),
        ("high", Counter({"passage 1-2": 1}), Counter({"block 1": 1}))]
    lines = markdown(rows)
    assert lines[2] == "| a | circle | low | lead_in 1, block 2 1 | block 2 1 |"  # lead-in before block 2
    assert lines[3] == "| a | circle | high | passage 1-2 1 | block 1 1 |"


def test_rebuilt_sections_are_those_of_the_evaluation_grid(tmp_path):
    from squid.envs.squid.tunnel_terrain import TunnelTerrain

    # the policy trained on tapered courses with 16 variants: the evaluation grid must not depend on it
    run = _run(tmp_path, "tapered", ["tunnel.training_approach=True", "tunnel.block_floor=0.5", "tunnel.num_cols=16"])
    proto = Protocol(classes=["half_circle"], bands=["low", "high"], trials=3, seed=2)
    lay = make_layout(proto.trials, proto.bands, proto.seed)
    cfg = eval_env_cfg(run, make_kind(run), "half_circle", lay, proto, len(lay.row))
    courses = TunnelTerrain(cfg.tunnel, torch.device("cpu")).grid.courses
    # one trial ends in the middle of each of the course's first 7 sections, per course of the layout
    progress, want = [], []
    for r, c in zip(lay.row, lay.col):
        k = len(progress) % 7
        name, s0, s1 = courses[r][c].sections[k]
        progress.append(0.5 * (s0 + s1))
        want.append(name)
    trials = {"policy": np.array(["tapered"] * len(lay.row)), "tunnel_class": np.array(["half_circle"] * len(lay.row)),
              "band": np.array([proto.bands[r] for r in lay.row]), "col": lay.col, "progress": np.array(progress)}
    meta = {"bands": "low, high", "seed": "2", "course variants per band": "3", "blocks per course": "3"}
    assert rebuild_sections(trials, meta).tolist() == want
