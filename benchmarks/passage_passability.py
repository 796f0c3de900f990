"""Are the lead-ins and passages of the evaluation courses statically passable where their blocks are?

The articulated study (squid/tunnels/articulated.py) marks a course passable when every block's cross-section
admits a standing Go2 posture; the sections between blocks are not checked there. This script takes every interior
ring of each lead-in and passage of the protocol's courses (bands x course variants, the evaluation's tunnel
config), expresses it in the cross-section frame (centreline lateral, up) and runs the same posture search on
its convex hull. The hull is the optimistic reading of a blended ring (blending two rotated triangles ray by
ray need not stay convex), so a failing ring is impassable for sure and a passing one only maybe. The gap is left
out: the hull of a ring spans its trench, so it is no reading of the shelves' pathway (body_floor) at all.

    python benchmarks/passage_passability.py --classes triangle circle half_circle gap --seeds 0 1
"""

import argparse
import os
import sys
import time

import numpy as np
from scipy.spatial import ConvexHull

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class RingSection:
    """The two attributes of a Profile that the posture search reads: the pathway polygon and the body floor."""

    def __init__(self, uv: np.ndarray, body_floor):
        self.uv, self.body_floor = uv, body_floor

    def polygon(self) -> np.ndarray:
        return self.uv


def ring_hull(course, i: int) -> np.ndarray:
    """Return the convex hull (CCW, (n, 2) in m) of ring i in its cross-section frame (u lateral, v up)."""
    cl = course.centerline
    d = course.rings[i] - cl.points[i]
    uv = np.stack([d @ cl.lateral[i], d @ cl.up[i]], 1)
    return uv[ConvexHull(uv).vertices]  # scipy returns 2-D hull vertices counter-clockwise


def between_rings(course):
    """Yield (section name, ring index) of every ring strictly inside a lead-in or passage."""
    s = course.centerline.s
    for name, s0, s1 in course.sections:
        if name == "lead_in" or name.startswith("passage"):
            for i in np.nonzero((s > s0 + 1e-6) & (s < s1 - 1e-6))[0]:
                yield name, int(i)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--classes", nargs="+", default=["triangle", "circle", "half_circle"],
                   choices=["triangle", "circle", "half_circle"])
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    p.add_argument("--variants", type=int, default=10, help="course variants per band (the protocol's 10)")
    p.add_argument("--num_blocks", type=int, default=3)
    a = p.parse_args()
    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg
    from squid.envs.squid.tunnel_terrain import course_options
    from squid.tunnels import BANDS
    from squid.tunnels.articulated import articulated_passability, course_passable
    from squid.tunnels.grid import make_grid
    from squid.tunnels.registry import profile_type

    options = course_options(TunnelRobotCfg().tunnel)
    print("| class | seed | band | courses | blocks passable | of those, with an impassable lead-in or passage ring "
          "| rings checked | impassable rings (section: count) |")
    print("|---|---|---|---|---|---|---|---|")
    t0 = time.time()
    for cls in a.classes:
        floor = profile_type(cls).body_floor  # None for these classes
        for seed in a.seeds:
            grid = make_grid((cls,), num_cols=a.variants, num_blocks=a.num_blocks, seed=seed, bands=BANDS,
                             options=options)
            for r, band in enumerate(BANDS):
                ok_blocks = ok_but_between = rings = 0
                bad: dict[str, int] = {}
                for course in grid.courses[r]:
                    blocks_pass = course_passable(course)
                    failed = False
                    for name, i in between_rings(course):
                        rings += 1
                        if not articulated_passability(RingSection(ring_hull(course, i), floor)).passable:
                            bad[name] = bad.get(name, 0) + 1
                            failed = True
                    ok_blocks += blocks_pass
                    ok_but_between += blocks_pass and failed
                where = ", ".join(f"{k}: {v}" for k, v in bad.items()) or "none"
                print(f"| {cls} | {seed} | {band} | {len(grid.courses[r])} | {ok_blocks} | {ok_but_between} | {rings} "
                      f"| {where} |", flush=True)
    print(f"\n{time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
