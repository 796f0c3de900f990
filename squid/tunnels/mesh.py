"""Sweep of cross-section rings into the tunnel's inner surface, normals pointing into the pathway.

Newton treats a mesh as solid behind its faces; with the opposite winding a tube would eject the
robot, so every face here is wound counter-clockwise as seen from inside the pathway.
"""

from __future__ import annotations

import numpy as np
import trimesh


def ring_vertices(centerline_points, lateral, up, uv: np.ndarray) -> np.ndarray:
    """Map per-ring cross-section points uv (M, K, 2) m to world rings (M, K, 3) m."""
    return (
        centerline_points[:, None, :]
        + uv[..., 0:1] * lateral[:, None, :]
        + uv[..., 1:2] * up[:, None, :]
    )


def tube_faces(rings: np.ndarray) -> np.ndarray:
    """Return (2 (M-1) K, 3) faces joining consecutive closed rings (M, K, 3), wound inwards.

    Each quad is split along the diagonal that lies nearer the pathway, so the two triangles are
    exactly the pathway-side faces of the convex hull of the quad and its outward offset
    (pieces.py builds that hull): the convex pieces then reproduce the mesh without a gap.
    """
    m, k = rings.shape[:2]
    j, i = np.meshgrid(np.arange(m - 1), np.arange(k), indexing="ij")
    a, b = j * k + i, j * k + (i + 1) % k  # ring j, edge from vertex i to i + 1
    a2, b2 = a + k, b + k  # the same edge on ring j + 1
    flat = rings.reshape(-1, 3)
    # Inward normal of the quad a -> a2 -> b2 -> b from its diagonals.
    normal = np.cross(flat[b2] - flat[a], flat[b] - flat[a2])
    ridge_a2b = np.einsum("...k,...k", 0.5 * (flat[a2] + flat[b]) - 0.5 * (flat[a] + flat[b2]), normal) >= 0
    first = np.where(ridge_a2b[..., None], np.stack([a, a2, b], -1), np.stack([a, a2, b2], -1))
    second = np.where(ridge_a2b[..., None], np.stack([b, a2, b2], -1), np.stack([a, b2, b], -1))
    return np.stack([first, second], axis=2).reshape(-1, 3)


def build_mesh(rings: np.ndarray) -> trimesh.Trimesh:
    """Build the inner-surface mesh (m) of a tube through rings (M, K, 3), open at both ends."""
    return trimesh.Trimesh(vertices=rings.reshape(-1, 3), faces=tube_faces(rings), process=False)


def build_apron(point: np.ndarray, tangent: np.ndarray, length: float, half_width: float) -> trimesh.Trimesh:
    """Build a level floor rectangle (m) that continues a course past its exit: ``length`` along the horizontal
    part of ``tangent`` from ``point`` (the exit's floor on the centerline), ``half_width`` to either side,
    normal up (+z, the side the sensors cast from)."""
    t = np.array([tangent[0], tangent[1], 0.0], dtype=float)
    t /= np.linalg.norm(t)
    n = np.array([-t[1], t[0], 0.0])
    p = np.asarray(point, dtype=float)
    v = np.stack([p - half_width * n, p + length * t - half_width * n, p + length * t + half_width * n,
                  p + half_width * n])
    return trimesh.Trimesh(vertices=v, faces=[[0, 1, 2], [0, 2, 3]], process=False)
