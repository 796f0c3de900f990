"""The env's height scan and depth camera, cast with ``mujoco.mj_ray`` / ``mj_multiRay`` on the inner mesh geom.

Same conventions as ``squid/envs/sensors/height_scan.py`` and ``depth_camera.py`` (see their docstrings):

* height scan: the 12 x 9 grid in the base's yaw frame (x outer, y inner), vertical rays from the base height
  (the env passes no ray-start offset), ``max_dist`` long; a value is ``-t`` (a miss reads ``-max_dist``).
  The env's observation is ``clip(h + height_scan.offset, -1, 1)``, scaled by ``obs_scales.height_measurements``.
* depth: pinhole camera at the Go2 ``front_camera`` joint, optical axis = base +x, image up = base +z, turned
  ``pitch_down_deg`` nose-down; ``fx = (W / 2) / tan(hfov / 2)``, pixel centres at +0.5; rays scaled to a unit
  optical component, so the ray parameter is the z-depth; a miss reads ``max_range``. The student sees
  ``(clip(depth, 0.1, max_range) - 0.1) / (max_range - 0.1)`` (DepthAugmentation's normalisation, no noise).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from squid.sim2sim.scene import SENSE_GROUP

GO2_FRONT_CAMERA_POS = (0.32715, -0.00003, 0.04297)  # m, base frame (URDF front_camera_joint)
DEPTH_MIN_RANGE = 0.1  # m, DepthAugmentationCfg.min_range


def sense_groups() -> np.ndarray:
    g = np.zeros(6, dtype=np.uint8)
    g[SENSE_GROUP] = 1
    return g


def camera_ray_directions(width: int, height: int, hfov_deg: float) -> np.ndarray:
    """Camera-frame ray directions (H, W, 3), unit optical (+x) component (``depth_camera.camera_ray_directions``)."""
    fx = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
    right = (np.arange(width) + 0.5 - width / 2.0) / fx
    up = (height / 2.0 - (np.arange(height) + 0.5)) / fx
    dirs = np.empty((height, width, 3))
    dirs[..., 0] = 1.0
    dirs[..., 1] = -right[None, :]
    dirs[..., 2] = up[:, None]
    return dirs


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a wxyz quaternion."""
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


class HeightScan:
    """Downward rays on the yaw-aligned grid around the base."""

    def __init__(self, points_x, points_y, max_dist: float = 1.0, ray_start_offset: float = 0.0):
        gx, gy = np.meshgrid(np.asarray(points_x, float), np.asarray(points_y, float), indexing="ij")
        self.points = np.stack([gx.ravel(), gy.ravel()], axis=1)
        self.max_dist, self.offset = float(max_dist), float(ray_start_offset)
        self._groups, self._gid = sense_groups(), np.zeros(1, dtype=np.int32)
        self._down = np.array([0.0, 0.0, -1.0])

    def __call__(self, m, d, base_pos: np.ndarray, base_rot: np.ndarray) -> np.ndarray:
        """Return (P,) heights [m] relative to the base (negative below), clipped to max_dist."""
        fwd = base_rot[:, 0]
        n = math.hypot(fwd[0], fwd[1])
        c, s = (fwd[0] / n, fwd[1] / n) if n > 1e-6 else (1.0, 0.0)
        out = np.empty(len(self.points))
        o = np.empty(3)
        for k, (px, py) in enumerate(self.points):
            o[0] = base_pos[0] + c * px - s * py
            o[1] = base_pos[1] + s * px + c * py
            o[2] = base_pos[2] + self.offset
            t = mujoco.mj_ray(m, d, o, self._down, self._groups, 1, -1, self._gid)
            t = self.max_dist if (t < 0 or t > self.max_dist) else t
            out[k] = self.offset - t
        return out


class DepthCamera:
    """Forward pinhole depth camera on the base, one ``mj_multiRay`` per image."""

    def __init__(self, width: int = 64, height: int = 48, hfov_deg: float = 87.0, max_range: float = 3.0,
                 pitch_down_deg: float = 10.0, cam_pos=GO2_FRONT_CAMERA_POS):
        self.width, self.height, self.max_range = int(width), int(height), float(max_range)
        self.dirs_cam = camera_ray_directions(self.width, self.height, hfov_deg).reshape(-1, 3)
        a = math.radians(pitch_down_deg)  # positive rotation about +y takes +x towards -z
        self.R_pitch = np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])
        self.cam_pos = np.asarray(cam_pos, dtype=float)
        n = self.width * self.height
        self._dist, self._gid, self._groups = np.zeros(n), np.zeros(n, dtype=np.int32), sense_groups()
        self.cutoff = self.max_range * float(np.linalg.norm(self.dirs_cam, axis=1).max()) + 1e-3

    def pose(self, base_pos: np.ndarray, base_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the camera origin (3,) and world-frame ray directions (N, 3)."""
        R = base_rot @ self.R_pitch
        return base_pos + base_rot @ self.cam_pos, self.dirs_cam @ R.T

    def __call__(self, m, d, base_pos: np.ndarray, base_rot: np.ndarray) -> np.ndarray:
        """Return the (H, W) z-depth image [m], ``max_range`` where nothing is closer."""
        origin, dirs = self.pose(base_pos, base_rot)
        mujoco.mj_multiRay(m, d, origin, np.ascontiguousarray(dirs).ravel(), self._groups, 1, -1, self._gid,
                           self._dist, None, len(dirs), self.cutoff)
        t = np.where(self._dist < 0, self.max_range, np.minimum(self._dist, self.max_range))
        return t.reshape(self.height, self.width)


def normalize_depth(depth: np.ndarray, max_range: float = 3.0, min_range: float = DEPTH_MIN_RANGE) -> np.ndarray:
    """Map depth [m] to [0, 1] as the env's DepthAugmentation does (clip, then linear)."""
    return (np.clip(depth, min_range, max_range) - min_range) / (max_range - min_range)
