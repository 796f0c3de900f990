"""Merge evaluation result folders into one report.

Long evaluations run as parallel processes (one per tunnel class, say), each writing its own
docs/results/<name>/ with ``write_report``. This module reads their trials.csv back into the per-trial
arrays ``write_report`` takes, checks that no trial appears twice, and writes one report over all of them,
so the merged results.csv is exactly what a single run over every class would have written.
"""

from __future__ import annotations

import argparse
import csv
import os
import re

import numpy as np

from squid.eval.report import TRIAL_FIELDS, concat, write_report

STR_FIELDS = ("policy", "tunnel_class", "band")  # a cell of the report
TEXT_FIELDS = STR_FIELDS + ("section",)
INT_FIELDS = ("trial", "col", "reason", "num_blocks", "steps")  # reason: failure code (REASON_NAMES index)
BOOL_FIELDS = ("success", "failed", "timeout", "truncated", "passable")  # written as 0/1
KEY_FIELDS = STR_FIELDS + ("trial",)  # identifies a trial across folders; its cell is key[:len(STR_FIELDS)]


def _column(name: str, values: list[str]) -> np.ndarray:
    if name in BOOL_FIELDS:
        return np.array([v.strip().lower() in ("1", "1.0", "true") for v in values], dtype=bool)
    if name in INT_FIELDS:
        return np.asarray(values, dtype=float).astype(np.int64)  # the env writes codes as floats ("1.0")
    if name in TEXT_FIELDS or name not in TRIAL_FIELDS:
        return np.array(values, dtype=str)
    return np.asarray(values, dtype=float)


def read_trials(path: str) -> dict[str, np.ndarray]:
    """Read a trials.csv into the dict of per-trial arrays that ``write_report`` takes.

    Strings stay str arrays, bools come back from 0/1, integer fields as int64, the rest as float64; columns
    that are empty in every row (a field the run did not record) are left out.
    """
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    cols = {k: [r[k] for r in rows] for k in rows[0]}
    return {k: _column(k, v) for k, v in cols.items() if any(x != "" for x in v)}


def read_meta(path: str) -> dict[str, str]:
    """Return the protocol lines (``- key: value``) and the name of a results.md; {} if it is missing."""
    if not os.path.isfile(path):
        return {}
    with open(path) as f:
        lines = f.read().splitlines()
    meta = {"name": lines[0].partition(":")[2].strip()} if lines and lines[0].startswith("# Evaluation:") else {}
    for line in lines[2:]:
        if not line.startswith("- "):
            break
        k, sep, v = line[2:].partition(": ")
        if sep:
            meta[k] = v
    return meta


def _merged_meta(folders: list[str], trials: dict[str, np.ndarray], name: str) -> dict:
    """Keep the meta lines every source agrees on; recompute classes, bands, trials per cell and wall time."""
    metas = [read_meta(os.path.join(f, "results.md")) for f in folders]
    common = {k: v for k, v in metas[0].items()
              if k not in ("name", "runs done") and all(m.get(k) == v for m in metas[1:])}
    cells = {}
    for key in zip(*(trials[k] for k in STR_FIELDS)):
        cells[key] = cells.get(key, 0) + 1
    n = sorted(set(cells.values()))
    meta = {"name": name, "sources": ", ".join(os.path.basename(os.path.normpath(f)) for f in folders), **common,
            "classes": ", ".join(dict.fromkeys(trials["tunnel_class"])),
            "bands": ", ".join(dict.fromkeys(trials["band"])),
            "trials per cell": n[0] if len(n) == 1 else f"{n[0]}-{n[-1]}"}
    if any("runs done" in m for m in metas):  # sources cut short by a time limit say how far they got
        meta["runs done"] = ", ".join(f"{os.path.basename(os.path.normpath(f))}: {m.get('runs done', '?')}"
                                      for f, m in zip(folders, metas))
    meta.setdefault("policies", ", ".join(dict.fromkeys(trials["policy"])))
    try:
        meta["wall time [s]"] = round(sum(float(m["wall time [s]"]) for m in metas), 1)
    except (KeyError, ValueError):
        meta.pop("wall time [s]", None)
    return meta


def _drop_cells(part: dict[str, np.ndarray], cells: set) -> dict[str, np.ndarray]:
    """Return ``part`` without the trials whose (policy, class, band) is in ``cells``."""
    keep = np.array([key not in cells for key in zip(*(part[k].tolist() for k in STR_FIELDS))], dtype=bool)
    return {k: v[keep] for k, v in part.items()}


def merge(folders: list[str], out_dir: str, name: str | None = None, ablations: list[str] | None = None,
          seed: int | None = None, replace: bool = False) -> dict[str, str]:
    """Write one report over the trials of every result folder into ``out_dir``; return its paths.

    Raises ValueError when a folder has no trials.csv (or no trials) or repeats a (policy, class, band, trial)
    already seen. With ``replace`` a later folder's cells (policy, class, band) replace those cells of earlier
    folders instead, whole (a class re-evaluated after a protocol change). ``ablations`` defaults to the labels in
    the sources' common "ablations" line, ``seed`` (of the bootstrap intervals) to their common "seed" line, else
    0; ``name`` to the name of ``out_dir``.
    """
    if not folders:
        raise ValueError("merge needs at least one result folder")
    parts, seen = [], {}
    for folder in folders:
        path = os.path.join(folder, "trials.csv")
        if not os.path.isfile(path):
            raise ValueError(f"{folder}: no trials.csv")
        part = read_trials(path)
        if not part:
            raise ValueError(f"{folder}: trials.csv holds no trials")
        if replace:
            cells = set(zip(*(part[k].tolist() for k in STR_FIELDS)))
            parts = [_drop_cells(p, cells) for p in parts]
            seen = {key: f for key, f in seen.items() if key[:len(STR_FIELDS)] not in cells}
        for key in zip(*(part[k].tolist() for k in KEY_FIELDS)):
            if key in seen:
                raise ValueError(f"{folder}: trial {key} (policy, class, band, trial) already in {seen[key]}")
            seen[key] = folder
        parts.append(part)
    parts = [p for p in parts if len(p["policy"])]
    if any(set(p) != set(parts[0]) for p in parts):
        raise ValueError(f"trials.csv columns differ between {folders}")
    trials = concat(parts)
    meta = _merged_meta(folders, trials, name or os.path.basename(os.path.normpath(out_dir)))
    if ablations is None:
        ablations = re.findall(r"(?:^|, )([^,()]+?) \(", str(meta.get("ablations", "")))
    if seed is None:
        seed = int(meta["seed"]) if str(meta.get("seed", "")).lstrip("-").isdigit() else 0
    return write_report(out_dir, trials, meta, ablations, seed)


def main(argv: list[str] | None = None) -> dict[str, str]:
    """CLI: ``python -m squid.eval.merge --out docs/results/<name> <folder> <folder> ...``."""
    p = argparse.ArgumentParser(description="Merge evaluation result folders (e.g. one per class) into one report.")
    p.add_argument("folders", nargs="+", help="result folders holding trials.csv (and results.md)")
    p.add_argument("--out", required=True, help="folder of the merged report")
    p.add_argument("--name", default=None, help="report name (default: the name of --out)")
    p.add_argument("--ablations", nargs="*", default=None, help="ablation labels (default: from the sources' meta)")
    p.add_argument("--seed", type=int, default=None, help="bootstrap seed (default: the sources' seed, else 0)")
    p.add_argument("--replace", action="store_true",
                   help="a later folder's (policy, class, band) cells replace those of earlier folders")
    args = p.parse_args(argv)
    paths = merge(args.folders, args.out, args.name, args.ablations, args.seed, args.replace)
    for k, v in paths.items():
        print(f"[merge] {k}: {v}")
    return paths


if __name__ == "__main__":
    main()
