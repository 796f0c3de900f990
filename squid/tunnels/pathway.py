"""The pathway of a course's mesh as a reference for its colliders: which points lie in it, and how deep.

A point is in the pathway when a vertical ray from it crosses the inner surface an odd number of times (the
tube's cross-section is closed); its depth is trimesh's distance to the surface. Used by
tests/envs/squid/test_collision_boxes.py and benchmarks/wall_boxes.py to measure how far collision boxes
reach into the pathway the sensors see.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation


def depth_in_pathway(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """Return each point's depth inside the pathway (m), (N,); 0 for points in the wall or outside."""
    _, ray, _ = mesh.ray.intersects_location(points, np.tile([0.0, 0.0, 1.0], (len(points), 1)), multiple_hits=True)
    inside = np.bincount(ray, minlength=len(points)) % 2 == 1
    depth = np.zeros(len(points))
    if inside.any():
        depth[inside] = np.abs(trimesh.proximity.ProximityQuery(mesh).signed_distance(points[inside]))
    return depth


def box_points(centers: np.ndarray, quats: np.ndarray, halves: np.ndarray, per_box: int,
               rng: np.random.Generator) -> np.ndarray:
    """Return ``per_box`` points drawn uniformly inside each box (centers (B, 3), xyzw quats, half extents),
    as (B * per_box, 3), box by box."""
    u = rng.uniform(-1.0, 1.0, size=(len(centers), per_box, 3))
    rot = Rotation.from_quat(quats).as_matrix()
    return (centers[:, None] + np.einsum("bij,bkj->bki", rot, u * halves[:, None])).reshape(-1, 3)
