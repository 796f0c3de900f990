"""Evaluate policies with the paper's protocol and write docs/results/<name>/: the logic behind scripts/evaluate.py."""

from __future__ import annotations

import argparse
import os
import platform
import time

from squid import SQUID_ROOT_DIR
from squid.tunnels import BANDS, TUNNEL_CLASSES
from squid.tunnels.scenarios import SCENARIOS

REALWORLD_TRIALS = 10  # squid.eval.scenarios.REALWORLD_TRIALS (not imported here: that pulls in torch)

ABLATION_SWITCHES = {  # how each Table IV ablation run is made; evaluation treats them as any other policy
    "two_layer_map": "train.py --task=squid_experts_two_layer_map (216-value floor+ceiling scan), then distill.py "
                     "--teachers logs/* train.runner.teacher_ablation=two_layer_map env.height_scan.ceiling_layer=True",
    "no_procedural_generation": "train.py --task=squid_experts_no_procedural_generation (one fixed course per class "
                                "and row), then distill.py --teachers logs/* "
                                "train.runner.teacher_ablation=no_procedural_generation env.tunnel.num_cols=4 "
                                "env.tunnel.seed=7",
    "single_teacher": "distill.py --teachers logs/squid_circle/<run> (the circle expert labels every class)",
}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the evaluation flags and ``env.<path>=value`` overrides."""
    p = argparse.ArgumentParser(description="Evaluate SQUID policies: success, time, collisions, energy per class x band.")
    p.add_argument("--policies", nargs="+", default=[], help="[label=][kind:]<run folder or model_<it>.pt> ...")
    p.add_argument("--ablations", nargs="*", default=[], help="ablation runs, same syntax; compared with the first policy")
    p.add_argument("--classes", nargs="+", default=["all"], help=f"'all' or some of {', '.join(TUNNEL_CLASSES)}")
    p.add_argument("--bands", nargs="+", default=list(BANDS), choices=list(BANDS))
    p.add_argument("--scenarios", nargs="+", default=[], metavar="NAME",
                   help="real-world scenarios instead of class x band: 'all' or some of " + ", ".join(SCENARIOS))
    p.add_argument("--trials", type=int, default=None,
                   help=f"trials per class x band (default 50) or per scenario (default {REALWORLD_TRIALS})")
    p.add_argument("--seed", type=int, default=0, help="tunnel grid, env and trial seed")
    p.add_argument("--variants", type=int, default=10, help="course variants per band (grid columns), at most --trials")
    p.add_argument("--num_blocks", type=int, default=3, help="blocks (segments) per course")
    p.add_argument("--num_envs_max", type=int, default=None, help="split a class's trials over env builds beyond this")
    p.add_argument("--max_steps", type=int, default=None, help="policy steps per env build (default: episode length + 1)")
    p.add_argument("--checkpoint", type=int, default=None, help="model_<it>.pt of run folders (default: latest)")
    p.add_argument("--device", default="cpu", help="'cpu' or 'cuda:0'")
    p.add_argument("--name", default=None, help="results folder docs/results/<name> (default: a timestamp)")
    p.add_argument("--out_root", default=os.path.join(SQUID_ROOT_DIR, "docs", "results"))
    p.add_argument("overrides", nargs="*", help="env.<path>=value applied to every evaluation env")
    args = p.parse_args(argv)
    if not args.policies and not args.ablations:
        p.error("give at least one policy (--policies)")
    bad = [o for o in args.overrides if not o.startswith("env.")]
    if bad:
        p.error(f"overrides must start with 'env.': {bad}")
    classes = list(TUNNEL_CLASSES) if args.classes == ["all"] else args.classes
    unknown = [c for c in classes if c not in TUNNEL_CLASSES]
    if unknown:
        p.error(f"unknown classes {unknown}; allowed: all, {', '.join(TUNNEL_CLASSES)}")
    args.classes = classes
    args.scenarios = list(SCENARIOS) if args.scenarios == ["all"] else list(args.scenarios)
    unknown = [s for s in args.scenarios if s not in SCENARIOS]
    if unknown:
        p.error(f"unknown scenarios {unknown}; allowed: all, {', '.join(SCENARIOS)}")
    if args.trials is None:
        args.trials = REALWORLD_TRIALS if args.scenarios else 50
    if args.trials < 1:
        p.error(f"--trials must be >= 1, got {args.trials}")
    return args


def _shown(path: str) -> str:
    """Return ``path`` as the repo names it: ``logs/<experiment>/<run>/...`` below the logs root (which
    SQUID_LOGS_DIR may move, as on the GPU machine), else relative to the working directory when below it."""
    from squid import logs_dir

    path = os.path.abspath(path)
    in_logs = os.path.relpath(path, logs_dir())
    if not in_logs.startswith(".."):
        return os.path.join("logs", in_logs)
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def _listed(runs) -> str:
    """Return the report line naming each policy: ``label (kind: checkpoint)``, comma-separated."""
    return ", ".join(f"{r.label} ({r.kind}: {_shown(r.checkpoint)})" for r in runs)


def _run_meta(protocol, t0: float) -> dict:
    """Return the report lines every evaluation shares: device, card, overrides, wall time, host."""
    import torch

    card = torch.cuda.get_device_name(torch.device(protocol.device)) if str(protocol.device).startswith("cuda") \
        else f"CPU ({os.cpu_count()} cores)"
    return {"device": protocol.device, "card": card, "overrides": " ".join(protocol.overrides) or "none",
            "wall time [s]": round(time.time() - t0, 1), "host": platform.node()}


def evaluate(args, on_env=None) -> dict[str, str]:
    """Run every policy on every class x band as ``args`` say, write the report, and return its paths."""
    from squid.eval.policies import load_policy_run
    from squid.eval.protocol import Protocol, run_class

    runs = [load_policy_run(p, args.checkpoint) for p in args.policies]
    ablations = [load_policy_run(p, args.checkpoint) for p in args.ablations]
    labels = [r.label for r in runs + ablations]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policy labels must be unique, got {labels}: name them with label=<path>")
    protocol = Protocol(classes=args.classes, bands=list(args.bands), trials=args.trials, seed=args.seed,
                        max_variants=args.variants, num_blocks=args.num_blocks, max_steps=args.max_steps,
                        num_envs_max=args.num_envs_max, device=args.device, overrides=list(args.overrides))
    if getattr(args, "scenarios", None):
        return _evaluate_scenarios(args, runs + ablations, protocol, on_env)
    t0, parts = time.time(), []
    name = args.name or time.strftime("%Y-%m-%d_%H-%M-%S")
    jobs = [(run, cls) for run in runs + ablations for cls in protocol.classes]
    for i, (run, cls) in enumerate(jobs, start=1):
        t1 = time.time()
        parts.append(run_class(run, cls, protocol, on_env=on_env))
        print(f"[evaluate] {run.label} ({run.kind}) on {cls}: {time.time() - t1:.1f} s")
        # the report is rewritten after every policy-class run, so a run killed by a time limit or a lost
        # machine keeps what it finished (the "runs done" line says how much; merge reads partial folders)
        paths = _write(args, name, runs, ablations, protocol, parts, t0, f"{i} of {len(jobs)}")
    for k, v in paths.items():
        print(f"[evaluate] {k}: {v}")
    return paths


def _write(args, name, runs, ablations, protocol, parts, t0, done: str) -> dict[str, str]:
    """Write the report of the policy-class runs finished so far; return its paths."""
    from squid.eval.report import concat, write_report

    meta = {"name": name, "policies": _listed(runs), "ablations": _listed(ablations) or "none",
            "classes": ", ".join(protocol.classes), "bands": ", ".join(protocol.bands),
            "trials per cell": protocol.trials, "course variants per band": min(protocol.trials, protocol.max_variants),
            "blocks per course": protocol.num_blocks, "seed": protocol.seed, "runs done": done,
            **_run_meta(protocol, t0)}
    return write_report(os.path.join(args.out_root, name), concat(parts), meta, [r.label for r in ablations], args.seed)


def _evaluate_scenarios(args, runs, protocol, on_env=None) -> dict[str, str]:
    """Run every policy on every named real-world scenario (squid.eval.scenarios) and write its report."""
    from squid.eval.report import concat
    from squid.eval.scenarios import run_scenario, write_scenario_report

    t0, parts = time.time(), []
    for run in runs:
        for name in args.scenarios:
            t1 = time.time()
            parts.append(run_scenario(run, name, protocol, on_env=on_env))
            print(f"[evaluate] {run.label} ({run.kind}) on scenario {name}: {time.time() - t1:.1f} s")
    name = args.name or time.strftime("%Y-%m-%d_%H-%M-%S")
    meta = {"name": name, "policies": _listed(runs),
            "scenarios": ", ".join(f"{s} ({SCENARIOS[s].description})" for s in args.scenarios),
            "protocol": "real-world: success = >= 80 % of the course length before a reset",
            "trials per scenario": protocol.trials, "segments per course (1 m each)": protocol.num_blocks,
            "depth noise model (students)": protocol.depth_noise_model, "seed": protocol.seed,
            **_run_meta(protocol, t0)}
    paths = write_scenario_report(os.path.join(args.out_root, name), concat(parts), meta, args.seed)
    for k, v in paths.items():
        print(f"[evaluate] {k}: {v}")
    return paths
