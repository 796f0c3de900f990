"""A tunnel class's cross-section (``Profile``) and what the class owns: its rows of Tables I and II and its hooks.

Every profile lives in the plane normal to the tunnel axis, with coordinates (u, v) in metres:
u is lateral (+u = left when looking along the course), v is up. The walking floor directly
below the axis is at v = 0 (a class may put something below it, as the gap's trench; its shelves'
inner edges sit at v = 0). The polygon is the boundary of the hollow pathway, counter-clockwise,
and star-shaped about ``center`` so that neighbouring profiles can be blended ray by ray in the
transition passages.

A tunnel class is one ``Profile`` subclass (a frozen dataclass in ``squid/tunnels/classes/``) listed
in ``registry.py``. Besides its geometry it carries, as class attributes, its Table I row
(``table_i``: difficulty -> parameters) and its Table II rows (``table_ii``: band -> parameter
ranges), and it may override the hooks below, whose defaults fit a class whose every parameter is
set by Table I or Table II. The generic algorithms (difficulty.py, course.py, report.py,
passability.py, articulated.py) call only these; none of them switches on a class name.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import ClassVar

import numpy as np

BANDS = ("low", "medium", "high")  # Table II's difficulty bands, easiest first


def check_range(name: str, value: float, low: float, high: float, *, open_low: bool = False) -> float:
    """Return ``value`` as float, or raise ValueError naming it and the allowed range."""
    value = float(value)
    bad_low = value <= low if open_low else value < low
    if not math.isfinite(value) or bad_low or value > high:
        bracket = "(" if open_low else "["
        raise ValueError(f"{name}={value!r} is outside the allowed range {bracket}{low}, {high}]")
    return value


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


class Profile:
    """A cross-section of one tunnel class (polygon, star center, parameters), and the class's tables and hooks."""

    tunnel_class: ClassVar[str] = ""  # the class's name: registry key, course label, task suffix (squid_<name>)
    # Table I: parameter -> (value at difficulty 0, change per unit of difficulty). The first entry is the main
    # parameter: it labels a block's difficulty and bounds the class's training range (``d_max``).
    table_i: ClassVar[dict[str, tuple[float, float]]] = {}
    # Table II: band ("low", "medium", "high") -> parameter -> (low, high) range (metres, degrees).
    table_ii: ClassVar[dict[str, dict[str, tuple[float, float]]]] = {}
    # Lowest v (m) a robot body may occupy, None: anywhere in the pathway (the gap: 0, a body in the trench fell).
    body_floor: ClassVar[float | None] = None
    # Parameters every block shares (the gap's shelf, trench and ceiling sizes): left out of figure titles.
    constant_params: ClassVar[tuple[str, ...]] = ()

    # --- geometry ------------------------------------------------------------------------------------------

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

    # --- Table I: difficulty -> cross-section ---------------------------------------------------------------

    @classmethod
    def main_parameter(cls) -> str:
        """Return the parameter that labels a block's difficulty: the first of ``table_i``."""
        return next(iter(cls.table_i))

    @classmethod
    def d_max(cls) -> float:
        """Return the largest training difficulty: where the main parameter meets the high band's hard edge."""
        name = cls.main_parameter()
        value_0, slope = cls.table_i[name]
        low, high = cls.table_ii["high"][name]
        return round(((low if slope < 0 else high) - value_0) / slope, 6)

    # Training beyond Table II: the largest difficulty a curriculum may be given (``tunnel.max_difficulty``) when a
    # class defines its sections past ``d_max`` (the gap, towards the paper's 0.50 m real testbed); None: d_max.
    d_beyond: ClassVar[float | None] = None

    @classmethod
    def d_train_max(cls) -> float:
        """Return the largest difficulty a training curriculum may reach: ``d_beyond``, else ``d_max``."""
        return float(cls.d_beyond) if cls.d_beyond is not None else cls.d_max()

    @classmethod
    def table_i_values(cls, difficulty: float) -> dict:
        """Return every Table I parameter at ``difficulty``: value_0 + slope * d."""
        return {name: value_0 + slope * difficulty for name, (value_0, slope) in cls.table_i.items()}

    @classmethod
    def from_params(cls, params: dict, options=None) -> "Profile":
        """Build the cross-section from its parameters; a class may read its own fields of ``options``.

        ``options`` is a ``CourseOptions`` (None: the defaults); the triangle reads ``triangle_edge_per_l``.
        """
        return cls(**params)

    @classmethod
    def at_difficulty(cls, difficulty: float, rng: np.random.Generator, options=None) -> "Profile":
        """Map a (checked) difficulty to a cross-section by Table I; a class draws its free parameters from ``rng``."""
        return cls.from_params(cls.table_i_values(difficulty), options)

    def approach(self) -> "Profile":
        """Return the class's easiest cross-section (difficulty 0), keeping this one's other parameters."""
        return replace(self, **{name: value_0 for name, (value_0, _) in self.table_i.items()})

    # --- Table II: band samples -----------------------------------------------------------------------------

    @classmethod
    def band_block(cls, values: dict, rng: np.random.Generator, options=None) -> "Profile":
        """Return a band block from its Table II values; a class draws its free parameters (flips) from ``rng``."""
        return cls.from_params(values, options)

    @classmethod
    def band_hardest(cls, band: str, options=None) -> "Profile":
        """Return the band's hardest corner: Table I parameters at their hard edge, others at their low edge."""
        params = {}
        for name, (low, high) in cls.table_ii[band].items():
            params[name] = high if name in cls.table_i and cls.table_i[name][1] > 0 else low
        return cls.from_params(params, options)

    # --- passability ----------------------------------------------------------------------------------------

    @classmethod
    def section_params(cls, params: dict) -> dict:
        """Return, of a block's recorded parameters, those that rebuild its section once rounded (default: all)."""
        return dict(params)

    # --- report hooks (squid/tunnels/report.py, articulated_report.py) --------------------------------------

    @classmethod
    def corner_axes(cls, band: str) -> dict:
        """Return parameter -> values whose product is the band's corners for the envelope report."""
        return {name: [low, high] for name, (low, high) in cls.table_ii[band].items()}

    @classmethod
    def band_middle(cls, band: str, options=None) -> "Profile":
        """Return the cross-section at the middle of a band (the cross-section figure's panel)."""
        return cls.from_params({name: 0.5 * (low + high) for name, (low, high) in cls.table_ii[band].items()}, options)

    @classmethod
    def report_extras(cls, profiles: list) -> dict:
        """Return extra columns of the class's report row over a band's corner ``profiles`` (none by default)."""
        return {}

    @classmethod
    def report_note(cls, row: dict) -> str:
        """Return the text printed after the class's report row (the triangle: its edge range)."""
        return ""

    @classmethod
    def articulated_samples(cls, band: str, count: int, options=None) -> list:
        """Return ``count`` sections across a band for the articulated report (every parameter rising together)."""
        ranges = {name: np.linspace(low, high, count) for name, (low, high) in cls.table_ii[band].items()}
        names = list(ranges)
        return [cls.from_params(dict(zip(names, values)), options) for values in zip(*ranges.values())]

    @classmethod
    def articulated_study(cls, margin: float, options=None) -> tuple[list, list, dict]:
        """Return the articulated report's (printed lines, figure sections (title, profile), results) for the class.

        By default no search: the figure shows the high band's hardest corner. Classes with a size to bisect
        (circle, triangle, half-circle) override it with their smallest passable sections.
        """
        return [], [(f"{cls.tunnel_class}, high band's hardest", cls.band_hardest("high", options))], {}
