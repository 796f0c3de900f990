"""Where a policy stops on its courses: one episode per env on one training row, how it ended and how far its
best progress lies before the next block joint (block ends and starts are joints with a passage).

    python benchmarks/stall_points.py logs/squid_triangle/<run> --row 0 --num_envs 16 --device cpu [--old_walls]
"""

import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="run folder (or model_<it>.pt) of a tunnel expert")
    p.add_argument("--row", type=int, default=0, help="training-grid row (difficulty level)")
    p.add_argument("--num_envs", type=int, default=16, help="envs, spread over the row's courses")
    p.add_argument("--device", default="cpu")
    p.add_argument("--old_walls", action="store_true",
                   help="the walls before 2026-12-17: 2-segment passages, boxes fitted to all panel corners")
    a = p.parse_args()
    from squid.envs import task_registry
    from squid.eval.policies import load_policy_run, make_kind
    from squid.rl.training import make_env

    run = load_policy_run(a.run)
    cfg, tc = task_registry.get_cfgs(run.task)
    cfg.env.num_envs, cfg.sim.device = a.num_envs, a.device
    if a.old_walls:
        cfg.tunnel.passage_max_skew, cfg.tunnel.wall_boxes = 1.0, "all_corners"
    env, _, _ = make_env(run.task, env_cfg=cfg, train_cfg=tc)
    actor = make_kind(run).build(env)
    n = a.num_envs
    cols = torch.arange(n) % env.terrain.num_cols
    env.assign_courses(torch.full((n,), a.row), cols)
    obs = env.get_observations()
    end_step, reason, best = np.full(n, -1), [""] * n, np.zeros(n)
    with torch.inference_mode():
        for t in range(int(env.max_episode_length)):
            before = env.progress.clone()
            obs, _, dones, extras = env.step(actor(obs))
            for i in torch.nonzero(dones).flatten().tolist():
                if end_step[i] < 0:
                    end_step[i], best[i] = t, float(before[i])
                    why = [k for k, v in env.termination_reasons.items() if bool(v[i])]
                    reason[i] = ("success" if bool(env.success_buf[i]) else
                                 ",".join(why) or ("timeout" if bool(extras["time_outs"][i]) else "?"))
            if (end_step >= 0).all():
                break
    print(f"{a.run} on row {a.row}, {n} envs: best progress and the next block joint ahead of it")
    print("| env | course | end step | ended by | best progress [m] | course length [m] | next joint [m] | before it [m] |")
    print("|---:|---:|---:|---|---:|---:|---:|---:|")
    for i in range(n):
        course = env.terrain.grid.courses[a.row][int(cols[i])]
        joints = sorted({b[k] for b in course.params for k in ("s_start", "s_end")})
        ahead = [s for s in joints if s > best[i]]
        nxt = f"{ahead[0]:.2f} | {ahead[0] - best[i]:.2f}" if ahead else "- | -"
        print(f"| {i} | {int(cols[i])} | {end_step[i]} | {reason[i]} | {best[i]:.2f} | "
              f"{float(env.terrain.length[a.row, cols[i]]):.2f} | {nxt} |")


if __name__ == "__main__":
    main()
