"""Per-world collision window: the few tunnel panels near each robot, refilled from its course every step.

Why: a global grid shares every panel with every world, and Newton's broad phase appends all shared shapes to
each world's segment. With 24 courses of up to 540 panels that is ~13k shapes sorted and swept per world and
substep (4096 worlds: 53M entries), and MuJoCo-Warp carries them as static geoms of every world. A robot only
ever touches panels within half a metre of its base, so each world owns ``window_size`` static boxes instead;
once per policy step a kernel copies the panels of the world's course whose box lies within ``radius`` of the
base into them and parks the unused ones far below. The broad phase then sorts ~20 + window_size shapes per
world. The window is filled inside the captured step graph (no host round trip); the largest count seen is
kept on the device and checked with the solver's overflow flags.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import warp as wp
from scipy.spatial.transform import Rotation

PARK_DEPTH = 50.0  # [m] unused window boxes sit this far below the robot, 0.1 m apart, never touching it


@wp.kernel(enable_backward=False)
def fill_window_kernel(
    body_q: wp.array(dtype=wp.transform),
    bodies_per_world: int,
    world_cell: wp.array(dtype=wp.int32),
    cell_start: wp.array(dtype=wp.int32),
    cell_end: wp.array(dtype=wp.int32),
    panel_xform: wp.array(dtype=wp.transform),
    panel_half: wp.array(dtype=wp.vec3),
    radius: float,
    window_size: int,
    shape_stride: int,
    shape_offset: int,
    shape_transform: wp.array(dtype=wp.transform),
    shape_scale: wp.array(dtype=wp.vec3),
    max_count: wp.array(dtype=wp.int32),
):
    """Copy the panels of world w's course that lie within ``radius`` of its base into its window slots."""
    w = wp.tid()
    base = wp.transform_get_translation(body_q[w * bodies_per_world])
    cell = world_cell[w]
    first = w * shape_stride + shape_offset
    k = int(0)
    for p in range(cell_start[cell], cell_end[cell]):
        xf = panel_xform[p]
        h = panel_half[p]
        local = wp.transform_point(wp.transform_inverse(xf), base)
        closest = wp.vec3(wp.clamp(local[0], -h[0], h[0]), wp.clamp(local[1], -h[1], h[1]), wp.clamp(local[2], -h[2], h[2]))
        if wp.length(local - closest) < radius:
            if k < window_size:
                shape_transform[first + k] = xf
                shape_scale[first + k] = h
            k += 1
    wp.atomic_max(max_count, 0, k)
    for j in range(k, window_size):
        # parked slots: tiny boxes spread on a diagonal so that no two overlap in any axis projection
        f = float(j) * 0.1
        shape_transform[first + j] = wp.transform(base + wp.vec3(f, f, -PARK_DEPTH - f), wp.quat_identity())
        shape_scale[first + j] = wp.vec3(0.01, 0.01, 0.01)


WINDOW_MARGIN = 1.3  # auto window size: this factor over the most panels in reach of any probe point, plus 8
PROBE_HEIGHTS = (0.1, 0.2, 0.3)  # [m] probe points above the walkway floor (a standing to crouching base)
PROBE_SIDE = 0.12  # [m] and this far to either side of the walkway


def panels_in_reach(xform: np.ndarray, half: np.ndarray, points: np.ndarray, radius: float) -> np.ndarray:
    """Return per point (Q, 3) how many of the boxes (``xform`` (P, 7) xyz + xyzw, ``half`` (P, 3)) lie within
    ``radius`` of it: the count ``fill_window_kernel`` would put in a window at that base position."""
    xform, half, points = (np.asarray(a, dtype=np.float32) for a in (xform, half, points))
    rot = Rotation.from_quat(xform[:, 3:7]).as_matrix().astype(np.float32)  # (P, 3, 3) box-to-world, xyzw
    local = np.einsum("pji,pqj->pqi", rot, points[None, :, :] - xform[:, None, :3])  # (P, Q, 3) in box frames
    closest = np.clip(local, -half[:, None, :], half[:, None, :])
    return (np.linalg.norm(local - closest, axis=-1) < radius).sum(axis=0)


def auto_window_size(panels: dict[str, np.ndarray], probes: list[np.ndarray], radius: float) -> tuple[int, int]:
    """Return (window size, most panels in reach of a probe point) for the cells' probe points (one (Q, 3) array
    per cell, row-major like ``panels``): the most times WINDOW_MARGIN plus 8, rounded up to a multiple of 16.

    Why: the explicit broad phase tests every robot shape against every window box (27 x window_size pairs per
    world and substep) and MuJoCo-Warp carries the boxes as geoms of every world; a triangle course never has
    more than ~60 panels within 0.65 m of a base, a circle course ~175, so one size for all wastes up to 4x.
    """
    most = 0
    for cell, points in enumerate(probes):
        lo, hi = int(panels["start"][cell]), int(panels["end"][cell])
        if hi > lo and len(points):
            most = max(most, int(panels_in_reach(panels["xform"][lo:hi], panels["half"][lo:hi], points, radius).max()))
    return int(math.ceil((WINDOW_MARGIN * most + 8) / 16.0) * 16), most


class CollisionWindow:
    """Own the panel table of every course cell and refill each world's window boxes from it."""

    def __init__(self, panels: dict[str, np.ndarray], scene, shape_offset: int, window_size: int, radius: float):
        """``panels``: ``xform`` (P, 7) and ``half`` (P, 3) grouped by cell, ``start``/``end`` (cells,) per cell.

        ``shape_offset`` is the template index of the first window box; ``scene`` is the ``NewtonScene``.
        """
        dev = scene.device
        self.scene = scene
        self.window_size = int(window_size)
        self.radius = float(radius)
        self.shape_offset = int(shape_offset)
        self.panel_xform = wp.array(panels["xform"].astype(np.float32), dtype=wp.transform, device=dev)
        self.panel_half = wp.array(panels["half"].astype(np.float32), dtype=wp.vec3, device=dev)
        self.cell_start = wp.array(panels["start"].astype(np.int32), dtype=wp.int32, device=dev)
        self.cell_end = wp.array(panels["end"].astype(np.int32), dtype=wp.int32, device=dev)
        self.world_cell = wp.zeros(scene.num_envs, dtype=wp.int32, device=dev)
        self.world_cell_torch = wp.to_torch(self.world_cell)  # written in place on resets
        self.max_count = wp.zeros(1, dtype=wp.int32, device=dev)
        self.max_count_torch = wp.to_torch(self.max_count)

    def set_cells(self, cells: torch.Tensor) -> None:
        """Put world i on course cell ``cells[i]`` (row-major index over the grid); in place, graph-safe."""
        self.world_cell_torch.copy_(cells.to(torch.int32))

    def update(self) -> None:
        """Refill every world's window from its base pose in ``state_0`` (runs inside the step graph)."""
        s = self.scene
        wp.launch(
            fill_window_kernel,
            dim=s.num_envs,
            inputs=[s.state_0.body_q, s.bodies_per_world, self.world_cell, self.cell_start, self.cell_end,
                    self.panel_xform, self.panel_half, self.radius, self.window_size, s.shape_stride,
                    self.shape_offset],
            outputs=[s.model.shape_transform, s.model.shape_scale, self.max_count],
            device=s.device,
        )

    def check(self) -> None:
        """Raise if some world had more panels in reach than window slots (the extra panels did not collide)."""
        most = int(self.max_count_torch.item())
        if most > self.window_size:
            raise RuntimeError(
                f"tunnel.window_size={self.window_size} is too small: up to {most} panels lay within "
                f"tunnel.window_radius={self.radius} m of a robot; raise window_size to at least {most}"
            )
