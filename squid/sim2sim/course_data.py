"""One trial's course and the per-course figures the Newton env derives from it, computed without the env.

Mirrors ``TunnelTerrain`` (``_build_tensors``, ``_walkway``, ``spawn_cells``) for a single course placed with its
entry at the origin: the centreline resampled to ``centerline_points``, the walkway (middle of the floor's
lateral span), the floor and ceiling heights under it, the spawn point, roll and height, and the course length.
Vertical first-hit queries use trimesh's ray caster on the course's inner mesh (the env uses Warp on the same
mesh); the MuJoCo run itself senses with ``mj_ray``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from squid.tunnels import CourseOptions, make_course
from squid.tunnels.walkway import walkway


def trial_course(tunnel_class: str, band: str, seed: int, col: int, row: int = 0, num_blocks: int = 3,
                 wall_thickness: float = 0.1):
    """Return the course of grid cell (row, col) as ``make_grid`` generates it for the protocol's bands."""
    course_seed = int(np.random.SeedSequence([int(seed), int(row), int(col)]).generate_state(1)[0])
    return make_course(tunnel_class, band=band, seed=course_seed, num_blocks=num_blocks,
                       options=CourseOptions(wall_thickness=float(wall_thickness)))


@dataclass
class CourseData:
    """A course placed with its entry at the origin, and its centreline figures (arrays over M points)."""

    course: object
    offset: np.ndarray  # added to course coordinates
    mesh: trimesh.Trimesh  # inner surface, placed
    points: np.ndarray  # (M, 3) walkway
    tangents: np.ndarray  # (M, 3)
    s: np.ndarray  # (M,)
    floor: np.ndarray  # (M,) floor under the walkway (highest of centre and footholds)
    ceiling: np.ndarray  # (M,)
    roll: np.ndarray  # (M,)
    floor_mid: np.ndarray  # (M,)
    length: float
    stance_half_width: float = 0.19

    def spawn(self, spawn_s: float = 0.4, max_height: float = 0.34) -> dict:
        """Return the spawn (``TunnelTerrain.spawn_cells`` and ``TunnelRobot._spawn_position/_rotation``)."""
        k = int(np.argmin(np.abs(self.s - spawn_s)))
        t, roll, floor = self.tangents[k], float(self.roll[k]), float(self.floor_mid[k])
        height = min(float(self.ceiling[k]) - floor - 0.08, max_height)  # room over the mid-stance floor
        yaw = float(np.arctan2(t[1], t[0]))
        side = -np.sin(roll) * height
        pos = self.points[k].copy()
        pos[0] += -np.sin(yaw) * side
        pos[1] += np.cos(yaw) * side
        pos[2] = floor + height * np.cos(roll)
        # yaw quaternion times roll quaternion (wxyz)
        qy = np.array([np.cos(0.5 * yaw), 0.0, 0.0, np.sin(0.5 * yaw)])
        qr = np.array([np.cos(0.5 * roll), np.sin(0.5 * roll), 0.0, 0.0])
        return {"pos": pos, "quat": quat_mul(qy, qr), "index": k}

    def nearest(self, p: np.ndarray) -> int:
        return int(np.argmin(np.sum((self.points - p[None, :]) ** 2, axis=1)))


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of wxyz quaternions."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def first_hit_z(mesh: trimesh.Trimesh, origins: np.ndarray, direction: float) -> np.ndarray:
    """z of each vertical ray's first hit on an inner face seen from inside (NaN otherwise): ``_first_hit``."""
    origins = np.asarray(origins, dtype=float)
    dirs = np.zeros_like(origins)
    dirs[:, 2] = direction
    locs, ray_idx, tri_idx = mesh.ray.intersects_location(origins, dirs, multiple_hits=True)
    out = np.full(len(origins), np.nan)
    if len(ray_idx) == 0:
        return out
    t = (locs[:, 2] - origins[ray_idx, 2]) * direction
    order = np.lexsort((t, ray_idx))  # nearest hit per ray first
    ray_idx, tri_idx, t = ray_idx[order], tri_idx[order], t[order]
    first = np.ones(len(ray_idx), dtype=bool)
    first[1:] = ray_idx[1:] != ray_idx[:-1]
    r, f, tt = ray_idx[first], tri_idx[first], t[first]
    facing = mesh.face_normals[f, 2] * direction < 0.0
    out[r[facing]] = origins[r[facing], 2] + direction * tt[facing]
    return out


def course_data(course, centerline_points: int = 160, stance_half_width: float = 0.19) -> CourseData:
    """Return the placed course and its centreline figures (``TunnelTerrain._build_tensors`` for one cell)."""
    offset = -np.asarray(course.entry, dtype=float)
    mesh = course.sensing_mesh.copy()  # with the exit apron, as TunnelGrid.mesh (the env's ray-cast surface)
    cl = course.centerline
    s = np.linspace(0.0, course.length, int(centerline_points))
    _, t = cl.sample(s)
    floor_c = np.interp(s, cl.s, course.floor_height)
    walk, left, right, ceil = walkway(course, s, stance_half_width, lambda o, d: first_hit_z(mesh, o, d))
    floor = np.maximum(floor_c, np.maximum(left, right)) + offset[2]
    roll = np.clip(np.arctan2(left - right, 2.0 * stance_half_width), -0.7, 0.7)
    floor_mid = np.maximum(floor_c, 0.5 * (left + right)) + offset[2]
    placed = mesh.copy()
    placed.apply_translation(offset)
    return CourseData(course, offset, placed, walk + offset, t, s, floor, ceil + offset[2], roll, floor_mid,
                      float(course.length), stance_half_width)
