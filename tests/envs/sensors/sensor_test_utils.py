"""Build trimesh test scenes, random base poses and independent trimesh/numpy ray-cast references."""

from __future__ import annotations

import numpy as np
import trimesh
import warp as wp

wp.config.log_level = wp.LOG_WARNING  # silence the per-module "load" lines

# Kernel tests run on the CPU, and on the GPU too when one is present.
DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else [])

TUBE_RADIUS = 0.45  # m, inner radius of the closed test tube (a narrow circle tunnel)
TUBE_AXIS_Z = 0.45  # m, tube axis height: the floor touches z = 0
TUBE_LENGTH = 6.0  # m, along world x, centred at x = 0


def tube_mesh(radius=TUBE_RADIUS, axis_z=TUBE_AXIS_Z, length=TUBE_LENGTH, sections=256) -> trimesh.Trimesh:
    """Return a closed thick-walled tube along world x with inner radius ``radius`` (m)."""
    tube = trimesh.creation.annulus(r_min=radius, r_max=radius + 0.05, height=length, sections=sections)
    tube.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2.0, [0.0, 1.0, 0.0]))  # z axis -> x
    tube.apply_translation([0.0, 0.0, axis_z])
    return tube


def box_room(extents=(4.0, 3.0, 2.5), center=(0.0, 0.0, 1.0)) -> trimesh.Trimesh:
    """Return a closed box whose inner faces form a room (m)."""
    room = trimesh.creation.box(extents=extents)
    room.apply_translation(center)
    return room


def icosphere_scene(seed=0, count=10) -> trimesh.Trimesh:
    """Return random icospheres around the origin on a 10 m ground slab, as one mesh (m)."""
    rng = np.random.default_rng(seed)
    parts = [trimesh.creation.box(extents=(10.0, 10.0, 0.1), transform=trimesh.transformations.translation_matrix([0, 0, -0.05]))]
    for _ in range(count):
        s = trimesh.creation.icosphere(subdivisions=2, radius=rng.uniform(0.2, 0.6))
        s.apply_translation(rng.uniform([-2.5, -2.5, -0.2], [2.5, 2.5, 1.5]))
        parts.append(s)
    return trimesh.util.concatenate(parts)


def to_warp_mesh(tm: trimesh.Trimesh, device) -> wp.Mesh:
    """Return a wp.Mesh holding the vertices and faces of a trimesh."""
    return wp.Mesh(
        points=wp.array(np.asarray(tm.vertices, dtype=np.float32), dtype=wp.vec3, device=device),
        indices=wp.array(np.asarray(tm.faces, dtype=np.int32).ravel(), dtype=wp.int32, device=device),
    )


def quat_from_rpy(roll, pitch, yaw) -> np.ndarray:
    """Return xyzw quaternions (..., 4) of the ZYX-Euler rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = np.cos(np.asarray(roll) / 2), np.sin(np.asarray(roll) / 2)
    cp, sp = np.cos(np.asarray(pitch) / 2), np.sin(np.asarray(pitch) / 2)
    cy, sy = np.cos(np.asarray(yaw) / 2), np.sin(np.asarray(yaw) / 2)
    return np.stack(
        [sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy],
        axis=-1,
    )


def quat_to_matrix(q) -> np.ndarray:
    """Return rotation matrices (..., 3, 3) of xyzw quaternions (..., 4)."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def random_poses(rng, n, low, high, max_roll=0.3, max_pitch=0.3, max_yaw=np.pi) -> np.ndarray:
    """Return (n, 7) base poses [x y z qx qy qz qw] with positions in [low, high] (m) and bounded angles (rad)."""
    pos = rng.uniform(low, high, size=(n, 3))
    q = quat_from_rpy(rng.uniform(-max_roll, max_roll, n), rng.uniform(-max_pitch, max_pitch, n), rng.uniform(-max_yaw, max_yaw, n))
    return np.concatenate([pos, q], axis=1)


def body_q_array(poses, device, bodies_per_world=1) -> wp.array:
    """Return a Newton-layout body_q (wp.transform) with ``poses`` as body 0 of each world and junk elsewhere."""
    poses = np.asarray(poses, dtype=np.float32)
    full = np.tile(np.array([9.0, 9.0, 9.0, 0.0, 0.0, 0.0, 1.0], dtype=np.float32), (len(poses) * bodies_per_world, 1))
    full[::bodies_per_world] = poses
    return wp.array(full, dtype=wp.transform, device=device)


def first_hit_distance(tm: trimesh.Trimesh, origins, directions) -> np.ndarray:
    """Return the distance (m) along unit ``directions`` to the nearest trimesh hit per ray (inf on a miss)."""
    directions = np.asarray(directions, dtype=np.float64)
    directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    locations, index_ray, _ = tm.ray.intersects_location(origins, directions, multiple_hits=True)
    dist = np.full(len(origins), np.inf)
    if len(index_ray):
        s = np.einsum("ij,ij->i", locations - origins[index_ray], directions[index_ray])
        np.minimum.at(dist, index_ray, s)
    return dist


def yaw_grid_origins(poses, points_x, points_y, z_offset=0.0) -> np.ndarray:
    """Return (n, P, 3) scan ray origins: grid turned by each base's heading, at base z + offset (m)."""
    poses = np.asarray(poses, dtype=np.float64)
    fwd = quat_to_matrix(poses[:, 3:])[:, :, 0]
    yaw = np.arctan2(fwd[:, 1], fwd[:, 0])
    gx, gy = np.meshgrid(points_x, points_y, indexing="ij")
    gx, gy = gx.ravel()[None], gy.ravel()[None]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    x = poses[:, 0:1] + c * gx - s * gy
    y = poses[:, 1:2] + s * gx + c * gy
    z = np.broadcast_to(poses[:, 2:3] + z_offset, x.shape)
    return np.stack([x, y, z], axis=-1)
