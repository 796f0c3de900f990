"""The walkway of a course: the middle of the floor's lateral span, its footholds' floor heights and the ceiling.

Pure geometry over a caller's vertical ray cast (``first_hit(origins, direction) -> z or nan``), so the Newton env
(Warp casts) and the MuJoCo sim-to-sim check (trimesh casts) place robots and read clearances alike.
"""

from __future__ import annotations

from typing import Callable

import numpy as np


def walkway(course, s: np.ndarray, stance_half_width: float,
            first_hit: Callable[[np.ndarray, float], np.ndarray]) -> tuple[np.ndarray, ...]:
    """Return the walkway along ``s`` [course frame]: points (M, 3), footholds' floor z (left, right), ceiling z.

    The walkway runs over the middle of the floor's lateral span, found by downward rays across the tunnel (a
    ray counts only if it starts inside: ``first_hit`` gives a floor face pointing up, nan otherwise). For
    symmetric sections it is the centreline; in a rotated triangle it moves onto the middle of the tilted floor
    edge instead of the lowest vertex. Curved or tilted floors rise towards the walls, so spawning at the
    centreline floor height would put feet inside the wall: spawns use the footholds instead.
    """
    cl = course.centerline
    p, _ = cl.sample(s)
    lateral = np.stack([np.interp(s, cl.s, cl.lateral[:, k]) for k in range(3)], axis=1)
    lateral /= np.linalg.norm(lateral, axis=1, keepdims=True)
    floor_c = np.interp(s, cl.s, course.floor_height)
    height = np.interp(s, cl.s, course.ceiling_height) - floor_c
    mid = floor_c + 0.5 * height
    offsets = np.linspace(-0.6, 0.6, 49)
    inside = np.zeros((len(s), len(offsets)), dtype=bool)
    for frac in (0.25, 0.5, 0.75):  # several heights: a tilted section is widest at different heights
        grid = p[:, None, :] + offsets[None, :, None] * lateral[:, None, :]
        grid[..., 2] = (floor_c + frac * height)[:, None]
        inside |= np.isfinite(first_hit(grid.reshape(-1, 3), -1.0).reshape(len(s), len(offsets)))
    lo = np.where(inside.any(1), np.where(inside, offsets, np.inf).min(1), 0.0)
    hi = np.where(inside.any(1), np.where(inside, offsets, -np.inf).max(1), 0.0)
    walk = p + (0.5 * (lo + hi))[:, None] * lateral
    sides = []
    for side in (1.0, -1.0):  # left (+lateral) first
        feet = walk + side * stance_half_width * lateral
        feet[:, 2] = mid
        z = first_hit(feet, -1.0)
        sides.append(np.where(np.isfinite(z), z, floor_c))  # an open side (gap void): the centre floor
    up = walk.copy()
    up[:, 2] = mid
    ceiling = first_hit(up, 1.0)
    ceiling = np.where(np.isfinite(ceiling), ceiling, np.interp(s, cl.s, course.ceiling_height))
    return walk, sides[0], sides[1], ceiling
