"""Each class's own Table I / II rows against the formulas the four-way if-chains used (e63ceeb), and the registry.

The references are typed in again here from the pre-registry difficulty.py, random draws included, so the per-class
modules must give the same numbers bit for bit (==, not approx) on a grid of difficulties and band draws.
"""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from squid.tunnels import DIFFICULTY_MAX, TABLE_II, TUNNEL_CLASSES, Profile, register, unregister
from squid.tunnels.difficulty import (approach_profile, band_of, difficulty_of, profile_from_difficulty,
                                      sample_band_profiles)
from squid.tunnels.registry import check_tunnel_class

OLD_D_MAX = {"triangle": round((0.48 - 0.30) / 0.10, 6), "circle": round((0.24 - 0.12) / 0.05, 6),
             "half_circle": round((0.42 - 0.25) / 0.07, 6), "gap": round((0.40 - 0.10) / 0.20, 6)}
OLD_MAIN = {"triangle": "l", "circle": "radius", "half_circle": "radius", "gap": "gap_width"}


def _old_rotation_limit(l):
    return 90.0 if l >= 0.42 else (180.0 if l >= 0.35 else 360.0)


def _old_profile_params(cls, d, rng, edge_per_l=math.sqrt(3)):
    """The pre-registry profile_from_difficulty, as parameter dicts (same draws from ``rng``)."""
    if cls == "triangle":
        l = 0.48 - 0.10 * d
        return {"l": l, "edge": l * edge_per_l, "rotation_deg": float(rng.uniform(0.0, _old_rotation_limit(l)))}
    if cls == "circle":
        return {"radius": 0.24 - 0.05 * d}
    if cls == "half_circle":
        return {"radius": 0.42 - 0.07 * d, "z_normal": int(rng.choice([-1, 1]))}
    return {"gap_width": 0.10 + 0.20 * d, "shelf_angle_deg": 0.0 + 10.0 * d, "shelf_width": 0.35, "trench_depth": 0.2,
            "ceiling": 0.45}


def _old_difficulty(cls, p):
    if cls == "triangle":
        d = (0.48 - p["l"]) / 0.10
    elif cls == "circle":
        d = (0.24 - p["radius"]) / 0.05
    elif cls == "half_circle":
        d = (0.42 - p["radius"]) / 0.07
    else:
        d = (p["gap_width"] - 0.10) / 0.20
    return float(min(max(d, 0.0), OLD_D_MAX[cls]))


def test_classes_and_d_max_are_the_old_ones():
    assert TUNNEL_CLASSES == ("triangle", "circle", "half_circle", "gap")
    assert dict(DIFFICULTY_MAX) == OLD_D_MAX
    assert {c: TABLE_II[c]["high"][OLD_MAIN[c]] for c in TUNNEL_CLASSES} == {
        "triangle": (0.30, 0.35), "circle": (0.12, 0.18), "half_circle": (0.25, 0.32), "gap": (0.35, 0.40)}


@pytest.mark.parametrize("cls", ("triangle", "circle", "half_circle", "gap"))
@pytest.mark.parametrize("edge_per_l", (math.sqrt(3), 1.0))
def test_table_i_mapping_matches_the_old_formulas_on_a_grid(cls, edge_per_l):
    from squid.tunnels import CourseOptions

    options = CourseOptions(triangle_edge_per_l=edge_per_l)
    for k, d in enumerate(np.linspace(0.0, OLD_D_MAX[cls], 37)):
        new_rng, old_rng = np.random.default_rng([k, 7]), np.random.default_rng([k, 7])
        profile = profile_from_difficulty(cls, float(d), new_rng, options)
        old = _old_profile_params(cls, float(d), old_rng, edge_per_l)
        assert profile.params() == old, (cls, d)
        assert new_rng.bit_generator.state == old_rng.bit_generator.state  # the same number of draws
        assert difficulty_of(profile) == _old_difficulty(cls, old)
        assert math.copysign(1.0, difficulty_of(profile)) == 1.0  # no -0.0 label at d = 0
        easy = approach_profile(profile).params()
        assert difficulty_of(approach_profile(profile)) == 0.0
        assert {k: v for k, v in easy.items() if k not in ("l", "edge", "radius", "gap_width", "shelf_angle_deg")} == \
            {k: v for k, v in old.items() if k not in ("l", "edge", "radius", "gap_width", "shelf_angle_deg")}
        value = old[OLD_MAIN[cls]]  # the old band_of: the hardest band whose main-parameter range holds it
        expected = next((b for b in ("high", "medium", "low") if TABLE_II[cls][b][OLD_MAIN[cls]][0] - 1e-9 <= value
                         <= TABLE_II[cls][b][OLD_MAIN[cls]][1] + 1e-9), "low" if d == 0 else "high")
        assert band_of(cls, float(d)) == expected


@pytest.mark.parametrize("cls", ("triangle", "circle", "half_circle", "gap"))
@pytest.mark.parametrize("band", ("low", "medium", "high"))
def test_band_sampling_matches_the_old_draws(cls, band):
    for seed in range(4):
        new_rng, rng = np.random.default_rng(seed), np.random.default_rng(seed)
        got = [p.params() for p in sample_band_profiles(cls, band, 5, new_rng)]
        # the old algorithm: one uniform draw per parameter for all blocks, sorted towards harder (l and radius
        # down, gap width and shelf angle up, rotation as drawn), then a flip per half-circle block
        ranges = TABLE_II[cls][band]
        values = {name: rng.uniform(lo, hi, size=5) for name, (lo, hi) in ranges.items()}
        for name in ranges:
            if name != "rotation_deg":
                values[name] = np.sort(values[name])[::-1] if name in ("l", "radius") else np.sort(values[name])
        for k in range(5):
            params = {name: float(values[name][k]) for name in ranges}
            if cls == "half_circle":
                params["z_normal"] = int(rng.choice([-1, 1]))
            if cls == "triangle":
                params["edge"] = params["l"] * math.sqrt(3)
            assert {name: got[k][name] for name in params} == params


def test_unknown_class_lists_the_registered_ones():
    with pytest.raises(ValueError, match=r"'square'.*allowed: triangle, circle, half_circle, gap"):
        check_tunnel_class("square")


@dataclass(frozen=True)
class _Slab(Profile):
    """A flat slab of height ``height`` (m) and width 1 m: the smallest class the registry accepts."""

    height: float
    tunnel_class = "slab"
    table_i = {"height": (0.5, -0.1)}
    table_ii = {"low": {"height": (0.45, 0.5)}, "medium": {"height": (0.35, 0.45)}, "high": {"height": (0.3, 0.35)}}

    def polygon(self):
        return np.array([[0.5, 0.0], [0.5, self.height], [-0.5, self.height], [-0.5, 0.0]])

    def center(self):
        return np.array([0.0, self.height / 2])

    def params(self):
        return {"height": float(self.height)}


def test_registry_views_follow_a_registered_class_and_refuse_bad_ones():
    register(_Slab)
    try:
        assert TUNNEL_CLASSES == ("triangle", "circle", "half_circle", "gap", "slab")
        assert TUNNEL_CLASSES.index("slab") == 4 and len(TUNNEL_CLASSES) == 5
        assert DIFFICULTY_MAX["slab"] == 2.0 and TABLE_II["slab"]["high"] == {"height": (0.3, 0.35)}
        assert register(_Slab) is _Slab  # registering the same type again is a no-op
        other = type("OtherSlab", (_Slab,), {"__doc__": "another slab"})
        with pytest.raises(ValueError, match="already registered"):
            register(dataclass(frozen=True)(other))
    finally:
        unregister("slab")
    assert TUNNEL_CLASSES == ("triangle", "circle", "half_circle", "gap")
    no_band = dataclass(frozen=True)(type("NoBand", (_Slab,), {"tunnel_class": "no_band", "table_ii": {"low": {}}}))
    with pytest.raises(ValueError, match="table_ii rows for the bands low, medium, high"):
        register(no_band)
    bad_name = dataclass(frozen=True)(type("BadName", (_Slab,), {"tunnel_class": "../slab"}))
    with pytest.raises(ValueError, match="must be an identifier"):
        register(bad_name)
    assert "no_band" not in TUNNEL_CLASSES and "../slab" not in TUNNEL_CLASSES
