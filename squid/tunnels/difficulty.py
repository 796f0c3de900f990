"""Difficulty scale (Table I) and evaluation bands (Table II), with seeded sampling.

Table I gives the slope of each parameter in the difficulty d but neither the offsets
(l_0, r_0, g_0, phi_0) nor the range of d. We pin d = 0 to the easiest edge of Table II's low band
and stop each class at the d where its main parameter reaches the hardest edge of the high band,
so training difficulty spans low..high exactly with Table I's slopes (see docs/TUNNELS.md).
One deviation: the gap's shelf angle uses 10 deg per unit d instead of 5, because with 5 deg the
angle would only reach 7.5 deg when the width reaches Table II's 0.40 m (high band asks 10-15 deg).
A second: the triangle's l (Tables I, II) is the centroid-to-vertex distance, so the edge is
TRIANGLE_EDGE_PER_L * l = sqrt(3) l (profiles.py says why); sampling and labels work in l, the
geometry in the edge, and every triangle block records both.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .profiles import (
    CircleProfile,
    GapProfile,
    HalfCircleProfile,
    TRIANGLE_EDGE_PER_L,
    Profile,
    TriangleProfile,
    check_range,
    check_tunnel_class,
    make_profile,
)

BANDS = ("low", "medium", "high")

TRIANGLE_L_0 = 0.48  # l_0 (m): top of the triangle low band (l, not the edge: edge = TRIANGLE_EDGE_PER_L * l)
TRIANGLE_L_SLOPE = 0.10  # m of l per unit d (Table I)
CIRCLE_RADIUS_0 = 0.24  # r_0 (m): top of the circle low band
CIRCLE_RADIUS_SLOPE = 0.05  # m per unit d (Table I)
HALF_CIRCLE_RADIUS_0 = 0.42  # r_0 (m): top of the half-circle low band
HALF_CIRCLE_RADIUS_SLOPE = 0.07  # m per unit d (Table I)
GAP_WIDTH_0 = 0.10  # g_0 (m): bottom of the gap low band
GAP_WIDTH_SLOPE = 0.20  # m per unit d (Table I)
SHELF_ANGLE_0 = 0.0  # phi_0 (deg): bottom of the gap low band
SHELF_ANGLE_SLOPE = 10.0  # deg per unit d (Table I says 5; see module docstring)

# Largest training difficulty per class: where the main parameter meets the high band's hard edge.
DIFFICULTY_MAX = {
    "triangle": round((TRIANGLE_L_0 - 0.30) / TRIANGLE_L_SLOPE, 6),  # 1.8
    "circle": round((CIRCLE_RADIUS_0 - 0.12) / CIRCLE_RADIUS_SLOPE, 6),  # 2.4
    "half_circle": round((HALF_CIRCLE_RADIUS_0 - 0.25) / HALF_CIRCLE_RADIUS_SLOPE, 6),  # 2.428571
    "gap": round((0.40 - GAP_WIDTH_0) / GAP_WIDTH_SLOPE, 6),  # 1.5
}

# Table II: per class and band, the range of each parameter (metres, degrees). Triangle: l, the
# paper's size (edge = TRIANGLE_EDGE_PER_L * l, i.e. edges 0.73-0.83 / 0.61-0.73 / 0.52-0.61 m).
TABLE_II = {
    "triangle": {
        "low": {"l": (0.42, 0.48), "rotation_deg": (0.0, 90.0)},
        "medium": {"l": (0.35, 0.42), "rotation_deg": (0.0, 180.0)},
        "high": {"l": (0.30, 0.35), "rotation_deg": (0.0, 360.0)},
    },
    "circle": {
        "low": {"radius": (0.22, 0.24)},
        "medium": {"radius": (0.16, 0.22)},
        "high": {"radius": (0.12, 0.18)},
    },
    "half_circle": {
        "low": {"radius": (0.40, 0.42)},
        "medium": {"radius": (0.35, 0.40)},
        "high": {"radius": (0.25, 0.32)},
    },
    "gap": {
        "low": {"gap_width": (0.10, 0.20), "shelf_angle_deg": (0.0, 5.0)},
        "medium": {"gap_width": (0.20, 0.35), "shelf_angle_deg": (5.0, 10.0)},
        "high": {"gap_width": (0.35, 0.40), "shelf_angle_deg": (10.0, 15.0)},
    },
}

# The parameter that sets a block's difficulty label (sorting band samples, inverting Table I).
MAIN_PARAMETER = {"triangle": "l", "circle": "radius", "half_circle": "radius", "gap": "gap_width"}


def check_band(band: str) -> str:
    """Return ``band`` if it is a Table II band, else raise ValueError listing them."""
    if band not in BANDS:
        raise ValueError(f"band={band!r} is unknown; allowed: {', '.join(BANDS)}")
    return band


def check_difficulty(tunnel_class: str, difficulty: float) -> float:
    """Return ``difficulty`` as float, or raise ValueError naming it and the class's range."""
    d_max = DIFFICULTY_MAX[check_tunnel_class(tunnel_class)]
    return check_range(f"difficulty (tunnel_class={tunnel_class!r})", difficulty, 0.0, d_max)


def check_edge_per_l(edge_per_l: float) -> float:
    """Return the triangle's edge / l ratio as float, or raise ValueError naming it and the range."""
    return check_range("triangle_edge_per_l", edge_per_l, 0.5, 2.0)


def triangle_edge(l: float, edge_per_l: float = TRIANGLE_EDGE_PER_L) -> float:
    """Return the triangle edge (m) for the paper's size ``l`` (m): edge_per_l * l."""
    return float(l) * check_edge_per_l(edge_per_l)


def rotation_limit_deg(l: float) -> float:
    """Return the upper bound (deg) of the triangle's rotation for the band the size ``l`` falls in."""
    if l >= 0.42:
        return 90.0
    if l >= 0.35:
        return 180.0
    return 360.0


def profile_from_difficulty(
    tunnel_class: str, difficulty: float, rng: np.random.Generator, edge_per_l: float = TRIANGLE_EDGE_PER_L
) -> Profile:
    """Map a difficulty to a cross-section by Table I; draw rotation or flip from ``rng``.

    ``edge_per_l`` (triangle only) turns Table I's l into the edge: sqrt(3) by default, 1.0 literal.
    """
    d = check_difficulty(tunnel_class, difficulty)
    if tunnel_class == "triangle":
        l = TRIANGLE_L_0 - TRIANGLE_L_SLOPE * d
        return TriangleProfile(l=l, edge_per_l=check_edge_per_l(edge_per_l),
                               rotation_deg=float(rng.uniform(0.0, rotation_limit_deg(l))))
    if tunnel_class == "circle":
        return CircleProfile(radius=CIRCLE_RADIUS_0 - CIRCLE_RADIUS_SLOPE * d)
    if tunnel_class == "half_circle":
        return HalfCircleProfile(radius=HALF_CIRCLE_RADIUS_0 - HALF_CIRCLE_RADIUS_SLOPE * d, z_normal=_flip(rng))
    return GapProfile(gap_width=GAP_WIDTH_0 + GAP_WIDTH_SLOPE * d, shelf_angle_deg=SHELF_ANGLE_0 + SHELF_ANGLE_SLOPE * d)


def approach_profile(first: Profile) -> Profile:
    """Return the class's easiest cross-section (difficulty 0) with ``first``'s rotation or flip.

    Evaluation courses (every block in one Table II band) start with it, so a trial begins the way a
    training course and a real robot do: standing at the mouth of an easy section, then walking into the
    band's first block, instead of being spawned inside a section its standing pose may not fit.
    """
    if first.tunnel_class == "triangle":
        return TriangleProfile(l=TRIANGLE_L_0, edge_per_l=first.edge_per_l, rotation_deg=first.rotation_deg)
    if first.tunnel_class == "circle":
        return replace(first, radius=CIRCLE_RADIUS_0)
    if first.tunnel_class == "half_circle":
        return replace(first, radius=HALF_CIRCLE_RADIUS_0)
    return replace(first, gap_width=GAP_WIDTH_0, shelf_angle_deg=SHELF_ANGLE_0)


def difficulty_of(profile: Profile) -> float:
    """Return the Table I difficulty of a cross-section, from its main parameter."""
    p = profile.params()
    if profile.tunnel_class == "triangle":
        d = (TRIANGLE_L_0 - p["l"]) / TRIANGLE_L_SLOPE
    elif profile.tunnel_class == "circle":
        d = (CIRCLE_RADIUS_0 - p["radius"]) / CIRCLE_RADIUS_SLOPE
    elif profile.tunnel_class == "half_circle":
        d = (HALF_CIRCLE_RADIUS_0 - p["radius"]) / HALF_CIRCLE_RADIUS_SLOPE
    else:
        d = (p["gap_width"] - GAP_WIDTH_0) / GAP_WIDTH_SLOPE
    return float(min(max(d, 0.0), DIFFICULTY_MAX[profile.tunnel_class]))


def sample_band_profiles(
    tunnel_class: str, band: str, count: int, rng: np.random.Generator, edge_per_l: float = TRIANGLE_EDGE_PER_L
) -> list[Profile]:
    """Draw ``count`` cross-sections uniformly inside Table II's band, ordered by rising difficulty.

    ``edge_per_l`` (triangle only) turns Table II's l into the edge: sqrt(3) by default, 1.0 literal.
    """
    ranges = TABLE_II[check_tunnel_class(tunnel_class)][check_band(band)]
    values = {name: rng.uniform(lo, hi, size=count) for name, (lo, hi) in ranges.items()}
    # Sort every banded parameter towards "harder" so the chain's difficulty rises block by block.
    for name in ranges:
        if name == "rotation_deg":
            continue
        harder_is_smaller = name in ("l", "radius")
        values[name] = np.sort(values[name])[::-1] if harder_is_smaller else np.sort(values[name])
    profiles = []
    for k in range(count):
        params = {name: float(values[name][k]) for name in ranges}
        if tunnel_class == "half_circle":
            params["z_normal"] = _flip(rng)
        if tunnel_class == "triangle":
            params["edge_per_l"] = check_edge_per_l(edge_per_l)
        profiles.append(make_profile(tunnel_class, **params))
    return profiles


def band_of(tunnel_class: str, difficulty: float) -> str:
    """Return the Table II band whose main-parameter range holds the Table I value at ``difficulty``."""
    profile = profile_from_difficulty(tunnel_class, difficulty, np.random.default_rng(0))
    value = profile.params()[MAIN_PARAMETER[tunnel_class]]
    for band in reversed(BANDS):  # the hardest band that holds it, where bands overlap
        lo, hi = TABLE_II[tunnel_class][band][MAIN_PARAMETER[tunnel_class]]
        if lo - 1e-9 <= value <= hi + 1e-9:
            return band
    return "low" if math.isclose(difficulty, 0.0) else "high"


def _flip(rng: np.random.Generator) -> int:
    # Z-normal flips are random per block (Table I: normal in {-1, +1}).
    return int(rng.choice([-1, 1]))
