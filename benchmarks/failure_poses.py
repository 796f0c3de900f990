"""How a policy's evaluation trials end: per trial, the ending step and reason, and for every trial that did not
succeed (time-outs too) the body that took the largest force and the base's pose in the step before (floor and
ceiling clearance over the centreline, roll, pitch; positive pitch = nose down). The trials are the protocol's
(same layout, seed, commands and courses): every band is simulated, as evaluate.py does, because a band's
courses and each env's draws depend on the whole layout (a grid of one band holds other courses); the table
shows the requested band.

    python benchmarks/failure_poses.py logs/squid_triangle/<run> --tunnel_class triangle --band low --trials 50 --seed 0
"""

import argparse
import math
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="run folder of a tunnel policy")
    p.add_argument("--tunnel_class", default="triangle")
    p.add_argument("--band", default="low", choices=("low", "medium", "high", "all"))
    p.add_argument("--trials", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="cpu")
    a = p.parse_args()
    from squid.eval.policies import load_policy_run, make_kind
    from squid.eval.protocol import Protocol, build_env, eval_env_cfg, make_layout, start_trials

    run = load_policy_run(a.run)
    prot = Protocol(classes=[a.tunnel_class], trials=a.trials, seed=a.seed, device=a.device)  # every band
    kind, lay = make_kind(run), make_layout(a.trials, prot.bands, a.seed, prot.max_variants)
    n = len(lay.row)
    env = build_env(kind.eval_task(), eval_env_cfg(run, kind, a.tunnel_class, lay, prot, n))
    start_trials(env, lay.row, lay.col, lay.speed, a.seed)
    actor, obs = kind.build(env), env.get_observations()
    labels = env.scene.shape_body_labels
    end, why, pose = np.full(n, -1), [""] * n, [""] * n
    with torch.inference_mode():
        for k in range(int(env.max_episode_length) + 1):
            floor, ceil, g = env.floor_clearance.clone(), env.ceiling_clearance.clone(), env.projected_gravity.clone()
            best = env.progress.clone()
            obs, _, dones, _ = env.step(actor(obs))
            force = torch.linalg.vector_norm(env.contact_forces, dim=-1) * env.body_term_shapes
            for i in torch.nonzero(dones & torch.as_tensor(end < 0, device=dones.device)).flatten().tolist():
                end[i] = k
                why[i] = ",".join(r for r, v in env.termination_reasons.items() if bool(v[i])) or \
                    ("success" if bool(env.success_buf[i]) else "timeout")
                j = int(torch.argmax(force[i]))
                roll = math.degrees(math.atan2(float(g[i, 1]), -float(g[i, 2])))
                pitch = math.degrees(math.asin(max(-1.0, min(1.0, float(g[i, 0])))))
                pose[i] = (f"{labels[j]} | {float(force[i, j]):.0f} | {float(floor[i]):.3f} | {float(ceil[i]):.3f} | "
                           f"{roll:.0f} | {pitch:.0f} | {float(best[i]):.2f}")
            if (end >= 0).all():
                break
    shown = [i for i in range(n) if a.band == "all" or lay.bands[lay.row[i]] == a.band]
    print(f"{run.checkpoint}: {a.tunnel_class} {a.band}, {len(shown)} trials, seed {a.seed}")
    print("| band | trial | course | end step | ended by | body | force [N] | floor clr [m] | ceiling clr [m] | roll [deg] "
          "| pitch [deg] | progress [m] |")
    print("|---|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|")
    for i in shown:
        # time-outs too: a Go2 standing still at the entry with a body pressed on a wall below the termination
        # force is jammed, one without any such contact chose to stand
        detail = pose[i] if why[i] != "success" else "| | | | | |"
        print(f"| {lay.bands[lay.row[i]]} | {lay.trial[i]} | {lay.col[i]} | {end[i]} | {why[i]} | {detail} |")


if __name__ == "__main__":
    main()
