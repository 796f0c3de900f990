"""Articulated passability: can a Go2 posture (hips adducted, legs folded) stand in a cross-section?

Static only (no gait, no dynamics): a posture (postures.py) is the Go2's URDF collision model placed by forward
kinematics; its silhouette is its shapes projected onto the cross-section. A posture PASSES a section if the
silhouette (feet excepted) lies inside the usable pathway eroded by ``margin``, the foot spheres do not
penetrate it, and at least three feet touch its boundary (gap <= ``FOOT_CONTACT_TOL``), so that the robot can
stand.

Every tunnel class's usable pathway is convex (triangle, circle, half-circle; the gap clipped to its
``body_floor``, above the shelves' inner edges, v >= 0, as passability.py does: no body in the trench), so a
set lies inside the eroded pathway iff its convex hull does: each posture is stored as the hull of its body
silhouette in the base frame, and for a (roll, lateral offset) the feasible base heights are an interval from
linear inequalities, solved exactly; the base is put at the lowest (feet on the floor). A new class must keep
its usable pathway convex for this check to hold.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .passability import DEFAULT_MARGIN
from .postures import Posture, PostureLibrary, posture_library
from .profiles import Profile
from .registry import profile_type

FOOT_CONTACT_TOL = 0.015  # m, foot sphere to boundary for a foot to count as standing
MIN_FEET_IN_CONTACT = 3
SEARCH_BASE_ROLLS = (0.0, -0.1, 0.1, -0.2, 0.2, -0.3, 0.3)  # rad, base roll about the tunnel axis
SEARCH_LATERALS = 13  # lateral offsets sampled across the pathway (plus 0)


def usable_pathway(profile: Profile) -> np.ndarray:
    """Return the convex pathway the silhouette must stay in: the polygon clipped to v >= the class's body floor.

    The clip drops the polygon's vertices below ``profile.body_floor``: a class that sets one (the gap) has its
    vertices on that line.
    """
    poly = profile.polygon()
    if profile.body_floor is not None:  # the gap: no body in the trench, above the shelves' inner edges
        poly = poly[poly[:, 1] >= profile.body_floor]
    return poly


def _half_planes(poly: np.ndarray):
    """Return inward unit normals (E, 2) and offsets (E,) of a CCW convex polygon: inside n.x - c >= 0."""
    edge = np.roll(poly, -1, 0) - poly
    keep = np.linalg.norm(edge, axis=1) > 1e-12
    normal = np.stack([-edge[keep, 1], edge[keep, 0]], 1) / np.linalg.norm(edge[keep], axis=1)[:, None]
    return normal, np.einsum("ec,ec->e", normal, poly[keep])


def boundary_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Return the distance (m) from each point (..., 2) to the closed polygon's boundary segments."""
    a, b = poly, np.roll(poly, -1, 0)
    ab = b - a
    ap = points[..., None, :] - a
    t = np.clip(np.einsum("...ec,ec->...e", ap, ab) / np.maximum(np.einsum("ec,ec->e", ab, ab), 1e-18), 0, 1)
    return np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(-1)


@dataclass
class ArticulatedPassability:
    """Verdict for one section: the best posture found (None if none passes), its clearance and feet."""

    passable: bool
    posture: Posture | None
    clearance: float  # m, body silhouette to the usable pathway's boundary (>= margin when passable)
    feet_in_contact: int
    evaluated: int  # (posture, roll, lateral) configurations tried


def articulated_passability(profile: Profile, margin: float = DEFAULT_MARGIN,
                            library: PostureLibrary | None = None,
                            base_rolls: tuple = SEARCH_BASE_ROLLS) -> ArticulatedPassability:
    """Search the posture grid x base roll x lateral offset for a standing posture that fits ``profile``.

    For each configuration the base height is the lowest that keeps every foot sphere inside the
    pathway and the body ``margin`` inside (exact, half-plane inequalities); it passes if no other
    inequality is violated at that height and >= 3 feet touch the real boundary. Of the passing ones
    the one with the largest body clearance is returned.
    """
    lib = library or posture_library()
    usable, real = usable_pathway(profile), profile.polygon()
    normal, offset = _half_planes(usable)
    lo, hi = usable[:, 0].min() + 0.1, usable[:, 0].max() - 0.1
    laterals = np.unique(np.r_[0.0, np.linspace(lo, hi, SEARCH_LATERALS)]) if lo < hi else np.array([0.0])
    up = normal[:, 1] > 1e-9  # floor-like edges bound the base height from below
    best, evaluated = None, 0
    for roll in base_rolls:
        c, s = math.cos(roll), math.sin(roll)
        rot = np.array([[c, -s], [s, c]])  # roll about +x turns (y, z) by +roll
        pts = np.concatenate([lib.hulls, lib.feet], 1) @ rot.T  # (P, K + 4, 2)
        need = np.r_[np.full(lib.hulls.shape[1], margin), np.full(4, lib.foot_radius)]
        # slack(h) = n.(R p) - c - need + n_u lat + n_v h >= 0 for every point and edge; the point
        # terms do not depend on (lat, h), so only each edge's worst point matters: (P, E) minima.
        point = np.einsum("pkc,ec->pke", pts, normal) - offset - need[:, None]
        body_min, all_min = point[:, : lib.hulls.shape[1]].min(1), point.min(1)
        shift = laterals[:, None] * normal[:, 0]  # (L, E)
        h = (-(all_min[:, None, up] + shift[None, :, up]) / normal[up, 1]).max(-1)  # (P, L) lowest height
        lift = h[..., None] * normal[:, 1]
        ok = (all_min[:, None] + shift + lift).min(-1) >= -1e-9
        evaluated += ok.size
        if not ok.any():
            continue
        p_i, l_i = np.nonzero(ok)
        feet = pts[p_i, -4:] + np.stack([laterals[l_i], h[p_i, l_i]], 1)[:, None]
        touching = (boundary_distance(feet, real) - lib.foot_radius <= FOOT_CONTACT_TOL).sum(1)
        stand = touching >= MIN_FEET_IN_CONTACT
        if not stand.any():
            continue
        clear = (body_min[p_i] + shift[l_i] + lift[p_i, l_i]).min(-1) + margin
        j = int(np.argmax(np.where(stand, clear, -np.inf)))
        if best is None or clear[j] > best[0] + 1e-9:
            p = lib.postures[p_i[j]]
            best = (float(clear[j]), Posture(p.front, p.rear, roll, float(h[p_i[j], l_i[j]]), float(laterals[l_i[j]])),
                    int(touching[j]))
    if best is None:
        return ArticulatedPassability(False, None, -math.inf, 0, evaluated)
    return ArticulatedPassability(True, best[1], best[0], best[2], evaluated)



# block parameters of course.params that are not cross-section parameters
_BLOCK_KEYS = ("block", "tunnel_class", "difficulty", "band", "slope_deg", "turn_after_deg", "s_start", "s_end")


@functools.lru_cache(maxsize=4096)
def _section_passes(tunnel_class: str, params: tuple, margin: float) -> bool:
    return bool(articulated_passability(profile_type(tunnel_class)(**dict(params)), margin=margin).passable)


def course_passable(course, margin: float = DEFAULT_MARGIN) -> bool:
    """Return whether every block's cross-section of a course admits a static Go2 posture (see the module doc).

    Slopes, bends, lead-ins and the blending passages are not checked. A passage blends its neighbours ray by ray,
    so it is never wider than the wider one, but it may be narrower than both; measured on the evaluation courses
    (``benchmarks/passage_passability.py``, triangle / circle / half-circle, seeds 0-1), no lead-in or passage ring
    fails the posture search where the course's blocks pass. A block is rebuilt from its class's ``section_params`` rounded to 0.1 mm (a
    triangle by its ``edge`` in metres, not by ``l``).
    """
    for block in course.params:
        params = profile_type(block["tunnel_class"]).section_params(
            {k: v for k, v in block.items() if k not in _BLOCK_KEYS})
        key = tuple(sorted((k, round(float(v), 4)) for k, v in params.items()))
        if not _section_passes(block["tunnel_class"], key, float(margin)):
            return False
    return True



def smallest_passable(make, lo: float, hi: float, margin: float = DEFAULT_MARGIN, tol: float = 0.002) -> float:
    """Return the smallest size in [lo, hi] (m) whose sections ``make(size)`` all pass, by bisection.

    Assumes passability grows with size (checked at ``hi``); returns NaN if ``hi`` does not pass.
    """
    def ok(size):
        return all(articulated_passability(p, margin).passable for p in make(size))

    if not ok(hi):
        return math.nan
    if ok(lo):
        return lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi
