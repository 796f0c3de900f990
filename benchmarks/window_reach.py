"""Collision-window sizing figures: panels in reach per task, and a committed policy's window fill and collider reach.

    python benchmarks/window_reach.py --tasks squid_triangle squid_gap squid_half_circle squid_circle
    python benchmarks/window_reach.py --run logs/squid_circle/2026-12-13_12-47-08 --num_envs 16 --steps 250
    python benchmarks/window_reach.py --joint_limits 4096

The first form prints, per task's default grid, the most panels within ``tunnel.window_radius`` of a probe base
position and the window size ``tunnel.window_size=0`` picks. The second walks the run's policy on its own class
(rows 0-5) and prints the most panels its windows held and how far any collider point got from the base. The
third puts the Go2 in random joint configurations within its URDF limits, plus the 8 corner configurations of
each leg's limit box, and prints the farthest collider point from the base any of them reaches.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def collider_reach(scene, radii: np.ndarray) -> np.ndarray:
    """Return per world the farthest collider point from the base origin [m] in the scene's current state
    (``radii``: each robot shape's bounding radius about its origin, Newton's ``shape_collision_radius``)."""
    from scipy.spatial.transform import Rotation

    n = scene.num_envs
    body_q = scene.state_0.body_q.numpy().reshape(n, -1, 7)
    shape_body, shape_x = scene.model.shape_body.numpy(), scene.model.shape_transform.numpy()
    far = np.zeros(n)
    for k, r in enumerate(radii):
        body = body_q[:, shape_body[k]]
        p = Rotation.from_quat(body[:, 3:]).apply(shape_x[k, :3]) + body[:, :3]
        far = np.maximum(far, np.linalg.norm(p - body_q[:, 0, :3], axis=1) + r)
    return far


def task_rows(tasks: list[str]) -> None:
    """Print the auto window size of each task's default grid."""
    from squid.envs.squid.tunnel_terrain import auto_window_terrain

    print("| task | grid | most panels in reach of a probe | window boxes (window_size=0) |\n|---|---|---:|---:|")
    for task in tasks:
        t = auto_window_terrain(task)
        print(f"| {task} | {t.num_rows} x {t.num_cols} | {t.window_most} | {t.window_size} |", flush=True)


def run_row(run: str, num_envs: int, steps: int, device: str) -> None:
    """Walk a committed policy on its class and print its window fill and collider reach."""
    from squid.envs import task_registry
    from squid.eval.policies import load_policy_run, make_kind
    from squid.rl.training import make_env

    policy_run = load_policy_run(run)
    task = policy_run.task  # its task's current defaults (grid, window), the policy of the run
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    env_cfg.env.num_envs, env_cfg.sim.device = num_envs, device
    env_cfg.tunnel.max_init_level = env_cfg.tunnel.num_rows - 1
    env, _, _ = make_env(task, env_cfg=env_cfg, train_cfg=train_cfg)
    actor = make_kind(policy_run).build(env)
    radii = env.scene.model.shape_collision_radius.numpy()[: env.scene.shapes_per_world]
    reach, pairs, contacts = [], [], []
    scene = env.scene
    with torch.inference_mode():
        obs = env.get_observations()
        for _ in range(steps):
            obs, _, _, _ = env.step(actor(obs))
            reach.append(collider_reach(scene, radii))
            # the last substep's broad-phase candidates (the narrow phase's work) and contacts, per world
            pairs.append(int(scene.pipeline.broad_phase_pair_count.numpy()[0]) / num_envs)
            contacts.append(int(scene.contacts.rigid_contact_count.numpy()[0]) / num_envs)
    r = np.concatenate(reach)
    w = env.collision_window
    print(f"{run}: {steps} steps x {num_envs} envs: most panels in a window {int(w.max_count_torch.item())} of "
          f"{w.window_size}; farthest collider point from the base: max {r.max():.3f} m, p99 {np.percentile(r, 99):.3f} m, "
          f"median {np.median(r):.3f} m; per world: broad-phase candidate pairs mean {np.mean(pairs):.1f} "
          f"(max {np.max(pairs):.1f}) of {scene.model.shape_contact_pair_count // num_envs} listed, contacts mean "
          f"{np.mean(contacts):.1f} (max {np.max(contacts):.1f})")


def limits_row(samples: int, seed: int = 0) -> None:
    """Print the farthest collider point from the base over joint configurations within the URDF limits."""
    import itertools

    import newton

    from legged_gym_style_configs.go2.go2_config import Go2FlatCfg
    from squid.envs.base.newton_scene import NewtonScene

    cfg = Go2FlatCfg()
    cfg.sim.device = "cpu"
    corners = np.array(list(itertools.product((0, 1), repeat=3)), dtype=float)  # hip, thigh, calf: lower/upper
    scene = NewtonScene(cfg, samples + len(corners), "cpu")
    lo, hi = np.asarray(scene.dof_lower), np.asarray(scene.dof_upper)
    u = np.random.default_rng(seed).uniform(size=(samples, len(lo)))
    u = np.concatenate([u, np.tile(corners, (1, len(lo) // 3))])  # every leg in the same corner at once
    q = scene.state_0.joint_q.numpy().reshape(scene.num_envs, -1)
    q[:, :7] = [0, 0, 0, 0, 0, 0, 1]  # base at the origin, identity rotation (xyzw)
    q[:, 7:] = lo + u * (hi - lo)
    scene.state_0.joint_q.assign(q.reshape(-1))
    newton.eval_fk(scene.model, scene.state_0.joint_q, scene.state_0.joint_qd, scene.state_0)
    radii = scene.model.shape_collision_radius.numpy()[: scene.shapes_per_world]
    r = collider_reach(scene, radii)
    print(f"joint limits: {samples} random configurations + {len(corners)} corners: farthest collider point from the "
          f"base: max {r.max():.3f} m (random {r[:samples].max():.3f} m, corners {r[samples:].max():.3f} m), "
          f"p99 {np.percentile(r[:samples], 99):.3f} m, median {np.median(r[:samples]):.3f} m")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="*", default=[])
    p.add_argument("--run", default="")
    p.add_argument("--num_envs", type=int, default=16)
    p.add_argument("--steps", type=int, default=250)
    p.add_argument("--device", default="cpu")
    p.add_argument("--joint_limits", type=int, default=0, help="random configurations within the joint limits")
    a = p.parse_args()
    if not a.tasks and not a.run and not a.joint_limits:
        p.error("give --tasks, --run and/or --joint_limits")
    if a.joint_limits:
        limits_row(a.joint_limits)
    if a.tasks:
        task_rows(a.tasks)
    if a.run:
        run_row(a.run, a.num_envs, a.steps, a.device)


if __name__ == "__main__":
    main()
