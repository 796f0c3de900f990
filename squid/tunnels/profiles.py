"""The four tunnel cross-sections (Table I), as closed 2D polygons of the pathway.

Every profile lives in the plane normal to the tunnel axis, with coordinates (u, v) in metres:
u is lateral (+u = left when looking along the course), v is up. The walking floor directly
below the axis is at v = 0 for every class except the gap, whose floor below the axis is the
trench bottom (the shelves' inner edges sit at v = 0). The polygon is the boundary of the hollow
pathway, counter-clockwise, and star-shaped about ``center`` so that neighbouring profiles can be
blended ray by ray in the transition passages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TUNNEL_CLASSES = ("triangle", "circle", "half_circle", "gap")

CIRCLE_SEGMENTS = 40  # polygon sides of a full circle: chord sagitta 0.3% of r, well under the 1% budget
ARC_SEGMENTS = 20  # polygon sides of the half-circle arc (same angular step as the circle)

# Triangle size: the paper's Table I/II parameter l is NOT read as the edge. Read literally (edge
# l in [0.30, 0.48] m), no Table II triangle admits the Go2's crouched envelope (0.31 x 0.22 m plus
# margin): an upright box of width w fits an equilateral triangle of edge a only if its height is
# <= (a - w) sqrt(3) / 2, i.e. a >= ~0.60 m, yet the paper reports triangle success in simulation and
# a real triangle of edge 0.60 m passed at "high" difficulty. We read l as the centroid-to-vertex
# distance (the circumradius), so edge = sqrt(3) l: low l 0.42-0.48 -> edge 0.73-0.83 m, medium
# 0.35-0.42 -> 0.61-0.73 m, high 0.30-0.35 -> 0.52-0.61 m (the real 0.60 m edge tops the high band).
# Set 1.0 (TriangleProfile(edge_per_l=...), CourseOptions.triangle_edge_per_l) for the literal reading.
TRIANGLE_EDGE_PER_L = math.sqrt(3.0)


def check_range(name: str, value: float, low: float, high: float, *, open_low: bool = False) -> float:
    """Return ``value`` as float, or raise ValueError naming it and the allowed range."""
    value = float(value)
    bad_low = value <= low if open_low else value < low
    if not math.isfinite(value) or bad_low or value > high:
        bracket = "(" if open_low else "["
        raise ValueError(f"{name}={value!r} is outside the allowed range {bracket}{low}, {high}]")
    return value


class Profile:
    """Shared interface of a cross-section: pathway polygon, star center, floor and ceiling."""

    tunnel_class: str = ""

    def polygon(self) -> np.ndarray:
        """Return the pathway boundary as a (K, 2) counter-clockwise array of (u, v) in metres."""
        raise NotImplementedError

    def center(self) -> np.ndarray:
        """Return the (u, v) point, in metres, about which the polygon is star-shaped."""
        raise NotImplementedError

    def params(self) -> dict:
        """Return the defining parameters (metres, degrees) as a JSON-ready dict."""
        raise NotImplementedError

    def radial(self, angles: np.ndarray) -> np.ndarray:
        """Return the distance (m) from ``center`` to the boundary along each angle (rad)."""
        return radial_distances(self.polygon(), self.center(), angles)

    def corner_angles(self) -> np.ndarray:
        """Return the angles (rad) of the polygon vertices seen from ``center``."""
        d = self.polygon() - self.center()
        return np.arctan2(d[:, 1], d[:, 0])


def radial_distances(polygon: np.ndarray, center: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Return the distance from ``center`` to the first polygon edge along each angle (rad)."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    e = b - a  # (K, 2)
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (N, 2)
    w = a - center  # (K, 2)
    # Solve center + t d = a + s e for every (ray, edge) pair by Cramer's rule.
    denom = d[:, None, 0] * (-e[None, :, 1]) - d[:, None, 1] * (-e[None, :, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * (-e[None, :, 1]) - w[None, :, 1] * (-e[None, :, 0])) / denom
        s = (d[:, None, 0] * w[None, :, 1] - d[:, None, 1] * w[None, :, 0]) / denom
    ok = (np.abs(denom) > 1e-12) & (s >= -1e-9) & (s <= 1 + 1e-9) & (t > 1e-9)
    t = np.where(ok, t, np.inf)
    dist = t.min(axis=1)
    if not np.all(np.isfinite(dist)):
        raise ValueError("profile polygon is not closed around its center")
    return dist


@dataclass(frozen=True)
class TriangleProfile(Profile):
    """Equilateral triangle of edge ``edge`` (m), rotated by ``rotation_deg`` about the tunnel axis.

    Give ``edge`` (m, what the geometry uses) or the paper's size ``l`` (m, Tables I/II); the other
    follows from ``edge = edge_per_l * l`` (default TRIANGLE_EDGE_PER_L = sqrt(3): l is the
    centroid-to-vertex distance; 1.0 reads l as the edge). At rotation 0 one edge is the flat floor
    and the apex points up; rotation is about the centroid, then the section is lifted so that the
    floor below the axis is at v = 0.
    """

    edge: float | None = None
    rotation_deg: float = 0.0
    l: float | None = None
    edge_per_l: float | None = None  # None: TRIANGLE_EDGE_PER_L, or edge / l when both are given
    tunnel_class = "triangle"

    def __post_init__(self):
        if self.edge is None and self.l is None:
            raise ValueError("TriangleProfile needs edge (m) or l (m, the paper's size); got neither")
        ratio = self.edge_per_l
        if ratio is None:
            both = self.edge is not None and self.l is not None
            ratio = float(self.edge) / check_range("l", self.l, 0.03, 5.0) if both else TRIANGLE_EDGE_PER_L
        object.__setattr__(self, "edge_per_l", check_range("edge_per_l", ratio, 0.5, 2.0))
        if self.edge is None:
            object.__setattr__(self, "edge", check_range("l", self.l, 0.03, 5.0) * self.edge_per_l)
        elif self.l is None:
            object.__setattr__(self, "l", float(self.edge) / self.edge_per_l)
        elif not math.isclose(self.edge, self.l * self.edge_per_l, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(f"edge={self.edge!r} and l={self.l!r} disagree with edge_per_l={self.edge_per_l!r}: "
                             "edge must be edge_per_l * l")
        check_range("edge", self.edge, 0.05, 5.0)
        check_range("rotation_deg", self.rotation_deg, -360.0, 720.0)

    def _raw(self) -> np.ndarray:
        circumradius = self.edge / math.sqrt(3.0)
        ang = np.deg2rad(90.0 + self.rotation_deg + np.array([0.0, 120.0, 240.0]))
        return circumradius * np.stack([np.cos(ang), np.sin(ang)], axis=1)

    def _lift(self) -> float:
        # Distance from centroid to the boundary straight down: the floor below the axis.
        return float(radial_distances(self._raw(), np.zeros(2), np.array([-math.pi / 2]))[0])

    def polygon(self) -> np.ndarray:
        """Return the three corners (3, 2) m, counter-clockwise."""
        return self._raw() + np.array([0.0, self._lift()])

    def center(self) -> np.ndarray:
        """Return the centroid (u, v) m."""
        return np.array([0.0, self._lift()])

    def params(self) -> dict:
        """Return the paper's size l (m), the edge (m) the geometry uses, and rotation (deg)."""
        return {"l": float(self.l), "edge": float(self.edge), "rotation_deg": float(self.rotation_deg)}


@dataclass(frozen=True)
class CircleProfile(Profile):
    """Full circle of radius ``radius`` (m), resting on the floor at v = 0."""

    radius: float
    tunnel_class = "circle"

    def __post_init__(self):
        check_range("radius", self.radius, 0.03, 5.0)

    def polygon(self) -> np.ndarray:
        """Return the circle as a regular polygon (CIRCLE_SEGMENTS, 2) m."""
        ang = np.linspace(-math.pi / 2, 1.5 * math.pi, CIRCLE_SEGMENTS, endpoint=False)
        return self.center() + self.radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)

    def center(self) -> np.ndarray:
        """Return the circle's center (u, v) m."""
        return np.array([0.0, self.radius])

    def params(self) -> dict:
        """Return the radius (m)."""
        return {"radius": float(self.radius)}


@dataclass(frozen=True)
class HalfCircleProfile(Profile):
    """Half-disk of radius ``radius`` (m): arc and flat chord, flipped by ``z_normal``.

    ``z_normal = +1``: the arc is a vault above a flat floor (chord at v = 0, open side of the arc
    down, onto the floor). ``z_normal = -1``: flipped, a curved trough floor under a flat ceiling
    (chord at v = r, open side of the arc up, onto the ceiling). The pathway is closed either way.
    """

    radius: float
    z_normal: int = 1
    tunnel_class = "half_circle"

    def __post_init__(self):
        check_range("radius", self.radius, 0.03, 5.0)
        if self.z_normal not in (-1, 1):
            raise ValueError(f"z_normal={self.z_normal!r} is not allowed; use -1 or +1")

    def polygon(self) -> np.ndarray:
        """Return the arc's points (ARC_SEGMENTS + 1, 2) m; the chord closes the polygon."""
        r = self.radius
        ang = np.linspace(0.0, math.pi, ARC_SEGMENTS + 1)
        arc = r * np.stack([np.cos(ang), np.sin(ang)], axis=1)  # from (r, 0) over the top to (-r, 0)
        if self.z_normal == 1:
            return arc  # the chord closes the polygon from (-r, 0) back to (r, 0)
        flipped = arc * np.array([-1.0, -1.0]) + np.array([0.0, r])  # from (-r, r) down to (r, r)
        return flipped

    def center(self) -> np.ndarray:
        """Return the point halfway between chord and arc apex (u, v) m."""
        return np.array([0.0, self.radius / 2.0])

    def params(self) -> dict:
        """Return the radius (m) and the Z-normal (+1 or -1)."""
        return {"radius": float(self.radius), "z_normal": int(self.z_normal)}


@dataclass(frozen=True)
class GapProfile(Profile):
    """Closed passage whose floor is two shelves inclined at ``shelf_angle_deg`` around a void.

    The void of width ``gap_width`` (m) is centred; each shelf is ``shelf_width`` (m) wide and
    slopes down towards the void (feet slide into it as phi grows). Below the void a trench floor
    ``trench_depth`` (m) under the shelves' inner edges keeps the world closed: a robot can fall
    in, but not out of the world. The ceiling is ``ceiling`` (m) above the inner edges.
    """

    gap_width: float
    shelf_angle_deg: float = 0.0
    shelf_width: float = 0.35
    trench_depth: float = 0.2
    ceiling: float = 0.45
    tunnel_class = "gap"

    def __post_init__(self):
        check_range("gap_width", self.gap_width, 0.0, 2.0, open_low=True)
        check_range("shelf_width", self.shelf_width, 0.05, 2.0)
        check_range("trench_depth", self.trench_depth, 0.0, 2.0, open_low=True)
        check_range("ceiling", self.ceiling, 0.1, 5.0)
        # Steeper shelves would push their outer edge through the ceiling: the pathway vanishes.
        limit = math.degrees(math.atan((self.ceiling - 0.1) / self.shelf_width))
        check_range("shelf_angle_deg", self.shelf_angle_deg, 0.0, round(limit, 3))

    def polygon(self) -> np.ndarray:
        """Return the eight corners (8, 2) m: trench, shelves, side walls, ceiling."""
        g2 = self.gap_width / 2.0
        w2 = g2 + self.shelf_width
        rise = self.shelf_width * math.tan(math.radians(self.shelf_angle_deg))
        h, t = self.ceiling, self.trench_depth
        return np.array(
            [
                [g2, -t], [g2, 0.0], [w2, rise], [w2, h],  # right: trench wall, shelf, side wall
                [-w2, h], [-w2, rise], [-g2, 0.0], [-g2, -t],  # ceiling, then left side mirrored
            ]
        )

    def center(self) -> np.ndarray:
        """Return the point (u, v) m halfway up the passage above the void."""
        # Above the void, so the trench is seen through it and the polygon is star-shaped.
        return np.array([0.0, self.ceiling / 2.0])

    def params(self) -> dict:
        """Return gap width, shelf width, trench depth, ceiling (m) and shelf angle (deg)."""
        return {
            "gap_width": float(self.gap_width),
            "shelf_angle_deg": float(self.shelf_angle_deg),
            "shelf_width": float(self.shelf_width),
            "trench_depth": float(self.trench_depth),
            "ceiling": float(self.ceiling),
        }


PROFILE_TYPES = {
    "triangle": TriangleProfile,
    "circle": CircleProfile,
    "half_circle": HalfCircleProfile,
    "gap": GapProfile,
}


def check_tunnel_class(tunnel_class: str) -> str:
    """Return ``tunnel_class`` if known, else raise ValueError listing the four classes."""
    if tunnel_class not in TUNNEL_CLASSES:
        raise ValueError(f"tunnel_class={tunnel_class!r} is unknown; allowed: {', '.join(TUNNEL_CLASSES)}")
    return tunnel_class


def make_profile(tunnel_class: str, **params) -> Profile:
    """Build the cross-section of ``tunnel_class`` from its parameters (metres, degrees)."""
    return PROFILE_TYPES[check_tunnel_class(tunnel_class)](**params)
