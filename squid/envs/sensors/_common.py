"""Share input checks and Warp helpers between the ray-cast sensors (height scan, depth camera)."""

from __future__ import annotations

import math

import numpy as np
import warp as wp


@wp.func
def ray_hit_distance(
    mesh: wp.uint64,
    has_mesh: int,
    ground_z: float,
    has_ground: int,
    origin: wp.vec3,
    direction: wp.vec3,
    max_t: float,
):
    """Return the nearest hit parameter t in [0, max_t] on the mesh or the plane z = ground_z (max_t on a miss)."""
    t = max_t
    if has_mesh != 0:
        q = wp.mesh_query_ray(mesh, origin, direction, max_t)
        if q.result and q.t < t:
            t = q.t
    # The analytic plane is two-sided, like a triangle of the mesh: any crossing ahead of the origin counts.
    if has_ground != 0 and wp.abs(direction[2]) > 1.0e-9:
        tg = (ground_z - origin[2]) / direction[2]
        if tg >= 0.0 and tg < t:
            t = tg
    return t


def resolve_device(device) -> wp.Device:
    """Return the Warp device for ``device`` (None = Warp's default device), with a ValueError if unknown."""
    try:
        return wp.get_device(device)
    except Exception as exc:  # Warp raises RuntimeError/ValueError depending on the spelling
        raise ValueError(f"device={device!r} is not a Warp device: {exc}") from exc


def resolve_geometry(mesh, ground_z, device: wp.Device) -> tuple[int, int, float, int, object]:
    """Return (mesh_id, has_mesh, ground_z, has_ground, mesh_ref) for a wp.Mesh / mesh id / None plus ground."""
    mesh_ref = None
    if mesh is None:
        mesh_id, has_mesh = 0, 0
    elif isinstance(mesh, wp.Mesh):
        if wp.get_device(mesh.device) != device:
            raise ValueError(f"mesh lives on {mesh.device}, but the sensor device is {device}")
        # Keep a reference: the BVH is freed when the wp.Mesh is garbage collected, and the id would dangle.
        mesh_id, has_mesh, mesh_ref = int(mesh.id), 1, mesh
    elif isinstance(mesh, (int, np.integer)) and not isinstance(mesh, bool):
        if int(mesh) <= 0:
            raise ValueError(f"mesh id must be a positive wp.Mesh.id, got mesh={mesh!r}")
        mesh_id, has_mesh = int(mesh), 1
    else:
        raise ValueError(f"mesh must be a wp.Mesh, a wp.Mesh.id (int) or None, got mesh={type(mesh).__name__}")
    if ground_z is None:
        gz, has_ground = 0.0, 0
    else:
        gz = check_finite_float("ground_z", ground_z)
        has_ground = 1
    if not has_mesh and not has_ground:
        raise ValueError("mesh=None and ground_z=None: the sensor has nothing to hit; give a mesh or a ground_z")
    return mesh_id, has_mesh, gz, has_ground, mesh_ref


def check_positive_int(name: str, value) -> int:
    """Return ``value`` as int, raising ValueError naming ``name`` unless it is an integer > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) <= 0:
        raise ValueError(f"{name} must be a positive integer, got {name}={value!r}")
    return int(value)


def check_finite_float(name: str, value, positive: bool = False) -> float:
    """Return ``value`` as float, raising ValueError naming ``name`` if not finite (or not > 0 when asked)."""
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real number, got {name}={value!r}") from exc
    if not math.isfinite(out) or (positive and out <= 0.0):
        kind = "a finite number > 0" if positive else "a finite number"
        raise ValueError(f"{name} must be {kind}, got {name}={value!r}")
    return out


def check_body_index(bodies_per_world, base_body_index) -> tuple[int, int]:
    """Return (bodies_per_world, base_body_index) after checking 0 <= base_body_index < bodies_per_world."""
    bpw = check_positive_int("bodies_per_world", bodies_per_world)
    if isinstance(base_body_index, bool) or not isinstance(base_body_index, (int, np.integer)):
        raise ValueError(f"base_body_index must be an integer, got base_body_index={base_body_index!r}")
    if not 0 <= int(base_body_index) < bpw:
        raise ValueError(f"base_body_index={base_body_index!r} must lie in [0, bodies_per_world={bpw})")
    return bpw, int(base_body_index)


def check_body_q(body_q, num_envs: int, bodies_per_world: int, device: wp.Device) -> None:
    """Raise ValueError unless ``body_q`` is a 1-D wp.array of wp.transform on ``device`` holding every world."""
    if not isinstance(body_q, wp.array):
        raise ValueError(f"body_q must be a wp.array of wp.transform, got body_q={type(body_q).__name__}")
    if body_q.dtype != wp.transform:
        raise ValueError(f"body_q must have dtype wp.transform (float32), got body_q.dtype={body_q.dtype}")
    if body_q.ndim != 1:
        raise ValueError(f"body_q must be 1-D (num_bodies,), got body_q.shape={body_q.shape}")
    need = num_envs * bodies_per_world
    if body_q.shape[0] < need:
        raise ValueError(
            f"body_q.shape={body_q.shape} holds fewer than num_envs * bodies_per_world = {num_envs} * "
            f"{bodies_per_world} = {need} bodies"
        )
    if wp.get_device(body_q.device) != device:
        raise ValueError(f"body_q lives on {body_q.device}, but the sensor device is {device}")
