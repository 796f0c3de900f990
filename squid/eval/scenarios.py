"""The paper's real-world testbed as named simulation scenarios (issue 8, item 5), run with the real-world protocol.

The courses are ``squid.tunnels.scenarios``: ``real_circle`` (r = 0.20 m), ``real_triangle`` (edge 0.60 m, floor
inclined 40 deg), ``real_gap`` (0.50 m opening), each of identical 1 m segments laid end to end (``--num_blocks``,
default 3) after the band courses' approach (an easy entry tapering into the tunnel's mouth) and before an exit
passage of the segments' section. Protocol (paper, Real-World Deployment):
10 trials per scenario, a trial succeeds when at least 80 % of the course length is covered before a reset
(``metrics.realworld_success``, the headline column; the exit criterion is reported beside it). Trials differ in
their forward-speed command and reset noise (drawn from (seed, trial) as in ``protocol``; the course is fixed),
and are identical across policies. Students see depth through the LiDAR-like noise model
(``depth.noise_model = "lidar"``, ``squid.envs.sensors.depth_augment.noise_model_cfg``).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from squid.envs.sensors.depth_augment import DepthAugmentationCfg, noise_model_cfg
from squid.tunnels.scenarios import SCENARIOS, SEGMENT_LENGTH, get_scenario  # noqa: F401  (re-exported)

REALWORLD_TRIALS = 10
PAPER_REALWORLD_SUCCESS = {"real_circle": 0.70, "real_triangle": 0.60, "real_gap": 0.80}  # the paper's robot


def lidar_depth_cfg(max_range: float = 3.0) -> DepthAugmentationCfg:
    """Return the LiDAR-like depth model: missing returns (range-dependent, patches) and range-dependent noise."""
    return noise_model_cfg("lidar", max_range)


def scenario_protocol(protocol, name: str):
    """Return ``protocol`` for scenario ``name``: its class, one row labelled by the name, one course variant."""
    sc = get_scenario(name)
    return dataclasses.replace(protocol, classes=[sc.tunnel_class], bands=[name], scenario=name, max_variants=1)


def run_scenario(policy, name: str, protocol, on_env=None) -> dict[str, np.ndarray]:
    """Evaluate one policy on one scenario; return per-trial arrays (``band`` holds the scenario name)."""
    from squid.eval.protocol import run_class

    p = scenario_protocol(protocol, name)
    out = run_class(policy, p.classes[0], p, on_env=on_env)
    out["scenario"] = np.full(len(out["policy"]), name, dtype=object)
    return out


def summarize_scenarios(trials: dict[str, np.ndarray], seed: int = 0) -> list[dict]:
    """Return one row per (policy, scenario) with report.summarize's figures, the geometry and the paper's rate."""
    from squid.eval.report import summarize

    rows = summarize(trials, seed)
    policies = list(dict.fromkeys(trials["policy"]))
    order = list(SCENARIOS)
    rows.sort(key=lambda r: (policies.index(r["policy"]), order.index(r["band"]) if r["band"] in order else len(order)))
    for r in rows:
        r["scenario"] = r["band"]
        sc = SCENARIOS.get(r["band"])
        r["geometry"] = sc.description if sc else ""
        r["paper_realworld_success"] = PAPER_REALWORLD_SUCCESS.get(r["band"], float("nan"))
    return rows


def markdown(rows: list[dict], meta: dict) -> str:
    """Return results.md of a scenario evaluation."""
    from squid.eval.report import _fmt

    lines = [f"# Real-world scenarios in simulation: {meta.get('name', '')}", ""]
    lines += [f"- {k}: {v}" for k, v in meta.items() if k != "name"]
    lines += ["", "RW success = at least 80 % of the course length covered before the episode ended (a reset-causing "
              "failure ends it): the paper's real-world criterion, its 10-trial rates in the 'paper' column. Exit "
              "success = exit reached without a failure. Means and intervals as in the class x band tables "
              "(Wilson for rates, seeded bootstrap otherwise, 95 %).", "",
              "| policy | scenario | geometry | n | RW success % | paper RW % | exit success % | time/segment [s] "
              "| collisions/m | energy/m [J/m] | covered | failures (contact/tilt/left) | time-outs |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        paper = r["paper_realworld_success"]
        lines.append(
            f"| {r['policy']} | {r['scenario']} | {r['geometry']} | {r['trials']} "
            f"| {_fmt(r['realworld_success'], r['realworld_success_lo'], r['realworld_success_hi'], pct=True)} "
            f"| {'–' if np.isnan(paper) else f'{100 * paper:.0f}'} "
            f"| {_fmt(r['success'], r['success_lo'], r['success_hi'], pct=True)} "
            f"| {_fmt(r['time_per_segment'], r['time_per_segment_lo'], r['time_per_segment_hi'])} "
            f"| {_fmt(r['collisions_per_m'], r['collisions_per_m_lo'], r['collisions_per_m_hi'])} "
            f"| {_fmt(r['energy_per_m'], r['energy_per_m_lo'], r['energy_per_m_hi'], digits=0)} "
            f"| {100 * r['covered_fraction']:.0f} % "
            f"| {r['fail_contact']}/{r['fail_orientation']}/{r['fail_left_tunnel']} | {r['timeouts']} |")
    return "\n".join(lines) + "\n"


def figure(rows: list[dict], out_dir: str) -> dict[str, str]:
    """Plot RW success (Wilson 95 % bars) per scenario and policy, with the paper's real-robot rate as a marker."""
    from squid.eval.figures import _plt

    plt = _plt()
    names = list(dict.fromkeys(r["scenario"] for r in rows))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    width = 0.8 / max(len(policies), 1)
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(names), 3.2))
    for k, p in enumerate(policies):
        sel = {r["scenario"]: r for r in rows if r["policy"] == p}
        x = [i + (k - (len(policies) - 1) / 2) * width for i, n in enumerate(names) if n in sel]
        rs = [sel[n] for n in names if n in sel]
        y = np.array([r["realworld_success"] for r in rs]) * 100
        err = np.array([[r["realworld_success"] - r["realworld_success_lo"],
                         r["realworld_success_hi"] - r["realworld_success"]] for r in rs]).T * 100
        ax.bar(x, y, width, yerr=err, capsize=3, label=p)
    paper = [PAPER_REALWORLD_SUCCESS.get(n, np.nan) * 100 for n in names]
    ax.plot(range(len(names)), paper, "k*", markersize=10, label="paper (real robot)")
    ax.set_xticks(range(len(names)), names)
    ax.set_ylim(0, 105)
    ax.set_ylabel("RW success (>= 80 % length) [%]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(out_dir, "scenarios.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {"fig_scenarios": path}


def write_scenario_report(out_dir: str, trials: dict[str, np.ndarray], meta: dict, seed: int = 0) -> dict[str, str]:
    """Write trials.csv, results.csv, results.md and scenarios.png of a scenario evaluation; return their paths."""
    from squid.eval.report import TRIAL_FIELDS, trial_rows, write_csv

    os.makedirs(out_dir, exist_ok=True)
    rows = summarize_scenarios(trials, seed)
    fields = ("scenario",) + TRIAL_FIELDS
    recs = trial_rows(trials)
    for rec, name in zip(recs, trials["band"]):
        rec["scenario"] = name
    paths = {"trials": write_csv(os.path.join(out_dir, "trials.csv"), recs, fields),
             "results": write_csv(os.path.join(out_dir, "results.csv"), rows)}
    paths["markdown"] = os.path.join(out_dir, "results.md")
    with open(paths["markdown"], "w") as f:
        f.write(markdown(rows, meta))
    paths.update(figure(rows, out_dir))
    return paths
