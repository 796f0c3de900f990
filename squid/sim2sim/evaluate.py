"""Trials of one policy on one class and band in MuJoCo, laid out as ``squid.eval.protocol`` lays them out.

Trial t of band b runs on grid column t % K (K = min(protocol trials, 10)) of the row of b, with the forward
speed ``trial_speeds(protocol_trials, seed)[t]`` and the friction / added-mass draws the env makes for env
index b * protocol_trials + t (``numpy.random.default_rng(seed)``, friction first): with ``protocol_trials`` and
``protocol_bands`` set to a Newton evaluation's, trial t sees that evaluation's course, command and draws.
Reset noise (joint angles, base velocity) comes from its own generator, not torch's. Metrics are
``squid.eval.metrics.trial_metrics`` of the same per-trial record.
"""

from __future__ import annotations

import math
import time

import numpy as np

from squid.eval.metrics import trial_metrics
from squid.eval.protocol import trial_speeds
from squid.eval.stats import wilson
from squid.sim2sim.course_data import course_data, trial_course
from squid.sim2sim.episode import TrialSpec, run_trial

MAX_VARIANTS = 10


def trial_specs(env_cfg: dict, tunnel_class: str, band: str, trials: int, seed: int = 0, protocol_trials: int | None = None,
                protocol_bands: list[str] | None = None, num_blocks: int = 3) -> list[TrialSpec]:
    """Return the TrialSpecs of trials 0..trials-1 (see the module docstring)."""
    pt = int(protocol_trials or trials)
    bands = list(protocol_bands or [band])
    if band not in bands:
        raise ValueError(f"band {band!r} is not among protocol_bands {bands}")
    if trials > pt:
        raise ValueError(f"trials={trials} exceeds protocol_trials={pt}")
    row = bands.index(band)
    cols = max(1, min(pt, MAX_VARIANTS))
    speeds = trial_speeds(pt, seed, *env_cfg["commands"]["ranges"]["lin_vel_x"])
    dr = env_cfg["domain_rand"]
    n = pt * len(bands)
    rng = np.random.default_rng(int(seed))
    fr = rng.uniform(*dr["friction_range"], size=n) if dr["randomize_friction"] else np.full(n, np.mean(dr["friction_range"]))
    am = rng.uniform(*dr["added_mass_range"], size=n) if dr["randomize_base_mass"] else np.zeros(n)
    fr, am = fr.astype(np.float32).astype(float), am.astype(np.float32).astype(float)
    t = env_cfg["tunnel"]
    cache, out = {}, []
    for k in range(int(trials)):
        col = k % cols
        if col not in cache:
            cache[col] = course_data(trial_course(tunnel_class, band, seed, col, row, num_blocks, t["wall_thickness"]),
                                     int(t["centerline_points"]), float(t["stance_half_width"]))
        e = row * pt + k
        out.append(TrialSpec(cache[col], float(speeds[k]), float(fr[e]), float(am[e]), int(seed), k, band, col))
    return out


def protocol_env_cfg(config: dict) -> dict:
    """The run's env config with the protocol's sections (TunnelRobotCfg's tunnel/commands/termination/domain_rand,
    20 s episodes, no observation noise, no pushes), as ``eval_env_cfg``; read from the canonical config class."""
    import copy

    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg
    from squid.utils.config import class_to_dict

    cfg = copy.deepcopy(config["env_cfg"])
    canon = class_to_dict(TunnelRobotCfg())
    for name in ("tunnel", "commands", "termination", "domain_rand"):
        cfg[name] = canon[name]
    cfg["env"]["episode_length_s"] = canon["env"]["episode_length_s"]
    cfg["noise"]["add_noise"] = False
    cfg["domain_rand"]["push_robots"] = False
    for key in ("rewards", "asset"):  # sections the protocol keeps from the run; a student run's are the mixed task's
        cfg.setdefault(key, canon[key])
    return cfg


def run_trials(policy, env_cfg: dict, specs: list[TrialSpec], max_steps: int | None = None, recorder_factory=None,
               verbose: bool = True) -> dict[str, np.ndarray]:
    """Run every spec; return per-trial arrays (the fields of ``squid.eval.metrics``)."""
    recs = []
    for sp in specs:
        t0 = time.time()
        rec = run_trial(policy, env_cfg, sp, max_steps, recorder_factory(sp) if recorder_factory else None)
        rec.update(trial=sp.trial, col=sp.col, speed=sp.speed, friction=sp.friction, added_mass=sp.added_mass,
                   band=sp.band, num_blocks=len(sp.course.course.params), wall_s=time.time() - t0)
        recs.append(rec)
        if verbose:
            print(f"[sim2sim] trial {sp.trial:3d} col {sp.col} v={sp.speed:.2f} mu={sp.friction:.2f} "
                  f"dm={sp.added_mass:+.2f}: {'success' if rec['success'] and not rec['failed'] else (rec['reason'] or ('timeout' if rec['timeout'] else 'cut'))}"
                  f" progress {rec['progress']:.2f}/{rec['course_length']:.2f} m, {rec['time']:.2f} s "
                  f"({rec['wall_s']:.1f} s wall)", flush=True)
    return {k: np.array([r[k] for r in recs]) for k in recs[0]}


def summary(trials: dict[str, np.ndarray]) -> dict:
    """Return the evaluation's figures: success and 80 % rule (with Wilson 95 % intervals), means of the rest."""
    m = trial_metrics(trials)
    n = len(trials["success"])
    out = {"trials": n}
    for name in ("success", "realworld_success"):
        k = int(m[name].sum())
        out[name], out[f"{name}_count"], out[f"{name}_ci"] = k / n, k, wilson(k, n)
    ok = m["success"]
    out["time_per_segment"] = float(np.nanmean(m["time_per_segment"])) if ok.any() else math.nan
    out["completion_time"] = float(np.mean(trials["time"][ok])) if ok.any() else math.nan
    # pooled over the trials (sum / sum of travelled distances), as squid/eval/report.py's results tables
    out["collisions_per_m"] = float(np.sum(trials["collisions"]) / np.sum(m["distance"]))
    out["energy_per_m"] = float(np.sum(trials["energy"]) / np.sum(m["distance"]))
    out["covered_fraction"] = float(np.mean(m["covered_fraction"]))
    reasons = list(trials["reason"])
    out["reasons"] = {r: reasons.count(r) for r in ("contact", "orientation", "left_tunnel", "nonfinite")}
    out["timeouts"] = int(np.sum(trials["timeout"]))
    return out


def format_table(rows: list[dict]) -> str:
    """Markdown table of ``summary`` rows (each with ``policy``, ``tunnel_class``, ``band``)."""
    head = ("| policy | class | band | trials | success | 80 % rule | completion time [s] | time / segment [s] | "
            "collisions / m | energy [J/m] | covered | failures (contact/tilt/left) | time-outs |")
    lines = [head, "|" + "---|" * 13]
    for r in rows:
        f = r["reasons"]
        lines.append(f"| {r['policy']} | {r['tunnel_class']} | {r['band']} | {r['trials']} | "
                     f"{r['success_count']}/{r['trials']} ({100 * r['success']:.0f} %) | "
                     f"{r['realworld_success_count']}/{r['trials']} | {r['completion_time']:.2f} | {r['time_per_segment']:.2f} | "
                     f"{r['collisions_per_m']:.2f} | {r['energy_per_m']:.0f} | {100 * r['covered_fraction']:.0f} % | "
                     f"{f['contact']}/{f['orientation']}/{f['left_tunnel']} | {r['timeouts']} |")
    return "\n".join(lines)
