"""Results of an evaluation: per-cell summaries with intervals, trials.csv, results.csv, results.md and figures."""

from __future__ import annotations

import csv
import math
import os

import numpy as np

from squid.eval.metrics import trial_metrics
from squid.eval.stats import bootstrap_mean, bootstrap_ratio, wilson
from squid.tunnels import BANDS, TUNNEL_CLASSES

TRIAL_FIELDS = ("policy", "tunnel_class", "band", "trial", "col", "speed", "success", "failed", "reason", "timeout",
                "truncated", "time", "progress", "start", "course_length", "num_blocks", "collisions", "energy", "steps",
                "passable", "section")
REASON_NAMES = ("none", "contact", "orientation", "left_tunnel")


def concat(parts: list[dict]) -> dict[str, np.ndarray]:
    """Join per-trial dicts of arrays (one per policy and class) into one."""
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def summarize(trials: dict[str, np.ndarray], seed: int = 0) -> list[dict]:
    """Return one row per (policy, class, band): rates with Wilson intervals, means with bootstrap intervals."""
    m = trial_metrics(trials)
    rows = []
    keys = sorted({(p, c, b) for p, c, b in zip(trials["policy"], trials["tunnel_class"], trials["band"])},
                  key=lambda k: (list(dict.fromkeys(trials["policy"])).index(k[0]), _order(TUNNEL_CLASSES, k[1]),
                                 _order(BANDS, k[2])))
    for policy, cls, band in keys:
        sel = (trials["policy"] == policy) & (trials["tunnel_class"] == cls) & (trials["band"] == band)
        n = int(sel.sum())
        row = {"policy": policy, "tunnel_class": cls, "band": band, "trials": n}
        for name in ("success", "realworld_success"):
            k = int(m[name][sel].sum())
            lo, hi = wilson(k, n)
            row.update({f"{name}": k / n, f"{name}_lo": lo, f"{name}_hi": hi, f"{name}_count": k})
        mean, lo, hi = bootstrap_mean(m["time_per_segment"][sel], seed=seed)
        row.update({"time_per_segment": mean, "time_per_segment_lo": lo, "time_per_segment_hi": hi})
        for name, total in (("collisions_per_m", "collisions"), ("energy_per_m", "energy")):
            ratio, lo, hi = bootstrap_ratio(trials[total][sel], m["distance"][sel], seed=seed)  # pooled over trials
            row.update({name: ratio, f"{name}_lo": lo, f"{name}_hi": hi})
        row["distance"] = float(m["distance"][sel].mean())
        row["covered_fraction"] = float(m["covered_fraction"][sel].mean())
        reasons = np.asarray(trials["reason"][sel], dtype=int)
        for k, r in enumerate(REASON_NAMES[1:], start=1):
            row[f"fail_{r}"] = int((reasons == k).sum())
        if "passable" in trials:  # share of the cell's courses that admit a static Go2 posture (articulated study)
            row["passable"] = float(np.asarray(trials["passable"][sel], bool).mean())
        row["timeouts"] = int(np.asarray(trials["timeout"][sel], bool).sum())
        row["truncated"] = int(np.asarray(trials["truncated"][sel], bool).sum())
        rows.append(row)
    return rows


def pooled_success(trials: dict[str, np.ndarray]) -> list[dict]:
    """Return per policy the success rate over every trial (all classes and bands) with its Wilson interval."""
    ok = trial_metrics(trials)["success"]
    out = []
    for p in dict.fromkeys(trials["policy"]):
        sel = trials["policy"] == p
        k, n = int(ok[sel].sum()), int(sel.sum())
        lo, hi = wilson(k, n)
        out.append({"policy": p, "success": k / n, "success_lo": lo, "success_hi": hi, "trials": n})
    return out


def _order(seq, x) -> int:
    return list(seq).index(x) if x in seq else len(seq)


def write_csv(path: str, rows: list[dict], fields=None) -> str:
    """Write rows of dicts to ``path`` (columns: ``fields`` or the first row's keys)."""
    fields = list(fields or (rows[0].keys() if rows else []))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return path


def trial_rows(trials: dict[str, np.ndarray]) -> list[dict]:
    """Return the per-trial records as rows (for trials.csv)."""
    n = len(trials["policy"])
    return [{k: _plain(trials[k][i]) for k in TRIAL_FIELDS if k in trials} for i in range(n)]


def _plain(v):
    if isinstance(v, (np.bool_, bool)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return round(float(v), 6)
    return v.item() if hasattr(v, "item") else v


def _fmt(v, lo, hi, pct=False, digits=2) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    s = 100.0 if pct else 1.0
    f = f"{{:.{0 if pct else digits}f}}"
    return f"{f.format(v * s)} [{f.format(lo * s)}, {f.format(hi * s)}]"


def markdown(rows: list[dict], pooled: list[dict], meta: dict, sections: list[str] | None = None) -> str:
    """Return results.md: the protocol, the policy x class x band table, the pooled success and, given the
    table lines of ``squid.eval.sections.markdown``, where the failed and timed-out trials ended."""
    lines = [f"# Evaluation: {meta.get('name', '')}", ""]
    lines += [f"- {k}: {v}" for k, v in meta.items() if k != "name"]
    lines += ["", "Success = exit reached without a reset-causing failure; RW = real-world criterion (>= 80 % of "
              "the course length covered before the episode ended); time per segment = episode time / blocks, over "
              "successes; collisions/m and energy/m (Eq. 2) pooled over the cell's trials (sum / sum of distances "
              "travelled); 95 % intervals in brackets: Wilson for rates, seeded bootstrap over trials otherwise.", "",
              "| policy | class | band | n | success % | RW success % | time/segment [s] | collisions/m | energy/m [J/m] "
              "| failures (contact/tilt/left) | time-outs |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    marked = any("passable" in r for r in rows)
    if marked:  # the static articulated passability of each cell's courses (docs/TUNNELS.md)
        lines[-2] += " passable courses % |"
        lines[-1] += "---|"
    for r in rows:
        lines.append(
            f"| {r['policy']} | {r['tunnel_class']} | {r['band']} | {r['trials']} "
            f"| {_fmt(r['success'], r['success_lo'], r['success_hi'], pct=True)} "
            f"| {_fmt(r['realworld_success'], r['realworld_success_lo'], r['realworld_success_hi'], pct=True)} "
            f"| {_fmt(r['time_per_segment'], r['time_per_segment_lo'], r['time_per_segment_hi'])} "
            f"| {_fmt(r['collisions_per_m'], r['collisions_per_m_lo'], r['collisions_per_m_hi'])} "
            f"| {_fmt(r['energy_per_m'], r['energy_per_m_lo'], r['energy_per_m_hi'], digits=0)} "
            f"| {r['fail_contact']}/{r['fail_orientation']}/{r['fail_left_tunnel']} | {r['timeouts']} |"
            + ((f" {100 * r['passable']:.0f} |" if "passable" in r else " - |") if marked else ""))
    lines += ["", "## Success over all cells", "", "| policy | trials | success % |", "|---|---|---|"]
    lines += [f"| {p['policy']} | {p['trials']} | {_fmt(p['success'], p['success_lo'], p['success_hi'], pct=True)} |"
              for p in pooled]
    if sections:
        lines += ["", "## Where the trials that did not succeed ended", "",
                  "Section of each trial's furthest base position along the centreline (trials.csv `section`).", ""]
        lines += sections
    return "\n".join(lines) + "\n"


def section_lines(trials: dict[str, np.ndarray]) -> list[str] | None:
    """Return the 'where trials ended' table lines, or None for trials without a section column."""
    from squid.eval.sections import markdown as sections_markdown, where_ended

    return sections_markdown(where_ended(trials)) if "section" in trials else None


def write_report(out_dir: str, trials: dict[str, np.ndarray], meta: dict, ablations: list[str] | None = None,
                 seed: int = 0) -> dict[str, str]:
    """Write trials.csv, results.csv, results.md and the figures into ``out_dir``; return their paths."""
    from squid.eval import figures

    os.makedirs(out_dir, exist_ok=True)
    rows, pooled = summarize(trials, seed), pooled_success(trials)
    paths = {"trials": write_csv(os.path.join(out_dir, "trials.csv"), trial_rows(trials), TRIAL_FIELDS),
             "results": write_csv(os.path.join(out_dir, "results.csv"), rows)}
    paths["markdown"] = os.path.join(out_dir, "results.md")
    with open(paths["markdown"], "w") as f:
        f.write(markdown(rows, pooled, meta, section_lines(trials)))
    paths.update(figures.success_vs_difficulty(rows, out_dir))
    paths.update(figures.radar(rows, out_dir))
    if ablations:
        paths.update(figures.ablation_bars(pooled, ablations, out_dir))
    return paths
