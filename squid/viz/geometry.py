"""Robot collision primitives and per-step poses as plain numpy, read from a Newton model and state.

Shared by the rerun logger and the matplotlib renderer, so neither touches Warp. Conventions: quaternions
are xyzw (Newton and rerun agree), positions in metres, the Z axis is up. Newton's capsules and cylinders
run along their local +Z axis and are centred on their frame; ``shape_scale`` holds (radius, half height)
for them, the half extents for a box, the radius for a sphere and the semi-axes for an ellipsoid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# newton.GeoType values (Newton 1.8); kept here so this module imports without Newton.
GEO_SPHERE, GEO_CAPSULE, GEO_ELLIPSOID, GEO_CYLINDER, GEO_BOX = 3, 4, 5, 6, 7
PRIMITIVE_NAMES = {GEO_SPHERE: "sphere", GEO_CAPSULE: "capsule", GEO_ELLIPSOID: "ellipsoid",
                   GEO_CYLINDER: "cylinder", GEO_BOX: "box"}


@dataclass
class RobotGeometry:
    """Collision primitives of one robot (the template world), each in its body's frame.

    Attributes:
        body_names: names of the template bodies (``bodies_per_world`` of them).
        shape_body: (S,) template body index of each shape.
        shape_type: (S,) ``newton.GeoType`` value of each shape.
        shape_scale: (S, 3) Newton shape scale (see the module docstring).
        shape_pos: (S, 3) shape origin in its body frame [m].
        shape_quat: (S, 4) shape rotation in its body frame, xyzw.
        shape_is_foot: (S,) True for foot shapes (their contacts are foot contacts).
    """

    body_names: list[str]
    shape_body: np.ndarray
    shape_type: np.ndarray
    shape_scale: np.ndarray
    shape_pos: np.ndarray
    shape_quat: np.ndarray
    shape_is_foot: np.ndarray

    @property
    def bodies_with_shapes(self) -> list[int]:
        """Return the template body indices that own at least one primitive, in order."""
        return sorted({int(b) for b, t in zip(self.shape_body, self.shape_type) if int(t) in PRIMITIVE_NAMES})


def robot_geometry_from_scene(scene) -> RobotGeometry:
    """Return the primitives of world 0 of a ``NewtonScene`` (every world holds the same robot)."""
    m, ns, nb = scene.model, scene.shapes_per_world, scene.bodies_per_world
    shape_world = m.shape_world.numpy()
    rows = np.flatnonzero(shape_world == 0)[:ns]
    xf = m.shape_transform.numpy()[rows]
    return RobotGeometry(
        body_names=list(scene.body_names),
        shape_body=m.shape_body.numpy()[rows] % nb,
        shape_type=m.shape_type.numpy()[rows].astype(int),
        shape_scale=m.shape_scale.numpy()[rows].astype(np.float64),
        shape_pos=xf[:, :3].astype(np.float64),
        shape_quat=xf[:, 3:7].astype(np.float64),
        shape_is_foot=np.asarray(scene.shape_is_foot, dtype=bool),
    )


def body_poses(scene) -> np.ndarray:
    """Return the body poses of every world, shape (num_envs, bodies_per_world, 7): position [m], quat xyzw."""
    q = scene.state_0.body_q.numpy()  # state_0 is re-read each call: the scene swaps its state buffers
    return q.reshape(scene.num_envs, scene.bodies_per_world, 7).astype(np.float64)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by quaternions ``q`` (..., 4, xyzw)."""
    xyz, w = q[..., :3], q[..., 3:4]
    t = 2.0 * np.cross(xyz, v)
    return v + w * t + np.cross(xyz, t)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the Hamilton product a * b of xyzw quaternions (broadcasting)."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def shape_world_positions(geometry: RobotGeometry, poses: np.ndarray) -> np.ndarray:
    """Return each shape's origin in the world, shape (num_envs, S, 3), from body poses (num_envs, B, 7)."""
    bq = poses[:, geometry.shape_body]  # (N, S, 7)
    return bq[..., :3] + quat_rotate(bq[..., 3:7], np.broadcast_to(geometry.shape_pos, bq[..., :3].shape))


def view_offsets(env) -> np.ndarray:
    """Return per-env display offsets (num_envs, 3) [m]: a grid of ``env.env_spacing`` when all robots coincide.

    Newton worlds never collide, so flat-ground envs all spawn at the origin and would overlap on screen. An
    env with its own origins (a terrain or tunnel grid), or with tunnel geometry, is drawn where it is.
    """
    n = env.num_envs
    origins = env.env_origins.detach().cpu().numpy() if hasattr(env, "env_origins") else np.zeros((n, 3))
    if tunnel_meshes(env) or np.ptp(origins, axis=0).max(initial=0.0) > 1e-6:
        return np.zeros((n, 3))
    spacing = float(getattr(env.cfg.env, "env_spacing", 1.5))
    cols = int(np.ceil(np.sqrt(n)))
    idx = np.arange(n)
    return np.stack([(idx // cols) * spacing, (idx % cols) * spacing, np.zeros(n)], axis=1)


def tunnel_meshes(env) -> list:
    """Return the env's static tunnel meshes (trimesh) if it exposes ``tunnel_mesh`` or ``tunnel_meshes``."""
    found = getattr(env, "tunnel_meshes", None)
    if found is None:
        found = getattr(env, "tunnel_mesh", None)
    if found is None:
        return []
    if isinstance(found, dict):
        return list(found.values())
    return list(found) if isinstance(found, (list, tuple)) else [found]
