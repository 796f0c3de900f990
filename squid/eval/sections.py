"""Where trials end: the course section (entry, lead-in, block k, passage k-k+1, ...) of each trial's furthest point.

A trial's ``progress`` is the furthest distance along the centreline its base reached (TunnelRobot.progress), so a
failed trial's section is where it got stuck or crashed. The evaluation records it per trial (trials.csv
``section``) and results.md counts failures and time-outs per section. For result folders written before the column
existed, ``python -m squid.eval.sections docs/results/<name>`` rebuilds the courses from the folder's protocol
(seed, course variants, blocks; the evaluation's canonical tunnel config) and prints the same table.
"""

from __future__ import annotations

import argparse
import os
from collections import Counter

import numpy as np


def trial_sections(courses, rows, cols, progress) -> np.ndarray:
    """Return per trial the section name of ``courses[row][col]`` that holds its ``progress`` (m)."""
    return np.array([courses[r][c].section_at(float(s)) for r, c, s in zip(np.asarray(rows).tolist(),
                                                                            np.asarray(cols).tolist(), progress)],
                    dtype=str)


def _course_order(name: str) -> tuple:
    """Sort key of a section name in course order (entry, lead_in, block 1, passage 1-2, block 2, ..., exit)."""
    head, _, num = name.partition(" ")
    k = int(num.split("-")[0]) if num else 0
    rank = {"entry": (0, 0), "lead_in": (1, 0), "lead_out": (3, 0), "exit": (4, 0)}
    return rank.get(head, (2, 2 * k + (head == "passage")))


def where_ended(trials: dict[str, np.ndarray]) -> list[dict]:
    """Return per (policy, class, band), in the trials' order, Counters of the sections where failures and
    time-outs ended (trials neither successful nor failed nor timed out, i.e. truncated, are left out)."""
    out: dict[tuple, dict] = {}
    for i in range(len(trials["policy"])):
        key = (str(trials["policy"][i]), str(trials["tunnel_class"][i]), str(trials["band"][i]))
        row = out.setdefault(key, {"policy": key[0], "tunnel_class": key[1], "band": key[2],
                                   "failures": Counter(), "timeouts": Counter()})
        if bool(trials["failed"][i]):
            row["failures"][str(trials["section"][i])] += 1
        elif bool(trials["timeout"][i]):
            row["timeouts"][str(trials["section"][i])] += 1
    return list(out.values())


def _counts(c: Counter) -> str:
    return ", ".join(f"{name} {c[name]}" for name in sorted(c, key=_course_order)) or "–"


def markdown(rows: list[dict]) -> list[str]:
    """Return the lines of the 'where trials ended' table of results.md."""
    lines = ["| policy | class | band | failures by section | time-outs by section |", "|---|---|---|---|---|"]
    lines += [f"| {r['policy']} | {r['tunnel_class']} | {r['band']} | {_counts(r['failures'])} "
              f"| {_counts(r['timeouts'])} |" for r in rows]
    return lines


def rebuild_sections(trials: dict[str, np.ndarray], meta: dict) -> np.ndarray:
    """Return the section of every trial of a folder without a section column, from its protocol's courses.

    The grid is the one ``squid.eval.protocol.eval_env_cfg`` gives the env: the canonical tunnel config with
    the folder's bands as rows, ``course variants per band`` columns, its seed and blocks per course.
    """
    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg
    from squid.envs.squid.tunnel_terrain import course_options
    from squid.tunnels.grid import make_grid

    try:
        bands = [b.strip() for b in meta["bands"].split(",")]
        seed, cols, blocks = int(meta["seed"]), int(meta["course variants per band"]), int(meta["blocks per course"])
    except KeyError as e:
        raise ValueError(f"results.md names no {e} line; the protocol cannot be rebuilt") from None
    options = course_options(TunnelRobotCfg().tunnel)
    out = np.empty(len(trials["policy"]), dtype=object)
    for cls in dict.fromkeys(trials["tunnel_class"].tolist()):
        grid = make_grid((cls,), num_cols=cols, num_blocks=blocks, seed=seed, bands=tuple(bands), options=options)
        sel = trials["tunnel_class"] == cls
        rows = [bands.index(b) for b in trials["band"][sel]]
        out[sel] = trial_sections(grid.courses, rows, trials["col"][sel], trials["progress"][sel])
    return out.astype(str)


def main(argv: list[str] | None = None) -> str:
    """Print (and write to <folder>/sections.md) where the failed and timed-out trials of a result folder ended."""
    from squid.eval.merge import read_meta, read_trials

    p = argparse.ArgumentParser(description="Count a result folder's failures and time-outs by course section.")
    p.add_argument("folder", help="a docs/results/<name> folder (trials.csv, results.md)")
    args = p.parse_args(argv)
    path = os.path.join(args.folder, "trials.csv")
    if not os.path.isfile(path):
        raise SystemExit(f"{args.folder}: no trials.csv")
    trials = read_trials(path)
    if "section" not in trials:
        meta = read_meta(os.path.join(args.folder, "results.md"))
        if meta.get("scenarios"):
            raise SystemExit(f"{args.folder}: a scenario evaluation; sections are reported for class x band ones")
        trials["section"] = rebuild_sections(trials, meta)
    text = "\n".join(["# Where the trials that did not succeed ended", "",
                      "Section of each trial's furthest base position along the centreline "
                      "(`python -m squid.eval.sections`).", ""] + markdown(where_ended(trials))) + "\n"
    with open(os.path.join(args.folder, "sections.md"), "w") as f:
        f.write(text)
    print(text, end="")
    return text


if __name__ == "__main__":
    main()
