"""Triangle tunnel class: an equilateral cross-section of the paper's size l, rotated about the tunnel axis.

Table I: l_d = l_0 - 0.1 d, with l_0 = 0.48 m the easy edge of Table II's low band (d = 0) and d_max = 1.8
where l reaches the high band's hard edge 0.30 m. The rotation is drawn per block, uniformly up to the
Table II limit of the band the block's l falls in (90 / 180 / 360 deg).

Size: the paper's Table I/II parameter l is NOT read as the edge. Read literally (edge l in [0.30, 0.48] m),
no Table II triangle admits the Go2's crouched envelope (0.31 x 0.22 m plus margin): an upright box of width w
fits an equilateral triangle of edge a only if its height is <= (a - w) sqrt(3) / 2, i.e. a >= ~0.60 m, yet the
paper reports triangle success in simulation and a real triangle of edge 0.60 m passed at "high" difficulty.
We read l as the centroid-to-vertex distance (the circumradius), so edge = sqrt(3) l: low l 0.42-0.48 -> edge
0.73-0.83 m, medium 0.35-0.42 -> 0.61-0.73 m, high 0.30-0.35 -> 0.52-0.61 m (the real 0.60 m edge tops the high
band). Set 1.0 (TriangleProfile(edge_per_l=...), CourseOptions.triangle_edge_per_l) for the literal reading.
Sampling and labels work in l, the geometry in the edge, and every triangle block records both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..profiles import BANDS, Profile, check_range, radial_distances

TRIANGLE_EDGE_PER_L = math.sqrt(3.0)  # edge per unit of the paper's l (the module docstring says why)
REPORT_ROTATION_STEP_DEG = 15.0  # envelope report: band corners every 15 deg (the triangle repeats every 120 deg)
ARTICULATED_ROTATIONS_DEG = (0.0, 30.0, 60.0, 90.0)  # articulated report: rotations sampled within a band's range


def check_edge_per_l(edge_per_l: float) -> float:
    """Return the triangle's edge / l ratio as float, or raise ValueError naming it and the range."""
    return check_range("triangle_edge_per_l", edge_per_l, 0.5, 2.0)


def triangle_edge(l: float, edge_per_l: float = TRIANGLE_EDGE_PER_L) -> float:
    """Return the triangle edge (m) for the paper's size ``l`` (m): edge_per_l * l."""
    return float(l) * check_edge_per_l(edge_per_l)


def rotation_limit_deg(l: float) -> float:
    """Return the upper bound (deg) of the rotation for the Table II band the size ``l`` (m) falls in."""
    bands = TriangleProfile.table_ii
    for band in BANDS[:-1]:  # the easiest band whose l range reaches down to l
        if l >= bands[band]["l"][0]:
            return bands[band]["rotation_deg"][1]
    return bands[BANDS[-1]]["rotation_deg"][1]


def _edge_per_l(options) -> float:
    return check_edge_per_l(TRIANGLE_EDGE_PER_L if options is None else options.triangle_edge_per_l)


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
    table_i = {"l": (0.48, -0.10)}  # l_0 (m): top of the low band; -0.1 m of l per unit d
    # l is the paper's size (edge = TRIANGLE_EDGE_PER_L * l, i.e. edges 0.73-0.83 / 0.61-0.73 / 0.52-0.61 m)
    table_ii = {
        "low": {"l": (0.42, 0.48), "rotation_deg": (0.0, 90.0)},
        "medium": {"l": (0.35, 0.42), "rotation_deg": (0.0, 180.0)},
        "high": {"l": (0.30, 0.35), "rotation_deg": (0.0, 360.0)},
    }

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

    @classmethod
    def from_params(cls, params: dict, options=None) -> "TriangleProfile":
        """Build the triangle; one given by ``l`` gets the edge ``options.triangle_edge_per_l * l``."""
        params = dict(params)
        if "l" in params and "edge_per_l" not in params:
            params["edge_per_l"] = _edge_per_l(options)
        return cls(**params)

    @classmethod
    def at_difficulty(cls, difficulty: float, rng: np.random.Generator, options=None) -> "TriangleProfile":
        """Return Table I's l at ``difficulty`` with a rotation drawn up to its band's Table II limit."""
        l = cls.table_i_values(difficulty)["l"]
        return cls.from_params({"l": l, "rotation_deg": float(rng.uniform(0.0, rotation_limit_deg(l)))}, options)

    def approach(self) -> "TriangleProfile":
        """Return the difficulty-0 triangle (l_0) with this one's rotation and size reading."""
        return TriangleProfile(l=self.table_i["l"][0], edge_per_l=self.edge_per_l, rotation_deg=self.rotation_deg)

    @classmethod
    def section_params(cls, params: dict) -> dict:
        """Return edge and rotation: a triangle is rebuilt from its edge (metres), not from l."""
        return {k: v for k, v in params.items() if k != "l"}

    @classmethod
    def corner_axes(cls, band: str) -> dict:
        """Return l at the band's two edges x rotations every 15 deg of the band's range (at most 120 deg)."""
        (l_lo, l_hi), (r_lo, r_hi) = cls.table_ii[band]["l"], cls.table_ii[band]["rotation_deg"]
        return {"l": [l_lo, l_hi],
                "rotation_deg": list(np.arange(r_lo, min(r_hi, 120.0) + 1e-9, REPORT_ROTATION_STEP_DEG))}

    @classmethod
    def report_extras(cls, profiles: list) -> dict:
        """Return the edge range (m) the band's l range becomes."""
        edges = [p.edge for p in profiles]
        return {"edge_min": float(min(edges)), "edge_max": float(max(edges))}

    @classmethod
    def report_note(cls, row: dict) -> str:
        """Return the band's edge range, printed after its row."""
        return f"   (edge {row['edge_min']:.3f}..{row['edge_max']:.3f} m)"

    @classmethod
    def articulated_samples(cls, band: str, count: int, options=None) -> list:
        """Return ``count`` values of l across the band x the rotations 0/30/60/90 deg within the band's range."""
        top = cls.table_ii[band]["rotation_deg"][1]
        sizes = np.linspace(*cls.table_ii[band]["l"], count)
        return [cls.from_params({"l": l, "rotation_deg": r}, options) for l in sizes for r in ARTICULATED_ROTATIONS_DEG
                if r <= top]

    @classmethod
    def articulated_study(cls, margin: float, options=None) -> tuple[list, list, dict]:
        """Bisect the smallest passable edge at rotation 0 and at every rotation 0..105 deg (step 15)."""
        from ..articulated import articulated_passability, smallest_passable

        rotations = np.arange(0, 120, 15)
        flat = smallest_passable(lambda a: [TriangleProfile(edge=a)], 0.30, 0.90, margin)
        every = smallest_passable(lambda a: [TriangleProfile(edge=a, rotation_deg=r) for r in rotations], 0.30, 0.90,
                                  margin)
        worst = min(rotations, key=lambda r: articulated_passability(TriangleProfile(edge=every, rotation_deg=r),
                                                                     margin).clearance)
        line = (f"smallest passable triangle edge {flat:.3f} m at rotation 0 (flat floor), {every:.3f} m at every "
                f"rotation 0..105 deg step 15 (l = edge / {_edge_per_l(options):.4f})")
        sections = [("triangle, rotation 0", TriangleProfile(edge=flat)),
                    ("triangle, tightest rotation", TriangleProfile(edge=every, rotation_deg=float(worst)))]
        return [line], sections, {"triangle_edge_flat": flat, "triangle_edge_all": every}
