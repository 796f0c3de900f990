"""Sim-to-sim check: run a committed run's exported policy in plain MuJoCo (CPU) on the protocol's courses.

    python squid/scripts/sim2sim.py --load_run logs/squid_circle/<run> --tunnel circle --band low --trials 10 \
        [--seed 0] [--save run.rrd] [--protocol_trials 50 --protocol_bands low medium high] [--max_steps N] \
        [--only 2 4] [--friction 0.8] [--noise_seed 1] [--no_reset_noise]

Prints per-trial lines and a table of success, the 80 % rule, completion time, collisions and energy per metre
(squid.eval.metrics); ``--json`` writes the summary and the per-trial records. ``--only`` reruns some trials of
the layout, and ``--friction`` / ``--noise_seed`` / ``--no_reset_noise`` change one factor of them (the
per-trial investigations of docs/SIM2SIM.md).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

import numpy as np  # noqa: E402

from squid.sim2sim.evaluate import format_table, protocol_env_cfg, run_trials, summary, trial_specs  # noqa: E402
from squid.sim2sim.policy import load_exported  # noqa: E402
from squid.tunnels import BANDS, TUNNEL_CLASSES  # noqa: E402


def rerun_recorder(path: str):
    """Return a recorder factory logging the course mesh, the base path and the robot geoms to a .rrd file."""
    import rerun as rr

    rr.init("squid_sim2sim")
    rr.save(path)

    def factory(spec):
        root = f"trial_{spec.trial}"
        mesh = spec.course.mesh
        rr.log(f"{root}/course", rr.Mesh3D(vertex_positions=np.asarray(mesh.vertices, np.float32),
                                           triangle_indices=np.asarray(mesh.faces, np.uint32)), static=True)
        path_pts = []

        def record(trial):
            rr.set_time("step", sequence=trial.episode_length)
            path_pts.append(trial.base_pos.copy())
            geoms = trial.scene.robot_geoms
            rr.log(f"{root}/robot", rr.Points3D(trial.d.geom_xpos[geoms], radii=0.02))
            rr.log(f"{root}/base_path", rr.LineStrips3D([np.asarray(path_pts)]))
            rr.log(f"{root}/progress", rr.Scalars(trial.progress))
            if getattr(trial, "depth_m", None) is not None:
                rr.log(f"{root}/depth", rr.DepthImage(trial.depth_m.astype(np.float32), meter=1.0))

        return record

    return factory


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--load_run", required=True, help="run folder (config.json + model_<it>.pt)")
    ap.add_argument("--checkpoint", default=None, help="a model_<it>.pt path (default: the run's latest)")
    ap.add_argument("--tunnel", required=True, choices=TUNNEL_CLASSES)
    ap.add_argument("--band", default="low", choices=BANDS)
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--protocol_trials", type=int, default=None,
                    help="trials per band of the Newton evaluation to match (courses, speeds, draws); default --trials")
    ap.add_argument("--protocol_bands", nargs="+", default=None, help="bands of that evaluation; default --band")
    ap.add_argument("--max_steps", type=int, default=None, help="cut each trial after this many policy steps")
    ap.add_argument("--export_dir", default=None, help="where to write the TorchScript export (default: a temp dir)")
    ap.add_argument("--save", default=None, help="write a rerun recording (.rrd)")
    ap.add_argument("--json", default=None, help="write the summary and per-trial records as JSON")
    ap.add_argument("--label", default=None)
    ap.add_argument("--only", type=int, nargs="+", default=None, help="run only these trials of the layout (< --trials)")
    ap.add_argument("--friction", type=float, default=None, help="replace every trial's friction draw (also observed)")
    ap.add_argument("--noise_seed", type=int, default=None,
                    help="reset-noise generator key [noise_seed, trial, 17] instead of [seed, trial, 17]")
    ap.add_argument("--no_reset_noise", action="store_true", help="no joint-angle or base-velocity reset noise")
    args = ap.parse_args(argv)

    policy, config = load_exported(args.load_run, args.export_dir, args.checkpoint)
    env_cfg = protocol_env_cfg(config)
    label = args.label or "/".join(os.path.normpath(args.load_run).split(os.sep)[-2:])
    print(f"[sim2sim] {label}: {policy.kind} policy {policy.path}, {args.tunnel} {args.band}, {args.trials} trials")
    specs = trial_specs(env_cfg, args.tunnel, args.band, args.trials, args.seed, args.protocol_trials, args.protocol_bands)
    if args.only is not None:
        if any(not 0 <= t < len(specs) for t in args.only):
            ap.error(f"--only takes trials 0..{len(specs) - 1}")
        specs = [specs[t] for t in args.only]
    for sp in specs:  # one factor changed, the rest of the trial as laid out
        if args.friction is not None:
            sp.friction = float(args.friction)
        if args.noise_seed is not None:
            sp.seed = int(args.noise_seed)  # the spec's seed only keys the reset-noise generator
    if args.no_reset_noise:
        env_cfg["init_state"]["joint_pos_noise"], env_cfg["init_state"]["root_vel_noise"] = 0.0, 0.0
    rec = rerun_recorder(args.save) if args.save else None
    trials = run_trials(policy, env_cfg, specs, args.max_steps, rec)
    row = summary(trials)
    row.update(policy=label, tunnel_class=args.tunnel, band=args.band)
    print(format_table([row]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": row, "args": vars(args),
                       "trials": {k: v.tolist() for k, v in trials.items()}}, f, indent=1, default=str)
    return {"summary": row, "trials": trials}


if __name__ == "__main__":
    main()
