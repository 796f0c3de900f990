"""How closely the collision boxes follow the tunnel wall the sensors see: per course, how far boxes reach into
the pathway (a lip the robot can catch on) and how far the wall surface lies in front of every box (a dent).

    python benchmarks/wall_boxes.py --classes triangle gap half_circle circle
    python benchmarks/wall_boxes.py --classes triangle --max_skew 1.0 --fit all_corners   # the boxes before 2026-12-17

Reference: the course's trimesh surface (``squid.tunnels.pathway``: vertical-ray parity, trimesh's distance).
Boxes are sampled uniformly inside.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def course_rows(cls: str, rows: int, cols: int, max_skew: float, fit: str, per_box: int) -> None:
    """Print one table row per course of a ``cls`` grid (the training grid's first ``rows`` rows, 3 blocks)."""
    import trimesh
    from scipy.spatial.transform import Rotation

    import squid.envs.squid.wall_boxes as wb
    from squid.tunnels import CourseOptions
    from squid.tunnels.grid import make_grid
    from squid.tunnels.pathway import box_points, depth_in_pathway

    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg

    # the task's walls, with the passage cut under study
    opt = CourseOptions(wall_thickness=float(TunnelRobotCfg.tunnel.wall_thickness), passage_max_skew=max_skew)
    grid = make_grid((cls,), num_rows=rows, num_cols=cols, num_blocks=3, seed=0, options=opt)
    rng = np.random.default_rng(0)
    for i, j, course, _ in grid.placed():
        c, q, h = wb.course_boxes(course, course.entry, fit)
        pts = box_points(c, q, h, per_box, rng)
        mesh = course.mesh
        depth = depth_in_pathway(mesh, pts)
        per = depth.reshape(len(c), -1).max(axis=1)
        surf, _ = trimesh.sample.sample_surface(mesh, 20000, seed=1)
        local = np.einsum("bji,bkj->bki", Rotation.from_quat(q).as_matrix(), surf[None] - c[:, None])
        dent = np.linalg.norm(np.maximum(np.abs(local) - h[:, None], 0.0), axis=2).min(axis=0)
        k = int(np.argmax(depth))
        print(f"| {cls} | {i} | {j} | {len(c)} | {depth.max() * 100:.1f} (x = {pts[k, 0]:.2f} m) | {int((per > 0.01).sum())} "
              f"| {dent.max() * 100:.1f} | {np.mean(dent > 0.01) * 100:.1f} |", flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--classes", nargs="+", default=["triangle", "gap", "half_circle", "circle"])
    p.add_argument("--rows", type=int, default=1, help="difficulty rows of the 6-row training grid to check")
    p.add_argument("--cols", type=int, default=4)
    p.add_argument("--max_skew", type=float, default=None, help="CourseOptions.passage_max_skew (default: its default)")
    p.add_argument("--fit", choices=["panel", "all_corners"], default="panel", help="tunnel.wall_boxes")
    p.add_argument("--per_box", type=int, default=600, help="sample points per box")
    a = p.parse_args()
    from squid.tunnels import CourseOptions

    skew = CourseOptions().passage_max_skew if a.max_skew is None else a.max_skew
    print(f"passage_max_skew {skew} m, box fit {a.fit}; depths in cm")
    print("| class | row | col | boxes | deepest box point in the pathway | boxes > 1 cm in | deepest dent | surface > 1 cm from a box [%] |")
    print("|---|---:|---:|---:|---|---:|---:|---:|")
    for cls in a.classes:
        course_rows(cls, a.rows, a.cols, skew, a.fit, a.per_box)


if __name__ == "__main__":
    main()
