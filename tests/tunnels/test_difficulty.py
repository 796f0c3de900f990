"""Table I mapping, Table II bands and bad input."""

import math

import numpy as np
import pytest

from squid.tunnels import (
    TRIANGLE_EDGE_PER_L,
    TUNNEL_CLASSES,
    CircleProfile,
    CourseOptions,
    GapProfile,
    TriangleProfile,
    make_course,
)
from squid.tunnels.difficulty import DIFFICULTY_MAX

# Table II of the paper, typed in again here so the test does not read the code's copy. The
# triangle's l is the paper's size; the geometry's edge is sqrt(3) l (docs/TUNNELS.md, deviation 6).
PAPER_TABLE_II = {
    "triangle": {"low": {"l": (0.42, 0.48), "rotation_deg": (0, 90)},
                 "medium": {"l": (0.35, 0.42), "rotation_deg": (0, 180)},
                 "high": {"l": (0.30, 0.35), "rotation_deg": (0, 360)}},
    "circle": {"low": {"radius": (0.22, 0.24)}, "medium": {"radius": (0.16, 0.22)}, "high": {"radius": (0.12, 0.18)}},
    "half_circle": {"low": {"radius": (0.40, 0.42)}, "medium": {"radius": (0.35, 0.40)},
                    "high": {"radius": (0.25, 0.32)}},
    "gap": {"low": {"gap_width": (0.10, 0.20), "shelf_angle_deg": (0, 5)},
            "medium": {"gap_width": (0.20, 0.35), "shelf_angle_deg": (5, 10)},
            "high": {"gap_width": (0.35, 0.40), "shelf_angle_deg": (10, 15)}},
}


def test_tunnel_classes_are_the_papers_four():
    assert TUNNEL_CLASSES == ("triangle", "circle", "half_circle", "gap")


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
@pytest.mark.parametrize("band", ("low", "medium", "high"))
def test_band_samples_inside_table_ii(cls, band):
    for seed in range(5):
        course = make_course(cls, band=band, seed=seed, num_blocks=4)
        for block in course.params:
            for name, (lo, hi) in PAPER_TABLE_II[cls][band].items():
                assert lo <= block[name] <= hi, (cls, band, name, block[name])


@pytest.mark.parametrize(
    "cls,d,name,value",
    [("triangle", 1.0, "l", 0.48 - 0.1), ("circle", 1.0, "radius", 0.24 - 0.05),
     ("half_circle", 1.0, "radius", 0.42 - 0.07), ("gap", 1.0, "gap_width", 0.10 + 0.2)],
)
def test_table_i_slopes(cls, d, name, value):
    course = make_course(cls, difficulty=d, num_blocks=1, seed=0)
    block = course.params[0]
    # One block spans [0, d]: its parameter follows Table I at its own difficulty.
    slope = {"l": -0.1, "radius": -0.05 if cls == "circle" else -0.07, "gap_width": 0.2}[name]
    assert block[name] == pytest.approx(value - slope * (d - block["difficulty"]), abs=1e-9)


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_training_range_spans_low_to_high(cls):
    name = {"triangle": "l", "circle": "radius", "half_circle": "radius", "gap": "gap_width"}[cls]
    easiest = make_course(cls, difficulty=0.0, num_blocks=1).params[0][name]
    low, high = PAPER_TABLE_II[cls]["low"][name], PAPER_TABLE_II[cls]["high"][name]
    hardest_value = min(high) if name != "gap_width" else max(high)
    easiest_value = max(low) if name != "gap_width" else min(low)
    assert easiest == pytest.approx(easiest_value)
    # The formula at d_max reaches the hardest edge of the high band.
    slope = {"triangle": -0.1, "circle": -0.05, "half_circle": -0.07, "gap": 0.2}[cls]
    assert easiest + slope * DIFFICULTY_MAX[cls] == pytest.approx(hardest_value)


@pytest.mark.parametrize("band", ("low", "medium", "high"))
@pytest.mark.parametrize("edge_per_l", (None, 1.0))
def test_triangle_edge_is_sqrt3_l_unless_read_literally(band, edge_per_l):
    options = None if edge_per_l is None else CourseOptions(triangle_edge_per_l=edge_per_l)
    ratio = math.sqrt(3) if edge_per_l is None else edge_per_l
    assert TRIANGLE_EDGE_PER_L == pytest.approx(math.sqrt(3))
    for course in (make_course("triangle", band=band, seed=1, options=options),
                   make_course("triangle", difficulty=1.8, seed=1, options=options)):
        for block in course.params:
            assert block["edge"] == pytest.approx(ratio * block["l"], rel=1e-12)
            assert course.profiles[block["block"]].edge == pytest.approx(block["edge"])
    # The difficulty label follows l (Table I), not the edge, whichever reading is chosen.
    block = make_course("triangle", difficulty=1.0, num_blocks=1, seed=0, options=options).params[0]
    assert block["l"] == pytest.approx(0.48 - 0.1 * block["difficulty"])


def test_triangle_profile_l_and_edge():
    assert TriangleProfile(l=0.4).edge == pytest.approx(0.4 * math.sqrt(3))
    assert TriangleProfile(edge=0.6).l == pytest.approx(0.6 / math.sqrt(3))
    assert TriangleProfile(l=0.4, edge_per_l=1.0).edge == pytest.approx(0.4)
    p = TriangleProfile(l=0.4, edge_per_l=1.0, rotation_deg=20.0)
    assert TriangleProfile(**p.params()) == p  # params() round-trips, whatever the reading
    with pytest.raises(ValueError, match=r"disagree"):
        TriangleProfile(edge=0.6, l=0.4, edge_per_l=1.0)
    with pytest.raises(ValueError, match=r"neither"):
        TriangleProfile()
    with pytest.raises(ValueError, match=r"triangle_edge_per_l=0\.0.*\[0\.5, 2\.0\]"):
        make_course("triangle", options=CourseOptions(triangle_edge_per_l=0.0))


@pytest.mark.parametrize(
    "kwargs,pattern",
    [({"tunnel_class": "square"}, r"'square'.*triangle, circle, half_circle, gap"),
     ({"tunnel_class": "circle", "band": "extreme"}, r"'extreme'.*low, medium, high"),
     ({"tunnel_class": "circle", "difficulty": -0.5}, r"-0\.5.*\[0\.0, 2\.4\]"),
     ({"tunnel_class": "gap", "difficulty": float("nan")}, r"nan.*\[0\.0, 2\.0\]"),  # the gap trains to d 2.0
     ({"tunnel_class": "triangle", "difficulty": 5.0}, r"5\.0.*\[0\.0, 1\.8\]"),
     ({"tunnel_class": "circle", "difficulty": 1.0, "band": "low"}, r"not both"),
     ({"tunnel_class": "circle", "num_blocks": 0}, r"num_blocks=0.*\[1, 64\]")],
)
def test_bad_input_names_value_and_range(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        make_course(**kwargs)


def test_bad_geometry_names_value_and_range():
    with pytest.raises(ValueError, match=r"radius=-0\.1"):
        CircleProfile(radius=-0.1)
    with pytest.raises(ValueError, match=r"edge=0\.0"):
        TriangleProfile(edge=0.0)
    with pytest.raises(ValueError, match=r"gap_width=0\.0.*\(0\.0"):
        GapProfile(gap_width=0.0)
    # A shelf this steep would cut through the ceiling: the pathway vanishes.
    with pytest.raises(ValueError, match=r"shelf_angle_deg=80\.0.*\[0\.0, 4[0-9.]+\]"):
        GapProfile(gap_width=0.2, shelf_angle_deg=80.0)
    assert math.isfinite(GapProfile(gap_width=0.2, shelf_angle_deg=15.0).params()["shelf_angle_deg"])
    assert np.all(np.isfinite(CircleProfile(radius=0.2).polygon()))


def test_the_gap_trains_past_table_ii_only_up_to_the_real_testbed():
    """Training courses of the gap may reach 0.50 m (the paper's real testbed) at d = 2.0 when a curriculum asks;
    the shelves stay at the high band's 15 deg there, Table II's edge stays the default top and the blocks'
    label, and no other class goes past its d_max."""
    assert DIFFICULTY_MAX["gap"] == pytest.approx((0.40 - 0.10) / 0.2)
    blocks = [b for seed in range(4) for b in make_course("gap", difficulty=2.0, num_blocks=6, seed=seed).params]
    widths = [b["gap_width"] for b in blocks]
    assert max(widths) <= 0.50 + 1e-9 and sum(w > 0.40 + 1e-9 for w in widths) >= 4
    for b in blocks:
        expected = min(10.0 * (b["gap_width"] - 0.10) / 0.2, 15.0)  # Table I's (10 deg per d), capped
        assert b["shelf_angle_deg"] == pytest.approx(expected, abs=1e-9)
        assert b["difficulty"] <= DIFFICULTY_MAX["gap"] + 1e-9  # labelled "high", Table II's hardest band
    with pytest.raises(ValueError, match="difficulty"):
        make_course("gap", difficulty=2.01)
    with pytest.raises(ValueError, match="difficulty"):
        make_course("circle", difficulty=DIFFICULTY_MAX["circle"] + 0.01)
