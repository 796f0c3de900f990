"""Collision boxes of the tunnel walls: the courses' convex wall panels as the boxes Newton collides with.

Flat rectangles are exact boxes already (``ConvexPiece.is_box``); every other wall panel (a quad on the pathway's
surface pushed out by the wall thickness) gets a box in its own frame behind the wall (``panel_boxes``), or, as
before 2026-12-17, a box fitted around its eight corners (``oriented_boxes``). ``tunnel.wall_boxes`` chooses;
docs/DESIGN.md "Collision geometry" says why the fit matters.
"""

from __future__ import annotations

import numpy as np


def oriented_boxes(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (centers (P, 3), quats xyzw (P, 4), half extents (P, 3)) of boxes fitted to point sets (P, V, 3).

    The axes are the principal directions of each set, so a thin wall panel (8 corners) maps to a box of the
    panel's thickness that covers it; boxes are Newton's cheapest static collider and add 100x faster than hulls.
    """
    mean = vertices.mean(axis=1, keepdims=True)
    _, _, vt = np.linalg.svd(vertices - mean)  # rows of vt: principal axes, largest spread first
    rot = np.transpose(vt, (0, 2, 1))  # columns = box axes
    rot[np.linalg.det(rot) < 0, :, 2] *= -1.0  # right-handed frames
    local = np.einsum("pvi,pij->pvj", vertices - mean, rot)
    lo, hi = local.min(axis=1), local.max(axis=1)
    centers = mean[:, 0] + np.einsum("pij,pj->pi", rot, 0.5 * (lo + hi))
    half = np.maximum(0.5 * (hi - lo), 1e-4)
    return centers, _quat_xyzw(rot), half


def panel_boxes(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (centers (P, 3), quats xyzw (P, 4), half extents (P, 3)) of boxes behind wall panels (P, 8, 3).

    A panel is its inner quad (the first four vertices, on the pathway's surface) and that quad pushed out by
    the wall thickness. The box takes the panel's own frame (outward normal, the quad edge that gives the
    tightest rectangle) and puts its inner face at the quad's outermost corner, so a twisted quad leaves a
    shallow dent in the wall rather than a lip in the pathway. A box fitted to all eight points
    (``oriented_boxes``) reached up to 7.7 cm into the pathway of twisting triangle passages (0.1 m walls;
    benchmarks/wall_boxes.py and tests/envs/squid/test_collision_boxes.py measure it against the ray-cast mesh).
    """
    inner, outer = vertices[:, :4], vertices[:, 4:]
    push = (outer - inner).mean(axis=1)
    thickness = np.linalg.norm(push, axis=1)
    n = push / thickness[:, None]
    best_area, rot, local = None, None, None
    for k in range(4):  # in-plane axes along one of the quad's edges: the tightest rectangle (a sliver
        e1 = inner[:, (k + 1) % 4] - inner[:, k]  # swept along a diagonal is tight only along its own edges)
        e1 = e1 - np.einsum("pi,pi->p", e1, n)[:, None] * n
        e1 /= np.maximum(np.linalg.norm(e1, axis=1, keepdims=True), 1e-12)
        r = np.stack([e1, np.cross(n, e1), n], axis=2)  # columns = box axes, right-handed
        loc = np.einsum("pvi,pij->pvj", inner, r)
        area = np.prod(loc[:, :, :2].max(axis=1) - loc[:, :, :2].min(axis=1), axis=1)
        if best_area is None:
            best_area, rot, local = area, r, loc
        else:
            better = area < best_area
            best_area = np.where(better, area, best_area)
            rot, local = np.where(better[:, None, None], r, rot), np.where(better[:, None, None], loc, local)
    # in the plane, from midway between the two lowest corners to midway between the two highest: a tapered
    # quad's covering rectangle overhangs its short edge, which at a convex corner (a gap shelf's edge) stands
    # up in the pathway; midway the box overhangs and falls short by half the taper each
    mid = np.sort(local, axis=1)
    lo, hi = np.empty((len(vertices), 3)), np.empty((len(vertices), 3))
    lo[:, :2], hi[:, :2] = 0.5 * (mid[:, 0, :2] + mid[:, 1, :2]), 0.5 * (mid[:, 2, :2] + mid[:, 3, :2])
    lo[:, 2] = local[:, :, 2].max(axis=1)  # inner face at the outermost inner corner
    hi[:, 2] = lo[:, 2] + thickness
    centers = np.einsum("pij,pj->pi", rot, 0.5 * (lo + hi))
    return centers, _quat_xyzw(rot), np.maximum(0.5 * (hi - lo), 1e-4)


def _quat_xyzw(rot: np.ndarray) -> np.ndarray:
    """Convert proper rotation matrices (P, 3, 3) to unit xyzw quaternions (P, 4) (Shepperd's method)."""
    m = rot
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    cand = np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    k = np.argmax(cand, axis=1)  # pivot on the largest component for numerical stability
    q = np.zeros((len(m), 4))
    for case in range(4):
        i = k == case
        if not i.any():
            continue
        r = m[i]
        if case == 0:
            w = np.sqrt(1.0 + tr[i]) * 2.0
            q[i] = np.stack([(r[:, 2, 1] - r[:, 1, 2]) / w, (r[:, 0, 2] - r[:, 2, 0]) / w,
                             (r[:, 1, 0] - r[:, 0, 1]) / w, 0.25 * w], axis=1)
        elif case == 1:
            x = np.sqrt(1.0 + r[:, 0, 0] - r[:, 1, 1] - r[:, 2, 2]) * 2.0
            q[i] = np.stack([0.25 * x, (r[:, 0, 1] + r[:, 1, 0]) / x, (r[:, 0, 2] + r[:, 2, 0]) / x,
                             (r[:, 2, 1] - r[:, 1, 2]) / x], axis=1)
        elif case == 2:
            y = np.sqrt(1.0 + r[:, 1, 1] - r[:, 0, 0] - r[:, 2, 2]) * 2.0
            q[i] = np.stack([(r[:, 0, 1] + r[:, 1, 0]) / y, 0.25 * y, (r[:, 1, 2] + r[:, 2, 1]) / y,
                             (r[:, 0, 2] - r[:, 2, 0]) / y], axis=1)
        else:
            z = np.sqrt(1.0 + r[:, 2, 2] - r[:, 0, 0] - r[:, 1, 1]) * 2.0
            q[i] = np.stack([(r[:, 0, 2] + r[:, 2, 0]) / z, (r[:, 1, 2] + r[:, 2, 1]) / z, 0.25 * z,
                             (r[:, 1, 0] - r[:, 0, 1]) / z], axis=1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


WALL_BOX_FITS = {"panel": panel_boxes, "all_corners": oriented_boxes}  # tunnel.wall_boxes


def course_boxes(course, origin, wall_boxes: str = "panel") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return one placed course's pieces as boxes (centers, xyzw quats, half extents): exact for flat
    rectangles, ``WALL_BOX_FITS[wall_boxes]`` (``tunnel.wall_boxes``) for the other wall panels."""
    fit = WALL_BOX_FITS[wall_boxes]
    offset = np.asarray(origin, dtype=float) - np.asarray(course.entry, dtype=float)
    centers, quats, halves, hulls = [], [], [], []
    for piece in course.pieces:
        if piece.is_box:
            centers.append(np.asarray(piece.center) + offset)
            quats.append(np.asarray(piece.quat_xyzw))
            halves.append(np.asarray(piece.half_extents))
        else:
            hulls.append(np.asarray(piece.vertices, dtype=float) + offset)
    by_size: dict[int, list] = {}
    for h in hulls:
        by_size.setdefault(len(h), []).append(h)
    for size, group in by_size.items():  # wall panels (8 corners) in their own frame; anything else fitted
        c, q, h = (fit if size == 8 else oriented_boxes)(np.stack(group))
        centers.extend(c), quats.extend(q), halves.extend(h)
    return np.asarray(centers).reshape(-1, 3), np.asarray(quats).reshape(-1, 4), np.asarray(halves).reshape(-1, 3)
