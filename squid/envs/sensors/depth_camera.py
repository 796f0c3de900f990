"""Forward pinhole depth camera on each robot base, ray cast against one world-frame mesh and/or a ground plane.

Convention (documented once, used by the env and the tests):

* Camera frame: with an identity ``cam_offset`` the camera axes are the base axes: optical axis = base +x,
  image up = base +z, image right = base -y. ``cam_offset`` is the base-from-camera transform (default: the
  Go2 URDF ``front_camera`` joint, xyz 0.32715 -0.00003 0.04297 m, rpy 0 0 0); ``pitch_down_deg`` then turns
  the camera nose-down about its own y axis. The camera follows the full base orientation (roll, pitch, yaw).
* Image: ``depth[env, row, col]``, row 0 = top of the image, col 0 = left (base +y side). Square pixels,
  pixel centres at (col + 0.5, row + 0.5), principal point at the image centre, focal length
  ``fx = fy = (width / 2) / tan(hfov / 2)`` pixels; the vertical field of view follows from the aspect ratio.
* Field of view: 87 deg horizontal by default, the depth FOV of the Intel RealSense D435 that legged-robot
  depth policies (e.g. extreme-parkour) simulate; the Go2's own front camera is an RGB camera and the paper's
  real robot uses a LiDAR, so neither gives a depth FOV. At 64 x 48 this is 70.8 deg vertical.
* Range: 3 m by default. The paper gives no range; in a 0.4-0.6 m wide tunnel the walls, floor and roof that
  matter are within 1-2 m, 3 m is the reliable range of a D435-class sensor, and a short range keeps the
  normalised image's resolution where the obstacles are.
* Depth: metric z-depth along the optical axis (not the ray length), metres; a ray that hits nothing closer
  than ``max_range`` (z-depth) reports ``max_range``. Each ray direction is scaled so that its optical-axis
  component is 1, so the ray parameter t returned by ``wp.mesh_query_ray`` already is the z-depth
  (t_unit * dot(unit_dir, axis)).
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from squid.envs.sensors._common import (
    check_body_index,
    check_body_q,
    check_finite_float,
    check_positive_int,
    ray_hit_distance,
    resolve_device,
    resolve_geometry,
)

GO2_FRONT_CAMERA_POS = (0.32715, -0.00003, 0.04297)  # m, base frame, Go2 URDF front_camera_joint


@wp.kernel
def depth_camera_kernel(
    mesh: wp.uint64,
    has_mesh: int,
    ground_z: float,
    has_ground: int,
    body_q: wp.array(dtype=wp.transform),
    bodies_per_world: int,
    base_body_index: int,
    cam_offset: wp.transform,
    ray_dirs: wp.array2d(dtype=wp.vec3),
    max_range: float,
    depth: wp.array3d(dtype=float),
):
    """Fill depth[env, row, col] with the optical-axis depth (m) of each pixel ray, max_range on a miss."""
    env, row, col = wp.tid()
    X = body_q[env * bodies_per_world + base_body_index] * cam_offset  # world-from-camera
    origin = wp.transform_get_translation(X)
    # Camera-frame direction has unit optical component, and rotation keeps it: t is the z-depth directly.
    direction = wp.transform_vector(X, ray_dirs[row, col])
    t = ray_hit_distance(mesh, has_mesh, ground_z, has_ground, origin, direction, max_range)
    depth[env, row, col] = wp.min(t, max_range)


def camera_ray_directions(width: int, height: int, hfov_deg: float) -> np.ndarray:
    """Return camera-frame ray directions (height, width, 3) scaled to unit optical (+x) component."""
    fx = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
    right = (np.arange(width) + 0.5 - width / 2.0) / fx  # along image right = camera -y
    up = (height / 2.0 - (np.arange(height) + 0.5)) / fx  # along image up = camera +z (square pixels)
    dirs = np.empty((height, width, 3), dtype=np.float64)
    dirs[..., 0] = 1.0
    dirs[..., 1] = -right[None, :]
    dirs[..., 2] = up[:, None]
    return dirs.astype(np.float32)


class DepthCamera:
    """Render (num_envs, height, width) optical-axis depth images (m) from a camera fixed on each base.

    Args:
        mesh: the tunnel/terrain ``wp.Mesh`` in world coordinates, its ``id`` (caller keeps it alive), or None.
        num_envs: number of worlds; base of world i is ``body_q[i * bodies_per_world + base_body_index]``.
        width, height: image size in pixels (paper: 64 x 48).
        hfov_deg: horizontal field of view in degrees, in (0, 180).
        max_range: farthest reported depth (m); misses report it.
        cam_offset: base-from-camera ``wp.transform`` (camera axes = base axes when identity), or None for
            the Go2 front camera position with identity rotation.
        pitch_down_deg: extra nose-down pitch of the camera about its own y axis (deg).
        device: Warp device of the mesh, of ``body_q`` and of the output.
        ground_z: height of an extra analytic ground plane (m), or None for none.
        bodies_per_world: stride of ``body_q`` between worlds (Newton layout).
        base_body_index: index of the base body inside each world.
    """

    def __init__(
        self,
        mesh,
        num_envs: int,
        width: int = 64,
        height: int = 48,
        hfov_deg: float = 87.0,
        max_range: float = 3.0,
        cam_offset: wp.transform | None = None,
        pitch_down_deg: float = 0.0,
        device=None,
        ground_z: float | None = None,
        bodies_per_world: int = 1,
        base_body_index: int = 0,
    ):
        self.device = resolve_device(device)
        self.num_envs = check_positive_int("num_envs", num_envs)
        self.width = check_positive_int("width", width)
        self.height = check_positive_int("height", height)
        self.hfov_deg = check_finite_float("hfov_deg", hfov_deg)
        if not 0.0 < self.hfov_deg < 180.0:
            raise ValueError(f"hfov_deg must lie in (0, 180) degrees, got hfov_deg={hfov_deg!r}")
        self.max_range = check_finite_float("max_range", max_range, positive=True)
        self.pitch_down_deg = check_finite_float("pitch_down_deg", pitch_down_deg)
        self.bodies_per_world, self.base_body_index = check_body_index(bodies_per_world, base_body_index)
        self._mesh_id, self._has_mesh, self.ground_z, self._has_ground, self._mesh_ref = resolve_geometry(
            mesh, ground_z, self.device
        )
        if not self._has_ground:
            self.ground_z = None
        self.cam_offset = _camera_offset(cam_offset, self.pitch_down_deg)
        self.fx = self.fy = (self.width / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)  # pixels
        self.cx, self.cy = self.width / 2.0, self.height / 2.0  # pixels, principal point
        self.vfov_deg = math.degrees(2.0 * math.atan(self.cy / self.fy))
        self.ray_dirs_camera = camera_ray_directions(self.width, self.height, self.hfov_deg)
        self._ray_dirs = wp.array(self.ray_dirs_camera, dtype=wp.vec3, device=self.device)
        # Allocated once; update() refills it in place so graphs and torch views stay valid.
        self.depth = wp.zeros((self.num_envs, self.height, self.width), dtype=float, device=self.device)
        self._depth_torch = None

    @property
    def depth_torch(self):
        """Return a zero-copy torch view of ``depth``, shape (num_envs, height, width), metres."""
        if self._depth_torch is None:
            self._depth_torch = wp.to_torch(self.depth)
        return self._depth_torch

    def update(self, body_q: wp.array) -> wp.array:
        """Render every env for the base poses in ``body_q`` (wp.transform, xyzw) and return ``depth`` (m)."""
        check_body_q(body_q, self.num_envs, self.bodies_per_world, self.device)
        wp.launch(
            depth_camera_kernel,
            dim=(self.num_envs, self.height, self.width),
            inputs=[
                wp.uint64(self._mesh_id),
                self._has_mesh,
                float(self.ground_z or 0.0),
                self._has_ground,
                body_q,
                self.bodies_per_world,
                self.base_body_index,
                self.cam_offset,
                self._ray_dirs,
                self.max_range,
            ],
            outputs=[self.depth],
            device=self.device,
        )
        return self.depth


def _camera_offset(cam_offset, pitch_down_deg: float) -> wp.transform:
    """Return the base-from-camera transform with the nose-down pitch appended in the camera frame."""
    if cam_offset is None:
        cam_offset = wp.transform(wp.vec3(*GO2_FRONT_CAMERA_POS), wp.quat_identity())
    elif not isinstance(cam_offset, wp.transform):
        try:
            vals = np.asarray(cam_offset, dtype=np.float64).ravel()
        except (TypeError, ValueError) as exc:
            raise ValueError(f"cam_offset must be a wp.transform (p, q xyzw), got cam_offset={cam_offset!r}") from exc
        if vals.size != 7 or not np.all(np.isfinite(vals)):
            raise ValueError(f"cam_offset must hold 7 finite values (x y z qx qy qz qw), got cam_offset={cam_offset!r}")
        q = vals[3:]
        if not abs(np.linalg.norm(q) - 1.0) < 1.0e-3:
            raise ValueError(f"cam_offset quaternion must have unit norm, got |q|={np.linalg.norm(q):.4f}")
        cam_offset = wp.transform(wp.vec3(*vals[:3]), wp.quat(*(q / np.linalg.norm(q))))
    # Positive rotation about +y takes +x (optical axis) towards -z: nose down.
    pitch = wp.quat_from_axis_angle(wp.vec3(0.0, 1.0, 0.0), math.radians(pitch_down_deg))
    return wp.transform(wp.transform_get_translation(cam_offset), wp.transform_get_rotation(cam_offset) * pitch)
