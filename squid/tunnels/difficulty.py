"""Difficulty scale (Table I) and evaluation bands (Table II), with seeded sampling, for any registered class.

Each tunnel class owns its rows (``Profile.table_i``, ``Profile.table_ii`` in ``squid/tunnels/classes/``); this
module holds what is common. Table I gives the slope of each parameter in the difficulty d but neither the
offsets (l_0, r_0, g_0, phi_0) nor the range of d. We pin d = 0 to the easiest edge of Table II's low band
and stop each class at the d where its main parameter reaches the hardest edge of the high band
(``Profile.d_max``), so training difficulty spans low..high exactly with Table I's slopes (docs/TUNNELS.md).
The classes' deviations from the paper are documented in their modules (the gap's shelf angle, the
triangle's l read as the centroid-to-vertex distance).
"""

from __future__ import annotations

import math

import numpy as np

from .options import CourseOptions
from .profiles import BANDS, Profile, check_range
from .registry import DIFFICULTY_MAX, MAIN_PARAMETER, TABLE_II, profile_type  # noqa: F401  (re-exported)


def check_band(band: str) -> str:
    """Return ``band`` if it is a Table II band, else raise ValueError listing them."""
    if band not in BANDS:
        raise ValueError(f"band={band!r} is unknown; allowed: {', '.join(BANDS)}")
    return band


def check_difficulty(tunnel_class: str, difficulty: float) -> float:
    """Return ``difficulty`` as float, or raise ValueError naming it and the class's range (up to its training
    maximum: ``d_max``, or ``d_beyond`` for a class that defines sections past Table II)."""
    d_top = profile_type(tunnel_class).d_train_max()
    return check_range(f"difficulty (tunnel_class={tunnel_class!r})", difficulty, 0.0, d_top)


def profile_from_difficulty(tunnel_class: str, difficulty: float, rng: np.random.Generator,
                            options: CourseOptions | None = None) -> Profile:
    """Map a difficulty to a cross-section by the class's Table I row; its free parameters come from ``rng``.

    ``options`` (default ``CourseOptions()``) carries the classes' readings (the triangle's edge per l).
    """
    d = check_difficulty(tunnel_class, difficulty)
    return profile_type(tunnel_class).at_difficulty(d, rng, options)


def approach_profile(first: Profile) -> Profile:
    """Return the class's easiest cross-section (difficulty 0) with ``first``'s rotation or flip.

    Evaluation courses (every block in one Table II band) start with it, so a trial begins the way a
    training course and a real robot do: standing at the mouth of an easy section, then walking into the
    band's first block, instead of being spawned inside a section its standing pose may not fit.
    """
    return first.approach()


def difficulty_of(profile: Profile) -> float:
    """Return the Table I difficulty of a cross-section, from its main parameter, clipped to [0, d_max]."""
    name = profile.main_parameter()
    value_0, slope = profile.table_i[name]
    d = (profile.params()[name] - value_0) / slope
    return float(min(max(0.0, d), profile.d_max()))  # max(0.0, .) first: d = -0.0 reads 0.0


def sample_band_profiles(tunnel_class: str, band: str, count: int, rng: np.random.Generator,
                         options: CourseOptions | None = None) -> list[Profile]:
    """Draw ``count`` cross-sections uniformly inside Table II's band, ordered by rising difficulty.

    ``options`` (default ``CourseOptions()``) carries the classes' readings (the triangle's edge per l).
    """
    cls = profile_type(tunnel_class)
    ranges = cls.table_ii[check_band(band)]
    values = {name: rng.uniform(lo, hi, size=count) for name, (lo, hi) in ranges.items()}
    # Sort every parameter with a Table I slope towards "harder" so the chain's difficulty rises block by block;
    # the others (the triangle's rotation) stay as drawn.
    for name in ranges:
        if name not in cls.table_i:
            continue
        harder_is_smaller = cls.table_i[name][1] < 0
        values[name] = np.sort(values[name])[::-1] if harder_is_smaller else np.sort(values[name])
    return [cls.band_block({name: float(values[name][k]) for name in ranges}, rng, options) for k in range(count)]


def band_of(tunnel_class: str, difficulty: float) -> str:
    """Return the Table II band whose main-parameter range holds the Table I value at ``difficulty``."""
    profile = profile_from_difficulty(tunnel_class, difficulty, np.random.default_rng(0))
    name = profile.main_parameter()
    value = profile.params()[name]
    for band in reversed(BANDS):  # the hardest band that holds it, where bands overlap
        lo, hi = profile.table_ii[band][name]
        if lo - 1e-9 <= value <= hi + 1e-9:
            return band
    return "low" if math.isclose(difficulty, 0.0) else "high"
