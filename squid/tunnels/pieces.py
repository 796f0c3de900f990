"""Convex wall panels behind the inner surface, for simulators that convexify every shape.

One panel per quad of the swept surface (or per run of coplanar quads): the hull of the quad and
its copy pushed ``thickness`` metres out of the pathway. A convexified tube would fill its own hole; these panels keep the
tunnel hollow. Where a run of quads is a flat rectangle the panel is an oriented box (cheapest in
physics), given as center, quaternion (x, y, z, w) and half extents, all in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

WALL_THICKNESS = 0.05  # m: thicker than a foot's penetration per step, thin enough to stay cheap


@dataclass
class ConvexPiece:
    """A convex wall panel: hull vertices (V, 3) m, and its oriented box where it is one."""

    vertices: np.ndarray
    center: np.ndarray | None = None
    quat_xyzw: np.ndarray | None = None
    half_extents: np.ndarray | None = None

    @property
    def is_box(self) -> bool:
        """Return whether the panel is an oriented box."""
        return self.half_extents is not None

    def translated(self, offset: np.ndarray) -> "ConvexPiece":
        """Return a copy moved by ``offset`` (3,) m."""
        offset = np.asarray(offset, dtype=float)
        center = None if self.center is None else self.center + offset
        return ConvexPiece(self.vertices + offset, center, self.quat_xyzw, self.half_extents)

    def to_trimesh(self):
        """Return the panel as a convex trimesh."""
        import trimesh

        return trimesh.convex.convex_hull(self.vertices)


def _box_piece(a, b, a2, outward, thickness) -> ConvexPiece:
    """Return the box behind the rectangle with corners a, b (one ring) and a2 (next ring)."""
    e1, e2 = b - a, a2 - a
    n1, n2 = np.linalg.norm(e1), np.linalg.norm(e2)
    axes = np.stack([e1 / n1, e2 / n2, outward], axis=1)
    if np.linalg.det(axes) < 0:
        axes[:, 0] *= -1.0  # keep a right-handed frame; the box is symmetric in e1
    center = a + 0.5 * e1 + 0.5 * e2 + 0.5 * thickness * outward
    inner = np.stack([a, b, a2 + e1, a2])
    vertices = np.concatenate([inner, inner + thickness * outward])
    quat = Rotation.from_matrix(axes).as_quat()  # scalar last: (x, y, z, w)
    return ConvexPiece(vertices, center, quat, np.array([0.5 * n1, 0.5 * n2, 0.5 * thickness]))


def _quad_geometry(rings):
    """Return quad corners a, b, a2, b2 (M-1, K, 3) and unit outward normals (M-1, K, 3)."""
    a, a2 = rings[:-1], rings[1:]
    b, b2 = np.roll(a, -1, axis=1), np.roll(a2, -1, axis=1)
    inward = np.cross(b2 - a, b - a2)
    outward = -inward / np.maximum(np.linalg.norm(inward, axis=-1, keepdims=True), 1e-15)
    return a, b, a2, b2, outward


def quad_skew(rings: np.ndarray) -> np.ndarray:
    """Return how far (m) each quad of the tube through rings (M, K, 3) is from a parallelogram, (M - 1, K):
    the difference of its two sweep edges, ``|(b2 - b) - (a2 - a)|``. Out of the quad's plane it is the twist,
    in the plane the taper; a box behind the quad misses it, or overhangs its edges, by about this much."""
    a, b, a2, b2, _ = _quad_geometry(rings)
    return np.linalg.norm((b2 - b) - (a2 - a), axis=-1)


def build_pieces(rings: np.ndarray, thickness: float = WALL_THICKNESS, tol: float = 1e-7) -> list[ConvexPiece]:
    """Build convex wall panels (m) behind the tube through rings (M, K, 3).

    Neighbouring quads in one plane (collinear polygon edges between the same two rings) merge
    into one panel, a box where the run is a rectangle, so a straight triangle block costs three
    boxes instead of one per ring ray.
    """
    a, b, a2, b2, outward = _quad_geometry(rings)
    sweep = a2 - a
    edge = b - a
    rect = (np.linalg.norm((b2 - a2) - edge, axis=-1) < tol) & (
        np.abs(np.einsum("...k,...k", edge, sweep)) < tol * np.maximum(np.linalg.norm(edge, axis=-1), 1e-9)
    )
    lift = np.einsum("...k,...k", sweep, np.cross(edge, b2 - a))  # zero when the quad is flat
    scale = np.linalg.norm(edge, axis=-1) * np.linalg.norm(b2 - a, axis=-1)
    flat = np.abs(lift) < tol * np.maximum(scale, 1e-12)
    pieces: list[ConvexPiece] = []
    k = rings.shape[1]
    for j in range(rings.shape[0] - 1):
        # Start runs where the plane changes, so a run never wraps round the ring.
        start = _run_start(outward[j], flat[j])
        order = [(start + q) % k for q in range(k)]
        q = 0
        while q < k:
            last = q
            while (last + 1 < k and flat[j, order[q]] and flat[j, order[last + 1]]
                   and np.dot(outward[j, order[q]], outward[j, order[last + 1]]) > 1.0 - 1e-9):
                last += 1
            run = order[q:last + 1]
            first, end = run[0], run[-1]
            if rect[j, run].all() and np.allclose(sweep[j, run], sweep[j, first], atol=tol):
                pieces.append(_box_piece(a[j, first], b[j, end], a2[j, first], outward[j, first], thickness))
            else:
                quad = np.stack([a[j, first], b[j, end], b2[j, end], a2[j, first]])
                pieces.append(ConvexPiece(np.concatenate([quad, quad + thickness * outward[j, first]])))
            q = last + 1
    return pieces


def _run_start(outward_ring: np.ndarray, flat_ring: np.ndarray) -> int:
    previous = np.roll(outward_ring, 1, axis=0)
    changes = np.flatnonzero((np.einsum("ik,ik->i", outward_ring, previous) < 1.0 - 1e-9) | ~flat_ring)
    return int(changes[0]) if len(changes) else 0


def pieces_summary(pieces: list[ConvexPiece]) -> dict:
    """Return counts of boxes and general convex panels."""
    boxes = sum(p.is_box for p in pieces)
    return {"pieces": len(pieces), "boxes": boxes, "convex_panels": len(pieces) - boxes}
