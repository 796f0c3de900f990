"""Circle tunnel class: a full circle of radius r resting on the floor.

Table I: r_d = r_0 - 0.05 d, with r_0 = 0.24 m the easy edge of Table II's low band (d = 0) and d_max = 2.4
where r reaches the high band's hard edge 0.12 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..profiles import Profile, check_range

CIRCLE_SEGMENTS = 40  # polygon sides of a full circle: chord sagitta 0.3% of r, well under the 1% budget


@dataclass(frozen=True)
class CircleProfile(Profile):
    """Full circle of radius ``radius`` (m), resting on the floor at v = 0."""

    radius: float
    tunnel_class = "circle"
    table_i = {"radius": (0.24, -0.05)}  # r_0 (m): top of the low band; -0.05 m per unit d
    table_ii = {
        "low": {"radius": (0.22, 0.24)},
        "medium": {"radius": (0.16, 0.22)},
        "high": {"radius": (0.12, 0.18)},
    }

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

    @classmethod
    def articulated_study(cls, margin: float, options=None) -> tuple[list, list, dict]:
        """Bisect the smallest passable radius in [0.05, 0.30] m."""
        from ..articulated import smallest_passable

        radius = smallest_passable(lambda r: [CircleProfile(r)], 0.05, 0.30, margin)
        return ([f"smallest passable circle radius {radius:.3f} m"], [("circle", CircleProfile(radius))],
                {"circle_radius": radius})
