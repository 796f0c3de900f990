"""Half-circle tunnel class: a half-disk of radius r, its arc a vault over a flat floor or, flipped, a trough.

Table I: r_d = r_0 - 0.07 d, with r_0 = 0.42 m the easy edge of Table II's low band (d = 0) and d_max = 0.17 / 0.07
= 2.428571 where r reaches the high band's hard edge 0.25 m; the Z-normal is +1 or -1 with equal probability
per block, both in training and in band courses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..profiles import Profile, check_range

ARC_SEGMENTS = 20  # polygon sides of the half-circle arc (the circle's angular step)
FIGURE_Z_NORMAL = {"low": 1, "medium": -1, "high": 1}  # the cross-section figure shows both flips


def flip(rng: np.random.Generator) -> int:
    """Draw a Z-normal, -1 or +1 with equal probability (Table I: normal in {-1, +1})."""
    return int(rng.choice([-1, 1]))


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
    table_i = {"radius": (0.42, -0.07)}  # r_0 (m): top of the low band; -0.07 m per unit d
    table_ii = {
        "low": {"radius": (0.40, 0.42)},
        "medium": {"radius": (0.35, 0.40)},
        "high": {"radius": (0.25, 0.32)},
    }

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

    @classmethod
    def at_difficulty(cls, difficulty: float, rng: np.random.Generator, options=None) -> "HalfCircleProfile":
        """Return Table I's radius at ``difficulty`` with a random Z-normal."""
        return cls.from_params({**cls.table_i_values(difficulty), "z_normal": flip(rng)}, options)

    @classmethod
    def band_block(cls, values: dict, rng: np.random.Generator, options=None) -> "HalfCircleProfile":
        """Return a band block of the drawn radius with a random Z-normal."""
        return cls.from_params({**values, "z_normal": flip(rng)}, options)

    @classmethod
    def corner_axes(cls, band: str) -> dict:
        """Return the band's two radii x both flips."""
        return {**super().corner_axes(band), "z_normal": [1, -1]}

    @classmethod
    def band_middle(cls, band: str, options=None) -> "HalfCircleProfile":
        """Return the band's middle radius, flipped on the medium band so that the figure shows both."""
        low, high = cls.table_ii[band]["radius"]
        return cls.from_params({"radius": 0.5 * (low + high), "z_normal": FIGURE_Z_NORMAL[band]}, options)

    @classmethod
    def articulated_samples(cls, band: str, count: int, options=None) -> list:
        """Return ``count`` radii across the band x both flips."""
        radii = np.linspace(*cls.table_ii[band]["radius"], count)
        return [cls.from_params({"radius": r, "z_normal": z}, options) for r in radii for z in (1, -1)]

    @classmethod
    def articulated_study(cls, margin: float, options=None) -> tuple[list, list, dict]:
        """Bisect the smallest passable radius in [0.10, 0.45] m as a vault (+1) and as a trough (-1)."""
        from ..articulated import smallest_passable

        half = {z: smallest_passable(lambda r: [HalfCircleProfile(r, z)], 0.10, 0.45, margin) for z in (1, -1)}
        line = (f"smallest passable half-circle radius {half[1]:.3f} m (z_normal +1, vault), {half[-1]:.3f} m "
                "(-1, trough)")
        sections = [("half-circle vault", HalfCircleProfile(half[1], 1)),
                    ("half-circle trough", HalfCircleProfile(half[-1], -1))]
        return [line], sections, {"half_circle_radius": half}
