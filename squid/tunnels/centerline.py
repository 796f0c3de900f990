"""Centerline of a course: points on the floor datum, moving frames, distance along the course.

Frames are (tangent, lateral, up): the tangent follows the course's heading (yaw) and slope
(pitch); lateral is horizontal and points left; up = tangent x lateral. Cross-section (u, v)
coordinates map to the world as point + u * lateral + v * up, all in metres, z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Centerline:
    """Points (M, 3) m, unit tangents/laterals/ups (M, 3) and distance along the course s (M,) m."""

    points: np.ndarray
    tangents: np.ndarray
    lateral: np.ndarray
    up: np.ndarray
    s: np.ndarray

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Return points (N, 3) and unit tangents (N, 3) at distances ``s`` (m), clamped to the ends."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), self.s[0], self.s[-1])
        points = np.stack([np.interp(s, self.s, self.points[:, k]) for k in range(3)], axis=1)
        tangents = np.stack([np.interp(s, self.s, self.tangents[:, k]) for k in range(3)], axis=1)
        return points, tangents / np.linalg.norm(tangents, axis=1, keepdims=True)

    def to_dict(self) -> dict:
        """Return the centerline as JSON-ready lists."""
        return {"points": self.points.tolist(), "tangents": self.tangents.tolist(), "s": self.s.tolist()}


def frames(pitch: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return tangent, lateral and up unit vectors (M, 3) for pitch and yaw angles (rad)."""
    cp, sp, cy, sy = np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    tangent = np.stack([cp * cy, cp * sy, sp], axis=1)
    lateral = np.stack([-sy, cy, np.zeros_like(yaw)], axis=1)
    up = np.cross(tangent, lateral)
    return tangent, lateral, up


def integrate_centerline(s: np.ndarray, pitch_fn, yaw_fn) -> Centerline:
    """Integrate points from distances ``s`` (m) and pitch/yaw functions of s (rad), from the origin."""
    s = np.asarray(s, dtype=float)
    mid = 0.5 * (s[1:] + s[:-1])
    # Midpoint rule per segment: exact for straight blocks, second order in the bends.
    step_dir, _, _ = frames(pitch_fn(mid), yaw_fn(mid))
    points = np.zeros((len(s), 3))
    points[1:] = np.cumsum(step_dir * np.diff(s)[:, None], axis=0)
    tangent, lateral, up = frames(pitch_fn(s), yaw_fn(s))
    return Centerline(points=points, tangents=tangent, lateral=lateral, up=up, s=s)
