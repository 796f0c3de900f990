"""Gap tunnel class: a closed passage whose floor is two inclined shelves either side of a void.

Table I: g_d = g_0 + 0.2 d and phi_d = phi_0 + 10 deg d, with g_0 = 0.10 m and phi_0 = 0 the easy edge of
Table II's low band (d = 0) and d_max = 1.5 where g reaches the high band's hard edge 0.40 m.
Deviation: the shelf angle rises 10 deg per unit d instead of Table I's 5, because with 5 deg the angle would
only reach 7.5 deg when the width reaches Table II's 0.40 m (the high band asks 10-15 deg).
Beyond Table II, for training only (``tunnel.max_difficulty`` up to ``d_beyond`` = 2.0): the width keeps Table
I's slope up to 0.50 m, the paper's real testbed, and the shelf angle stays at the high band's 15 deg (the real
gap's shelves are level; steeper ones are not what the testbed asks). Evaluation bands keep Table II's ranges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..profiles import Profile, check_range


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
    # g_0 (m), phi_0 (deg): bottom of the low band; +0.2 m and +10 deg per unit d (Table I says 5 deg: see above)
    table_i = {"gap_width": (0.10, 0.20), "shelf_angle_deg": (0.0, 10.0)}
    table_ii = {
        "low": {"gap_width": (0.10, 0.20), "shelf_angle_deg": (0.0, 5.0)},
        "medium": {"gap_width": (0.20, 0.35), "shelf_angle_deg": (5.0, 10.0)},
        "high": {"gap_width": (0.35, 0.40), "shelf_angle_deg": (10.0, 15.0)},
    }
    body_floor = 0.0  # the robot walks on the shelves; a body down in the trench is a fall, not a way through
    d_beyond = 2.0  # training past Table II up to a 0.50 m gap (the module docstring)
    constant_params = ("shelf_width", "trench_depth", "ceiling")

    @classmethod
    def table_i_values(cls, difficulty: float) -> dict:
        """Table I's values at ``difficulty``; past ``d_max`` the shelf angle stays at the high band's hard edge."""
        values = super().table_i_values(difficulty)
        if difficulty > cls.d_max():
            values["shelf_angle_deg"] = min(values["shelf_angle_deg"], cls.table_ii["high"]["shelf_angle_deg"][1])
        return values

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
