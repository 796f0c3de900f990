"""Height scan around each robot base: vertical rays against one world-frame mesh and/or a ground plane.

Convention (documented once, used by the env and the tests):

* Grid: ``points_x`` (forward) x ``points_y`` (left) in the base's *yaw* frame, in metres. As in legged_gym,
  only the heading turns the grid; roll and pitch do not tilt it, so every ray stays vertical. The heading is
  the direction of the base +x axis projected onto the horizontal plane (the ZYX-Euler yaw).
* Ray origin: ``(x, y)`` of the grid point, ``z = base_z + ray_start_offset``. The default offset is 0: the
  base is inside the tunnel, so a ray starting at base height and going down meets the floor first and can
  never see the ceiling (legged_gym starts at +20 m, which inside a tunnel would measure the roof). A small
  positive offset helps on steep up-slopes where the floor ahead rises above the base, but it must stay below
  the lowest ceiling over the scan footprint.
* Layers: ``"floor"`` casts down (-z) and reports ``floor_z - base_z`` (negative when the floor is below the
  base); ``"ceiling"`` casts up (+z) and reports ``ceiling_z - base_z`` (positive). Both are clipped by the
  ray length ``max_dist``: floor values lie in [offset - max_dist, offset], ceiling values in
  [offset, offset + max_dist], and a miss reports that clip limit (offset -/+ max_dist).
* Geometry: pass the static tunnel/terrain mesh only (not the robots), so a scan never sees its own legs.
* Output: ``heights`` of shape (num_envs, num_layers * len(points_x) * len(points_y)), float32, metres;
  layer-major, then x, then y: reshape to (num_envs, num_layers, nx, ny).
"""

from __future__ import annotations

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

# The paper's 108-point grid (12 x 9), 0.1 m spacing; a suggestion, the task config decides.
GO2_SCAN_POINTS_X = tuple(np.round(np.linspace(-0.5, 0.6, 12), 4).tolist())  # m, base forward
GO2_SCAN_POINTS_Y = tuple(np.round(np.linspace(-0.4, 0.4, 9), 4).tolist())  # m, base left

_LAYER_DIRECTION = {"floor": -1.0, "ceiling": 1.0}


@wp.kernel
def height_scan_kernel(
    mesh: wp.uint64,
    has_mesh: int,
    ground_z: float,
    has_ground: int,
    body_q: wp.array(dtype=wp.transform),
    bodies_per_world: int,
    base_body_index: int,
    points: wp.array(dtype=wp.vec2),
    layer_dir: wp.array(dtype=float),
    ray_start_offset: float,
    max_dist: float,
    heights: wp.array2d(dtype=float),
):
    """Fill heights[env, layer * P + p] with (hit_z - base_z) of a vertical ray under/over grid point p (m)."""
    env, layer, p = wp.tid()
    X = body_q[env * bodies_per_world + base_body_index]
    base = wp.transform_get_translation(X)
    fwd = wp.quat_rotate(wp.transform_get_rotation(X), wp.vec3(1.0, 0.0, 0.0))
    # Heading from the projected forward axis; a vertical forward axis (pitch +-90 deg) falls back to yaw 0.
    n = wp.sqrt(fwd[0] * fwd[0] + fwd[1] * fwd[1])
    c = 1.0
    s = 0.0
    if n > 1.0e-6:
        c = fwd[0] / n
        s = fwd[1] / n
    pt = points[p]
    origin = wp.vec3(
        base[0] + c * pt[0] - s * pt[1],
        base[1] + s * pt[0] + c * pt[1],
        base[2] + ray_start_offset,
    )
    dz = layer_dir[layer]
    t = ray_hit_distance(mesh, has_mesh, ground_z, has_ground, origin, wp.vec3(0.0, 0.0, dz), max_dist)
    heights[env, layer * points.shape[0] + p] = ray_start_offset + dz * t


class HeightScanner:
    """Measure floor (and optionally ceiling) heights relative to each base on a yaw-aligned grid (m).

    Args:
        mesh: the tunnel/terrain ``wp.Mesh`` in world coordinates, its ``id`` (caller keeps it alive), or None.
        num_envs: number of worlds; base of world i is ``body_q[i * bodies_per_world + base_body_index]``.
        points_x: 1-D grid coordinates along base forward (m), e.g. 12 values.
        points_y: 1-D grid coordinates along base left (m), e.g. 9 values.
        device: Warp device of the mesh, of ``body_q`` and of the output.
        ground_z: height of an extra analytic ground plane (m), or None for none.
        max_dist: ray length (m); sets the clip range and the miss value (see module docstring).
        layers: ordered subset of ("floor", "ceiling"); ("floor", "ceiling") gives 216 values for 12 x 9.
        ray_start_offset: ray origin height above the base (m); keep it below the lowest ceiling.
        bodies_per_world: stride of ``body_q`` between worlds (Newton layout).
        base_body_index: index of the base body inside each world.
    """

    def __init__(
        self,
        mesh,
        num_envs: int,
        points_x,
        points_y,
        device=None,
        ground_z: float | None = None,
        max_dist: float = 1.0,
        layers: tuple[str, ...] = ("floor",),
        ray_start_offset: float = 0.0,
        bodies_per_world: int = 1,
        base_body_index: int = 0,
    ):
        self.device = resolve_device(device)
        self.num_envs = check_positive_int("num_envs", num_envs)
        self.points_x = _check_axis("points_x", points_x)
        self.points_y = _check_axis("points_y", points_y)
        self.max_dist = check_finite_float("max_dist", max_dist, positive=True)
        self.ray_start_offset = check_finite_float("ray_start_offset", ray_start_offset)
        self.bodies_per_world, self.base_body_index = check_body_index(bodies_per_world, base_body_index)
        self.layers = _check_layers(layers)
        self._mesh_id, self._has_mesh, self.ground_z, self._has_ground, self._mesh_ref = resolve_geometry(
            mesh, ground_z, self.device
        )
        if not self._has_ground:
            self.ground_z = None
        gx, gy = np.meshgrid(self.points_x, self.points_y, indexing="ij")  # x outer, y inner (legged_gym order)
        self.points_base = np.stack([gx.ravel(), gy.ravel()], axis=1).astype(np.float32)  # (P, 2), m
        self.num_points = self.points_base.shape[0]
        self._points = wp.array(self.points_base, dtype=wp.vec2, device=self.device)
        self._layer_dir = wp.array([_LAYER_DIRECTION[n] for n in self.layers], dtype=float, device=self.device)
        # Allocated once; update() refills it in place so graphs and torch views stay valid.
        self.heights = wp.zeros((self.num_envs, self.num_values), dtype=float, device=self.device)
        self._heights_torch = None

    @property
    def num_values(self) -> int:
        """Return the number of values per env: num_layers * len(points_x) * len(points_y)."""
        return len(self.layers) * self.num_points

    @property
    def miss_values(self) -> dict[str, float]:
        """Return the value reported per layer when a ray hits nothing within max_dist (m)."""
        return {n: self.ray_start_offset + _LAYER_DIRECTION[n] * self.max_dist for n in self.layers}

    @property
    def heights_torch(self):
        """Return a zero-copy torch view of ``heights``, shape (num_envs, num_values), metres."""
        if self._heights_torch is None:
            self._heights_torch = wp.to_torch(self.heights)
        return self._heights_torch

    def update(self, body_q: wp.array) -> wp.array:
        """Cast every ray for the base poses in ``body_q`` (wp.transform, xyzw) and return ``heights`` (m)."""
        check_body_q(body_q, self.num_envs, self.bodies_per_world, self.device)
        wp.launch(
            height_scan_kernel,
            dim=(self.num_envs, len(self.layers), self.num_points),
            inputs=[
                wp.uint64(self._mesh_id),
                self._has_mesh,
                float(self.ground_z or 0.0),
                self._has_ground,
                body_q,
                self.bodies_per_world,
                self.base_body_index,
                self._points,
                self._layer_dir,
                self.ray_start_offset,
                self.max_dist,
            ],
            outputs=[self.heights],
            device=self.device,
        )
        return self.heights


def _check_axis(name: str, values) -> np.ndarray:
    """Return a 1-D float32 array of finite grid coordinates (m), raising ValueError naming ``name``."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a 1-D sequence of numbers (m), got {name}={values!r}") from exc
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence (m), got {name} with shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {name}={values!r}")
    return arr.astype(np.float32)


def _check_layers(layers) -> tuple[str, ...]:
    """Return ``layers`` as a tuple after checking it is a non-empty, duplicate-free subset of floor/ceiling."""
    if isinstance(layers, str):
        layers = (layers,)
    layers = tuple(layers)
    if not layers or len(set(layers)) != len(layers) or any(n not in _LAYER_DIRECTION for n in layers):
        raise ValueError(f"layers must be a non-empty ordered subset of ('floor', 'ceiling'), got layers={layers!r}")
    return layers
