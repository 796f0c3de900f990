"""The chain of legs behind a run: each ``--resume`` writes a new folder that records the checkpoint it continued.

A committed policy is usually the last of many legs (GPU leases and CPU legs, docs/TRAINING.md). This follows
``runner.resumed_from`` in each leg's ``config.json`` back to the first leg (a checkpoint path written on another
machine, e.g. ``/tmp/squid_logs/<experiment>/<run>/model_<it>.pt``, is looked up as ``<logs>/<experiment>/<run>``)
and prints one row per leg: its device, envs, iterations and env-steps, and the totals per kind of device.

    python -m squid.runs.lineage logs/squid_student/2026-12-24_15-43-37 [more runs]
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass

from squid.runs.config import load_run_config
from squid.runs.folders import checkpoint_iteration, checkpoints


@dataclass
class Leg:
    """One run folder of a chain."""

    run: str
    device: str
    num_envs: int
    steps_per_env: int
    first: int  # the first iteration this leg trained
    last: int  # the iteration of its newest checkpoint
    resumed_from: str

    @property
    def env_steps(self) -> int:
        return max(self.last - self.first + 1, 0) * self.num_envs * self.steps_per_env


def _iteration(checkpoint: str) -> int:
    it = checkpoint_iteration(checkpoint)
    if it is None:
        raise ValueError(f"resumed_from {checkpoint!r} does not name a model_<it>.pt checkpoint")
    return it


def read_leg(run: str) -> Leg:
    """Read one leg from its run folder (``config.json`` and its newest checkpoint)."""
    cfg = load_run_config(run)
    runner, env = cfg["train_cfg"]["runner"], cfg["env_cfg"]
    resumed = runner.get("resumed_from", "") or ""
    found = checkpoints(run)
    if not found:
        raise FileNotFoundError(f"no model_<it>.pt checkpoints in {run}")
    return Leg(run=run, device=str(env.get("sim", {}).get("device", "?")), num_envs=int(env["env"]["num_envs"]),
               steps_per_env=int(runner["num_steps_per_env"]), first=_iteration(resumed) + 1 if resumed else 0,
               last=max(found), resumed_from=resumed)


def local_run(checkpoint: str, root: str) -> str:
    """Return ``<root>/<experiment>/<run>`` for a checkpoint path written anywhere."""
    run_dir = os.path.dirname(checkpoint)
    return os.path.join(root, os.path.basename(os.path.dirname(run_dir)), os.path.basename(run_dir))


def chain(run: str, root: str | None = None) -> tuple[list[Leg], str]:
    """Return the legs from the first to ``run``, and the checkpoint where the chain leaves ``root`` ('' if
    it reaches a fresh start)."""
    root = root or os.path.dirname(os.path.dirname(os.path.abspath(run)))
    legs, seen = [read_leg(run)], {os.path.abspath(run)}
    while legs[0].resumed_from:
        prev = local_run(legs[0].resumed_from, root)
        if not os.path.isfile(os.path.join(prev, "config.json")) or os.path.abspath(prev) in seen:
            return legs, legs[0].resumed_from
        seen.add(os.path.abspath(prev))
        leg = read_leg(prev)
        # a leg resumed from an earlier checkpoint than its predecessor's newest: the chain branched there
        leg.last = min(leg.last, _iteration(legs[0].resumed_from))
        legs.insert(0, leg)
    return legs, ""


def table(run: str) -> str:
    """Return the markdown table of ``run``'s chain with its totals."""
    legs, missing = chain(run)
    rows = [f"{run}: {len(legs)} legs", "", "| leg | device | envs | iterations | env-steps |", "|---|---|---:|---|---:|"]
    if missing:
        rows.append(f"| (earlier legs not here: {missing}) | | | | |")
    totals: dict[str, int] = {}
    for leg in legs:
        kind = "GPU" if leg.device.startswith("cuda") else "CPU"
        totals[kind] = totals.get(kind, 0) + leg.env_steps
        rows.append(f"| {os.path.basename(leg.run)} | {leg.device} | {leg.num_envs} | {leg.first}-{leg.last} | "
                    f"{leg.env_steps / 1e6:.2f} M |")
    total = " + ".join(f"{v / 1e6:.1f} M on the {k}" for k, v in sorted(totals.items(), reverse=True))
    rows += ["", f"env-steps: {total} ({sum(totals.values()) / 1e6:.1f} M" + (" in the legs here)" if missing else ")")]
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="run folders (logs/<experiment>/<run>)")
    for run in p.parse_args(argv).runs:
        print(table(run.rstrip("/")) + "\n")


if __name__ == "__main__":
    main()
