"""Fixed-parameter courses and the real-world scenarios, measured by trimesh ray casts (independent of the code)."""

import math

import numpy as np
import pytest

from squid.tunnels import (SCENARIOS, CourseOptions, make_course, make_fixed_course, make_scenario_course,
                           make_scenario_grid)


@pytest.fixture(scope="module")
def scenario_courses():
    return {name: make_scenario_course(name) for name in SCENARIOS}


def _frame(course, s):
    """Return the floor-datum point, lateral and up unit vectors at arc length s."""
    p, _ = course.centerline.sample(np.array([s]))
    j = int(np.argmin(np.abs(course.centerline.s - s)))
    return p[0], course.centerline.lateral[j], course.centerline.up[j]


def _fan(course, rays, s, center_v, angles):
    cast, _ = rays
    p, lat, up = _frame(course, s)
    origin = p + center_v * up
    dirs = np.cos(angles)[:, None] * lat + np.sin(angles)[:, None] * up
    hits, _ = cast(course.mesh, np.repeat(origin[None], len(angles), 0), dirs)
    return np.linalg.norm(hits - origin, axis=1), angles


def _stations(course):
    """Arc lengths to measure at: mid and near both ends of every block, and mid exit passage (and mid entry
    passage when it has the segments' section: a course without the approach)."""
    s = [course.length - 0.25] + ([0.25] if course.sections[1][0] != "lead_in" else [])
    for b in course.params:
        s += [b["s_start"] + 0.05, 0.5 * (b["s_start"] + b["s_end"]), b["s_end"] - 0.05]
    return s


def test_segments_are_one_metre_straight_level_and_joined(scenario_courses):
    opt = CourseOptions()
    for name, course in scenario_courses.items():
        assert len(course.params) == SCENARIOS[name].num_segments == 3
        for k, b in enumerate(course.params):
            assert b["s_end"] - b["s_start"] == pytest.approx(1.0)
            # end to end after the approach: the entry passage and the lead-in
            assert b["s_start"] == pytest.approx(opt.entry_length + opt.lead_length + k)
            assert b["slope_deg"] == 0.0 and b["turn_after_deg"] == 0.0
        assert course.length == pytest.approx(opt.entry_length + opt.lead_length + 3.0 + opt.exit_length)
        assert [n for n, _, _ in course.sections] == ["entry", "lead_in", "block 1", "block 2", "block 3", "exit"]
        np.testing.assert_allclose(course.centerline.points[:, 1:], 0.0, atol=1e-12)  # straight, level, along +x
        np.testing.assert_allclose(course.centerline.tangents, np.tile([1.0, 0.0, 0.0], (len(course.centerline.s), 1)),
                                   atol=1e-12)


def test_scenarios_begin_with_the_class_easiest_section_unless_told_not_to(scenario_courses, rays):
    """The approach (entry at Table I's d = 0 section, with the segments' rotation) before the tunnel's mouth, as the
    band courses begin; approach=False spawns inside the segments' section (the layout before 2026-12-22)."""
    cast, _ = rays
    angles = np.linspace(0, 2 * math.pi, 90, endpoint=False)
    circle = scenario_courses["real_circle"]
    dist, _ = _fan(circle, rays, 0.25, 0.24, angles)
    np.testing.assert_allclose(dist, 0.24, rtol=0.01)  # r_0 = 0.24 m
    dist, _ = _fan(circle, rays, circle.params[0]["s_start"] + 0.05, 0.20, angles)
    np.testing.assert_allclose(dist, 0.20, rtol=0.01)  # the mouth: the scenario's section
    triangle = scenario_courses["real_triangle"]
    inradius = 0.48 * math.sqrt(3) / (2 * math.sqrt(3))  # l_0 = 0.48 m, edge sqrt(3) l_0
    dist, _ = _fan(triangle, rays, 0.25, inradius / math.cos(math.radians(40.0)), np.radians(np.arange(0.0, 360.0, 0.25)))
    assert dist.min() == pytest.approx(inradius, rel=0.005)
    p, lat, up = _frame(triangle, 0.25)  # the approach keeps the segments' 40 deg floor
    u = np.linspace(-0.08, 0.20, 29)
    hits, _ = cast(triangle.mesh, p + u[:, None] * lat + 0.2 * up, -up)
    assert math.degrees(math.atan(np.polyfit(u, (hits - p) @ up, 1)[0])) == pytest.approx(40.0, abs=0.1)
    gap = scenario_courses["real_gap"]
    p, lat, up = _frame(gap, 0.25)
    u = np.arange(-0.55, 0.55, 0.001)
    hits, _ = cast(gap.mesh, p + u[:, None] * lat + 0.2 * up, -up)
    assert (((hits - p) @ up) < -0.1).sum() * 0.001 == pytest.approx(0.10, abs=0.003)  # the narrowest trench
    inside = make_scenario_course("real_circle", approach=False)
    assert [n for n, _, _ in inside.sections] == ["entry", "block 1", "block 2", "block 3", "exit"]
    dist, _ = _fan(inside, rays, 0.25, 0.20, angles)
    np.testing.assert_allclose(dist, 0.20, rtol=0.01)


def test_real_circle_radius_within_one_percent(scenario_courses, rays):
    course = scenario_courses["real_circle"]
    angles = np.linspace(0, 2 * math.pi, 90, endpoint=False)
    for s in _stations(course):
        dist, _ = _fan(course, rays, s, 0.20, angles)
        assert np.all(np.isfinite(dist))
        np.testing.assert_allclose(dist, 0.20, rtol=0.01)
    assert all(b["radius"] == 0.20 for b in course.params)


def test_real_triangle_edge_060_and_floor_tilted_40_deg(scenario_courses, rays):
    cast, _ = rays
    course = scenario_courses["real_triangle"]
    edge = 0.60
    inradius = edge / (2 * math.sqrt(3))
    lift = inradius / math.cos(math.radians(40.0))  # centroid above the floor point below it
    angles = np.radians(np.arange(0.0, 360.0, 0.25))
    for s in _stations(course):
        dist, _ = _fan(course, rays, s, lift, angles)
        assert dist.min() == pytest.approx(inradius, rel=0.005)
        assert math.sqrt(3) * dist.max() == pytest.approx(edge, rel=0.005)  # the literal edge
        # floor straight down: vertical rays over u in [-0.08, 0.20] m meet one plane edge tilted 40 deg
        p, lat, up = _frame(course, s)
        u = np.linspace(-0.08, 0.20, 29)
        hits, _ = cast(course.mesh, p + u[:, None] * lat + 0.2 * up, -up)
        v = (hits - p) @ up
        slope, _ = np.polyfit(u, v, 1)
        assert math.degrees(math.atan(slope)) == pytest.approx(40.0, abs=0.1)
        assert np.max(np.abs(v - slope * u)) < 1e-6  # one straight edge, through the floor datum
    b = course.params[0]
    assert b["edge"] == pytest.approx(0.60) and b["rotation_deg"] == 40.0
    assert b["l"] == pytest.approx(0.60 / math.sqrt(3))  # recorded in the project's l: the high band
    assert b["band"] == "high"


def test_real_gap_opening_050(scenario_courses, rays):
    cast, _ = rays
    course = scenario_courses["real_gap"]
    for s in _stations(course):
        p, lat, up = _frame(course, s)
        u = np.arange(-0.55, 0.55, 0.001)
        hits, _ = cast(course.mesh, p + u[:, None] * lat + 0.2 * up, -up)
        v = (hits - p) @ up
        in_void = v < -0.1
        assert in_void.sum() * 0.001 == pytest.approx(0.50, abs=0.003)
        assert np.all(np.abs(u[in_void]) < 0.251)  # centred
        shelf = (np.abs(u) > 0.27) & (np.abs(u) < 0.58)
        np.testing.assert_allclose(v[shelf], 0.0, atol=1e-6)  # level shelves


def test_fixed_course_samples_nothing_and_keeps_given_parameters():
    params = [{"radius": 0.22}, {"radius": 0.18}]
    a = make_course("circle", block_params=params, seed=1)
    b = make_fixed_course("circle", params, seed=7)
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    assert [p["radius"] for p in a.params] == [0.22, 0.18]
    assert len(a.params) == 2 and a.band is None and a.difficulty is None
    # unlike sections: blending passages between the blocks, no slope or turn unless given
    assert a.params[1]["s_start"] - a.params[0]["s_end"] == pytest.approx(CourseOptions().passage_length)
    assert all(p["slope_deg"] == 0.0 for p in a.params) and a.params[0]["turn_after_deg"] == 0.0
    c = make_fixed_course("circle", params, slopes_deg=[3.0, -2.0], turns_deg=[10.0])
    assert [p["slope_deg"] for p in c.params] == pytest.approx([3.0, -2.0])
    assert c.params[0]["turn_after_deg"] == pytest.approx(10.0)


def test_fixed_triangle_from_l_follows_the_edge_reading():
    lit = make_fixed_course("triangle", [{"l": 0.5}], options=CourseOptions(triangle_edge_per_l=1.0))
    assert lit.params[0]["edge"] == pytest.approx(0.5)
    default = make_fixed_course("triangle", [{"l": 0.4}])
    assert default.params[0]["edge"] == pytest.approx(0.4 * math.sqrt(3))


@pytest.mark.parametrize("kwargs, match", [
    ({"block_params": [{"radius": 0.2}, {"radius": 0.3}], "joined": True}, "joined"),
    ({"block_params": [{"radius": 0.2, "width": 1.0}]}, "allowed keys"),
    ({"block_params": [{"radius": -0.2}]}, "radius"),
    ({"block_params": []}, "block_params"),
    ({"block_params": [{"radius": 0.2}], "slopes_deg": [40.0]}, "slopes_deg"),
    ({"block_params": [{"radius": 0.2}] * 2, "turns_deg": [1.0, 2.0]}, "turns_deg"),
])
def test_fixed_course_bad_input_raises(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_fixed_course("circle", **kwargs)


def test_block_params_with_band_raises_and_unknown_scenario_raises():
    with pytest.raises(ValueError, match="block_params"):
        make_course("circle", band="low", block_params=[{"radius": 0.2}])
    with pytest.raises(ValueError, match="real_circle"):
        make_scenario_course("real_square")


def test_scenario_grid_one_row_of_identical_courses():
    grid = make_scenario_grid("real_triangle", num_cols=3, num_segments=2)
    assert (grid.num_rows, grid.num_cols) == (1, 3)
    assert np.all(grid.class_index == 0) and grid.bands is None
    np.testing.assert_allclose(grid.difficulty, grid.courses[0][0].params[0]["difficulty"])
    opt = CourseOptions()
    assert len(grid.courses[0][0].params) == 2
    assert grid.courses[0][0].length == pytest.approx(opt.entry_length + opt.lead_length + 2.0 + opt.exit_length)
    # distinct, non-overlapping cells
    lo = [p.vertices.min(0)[1] for p in grid.pieces]
    assert len(grid.pieces) == 3 * len(grid.courses[0][0].pieces) and np.ptp(lo) > 1.0
    ys = grid.origins[0, :, 1]
    assert np.all(np.diff(ys) > 0.6 + 1.0 - 1e-9)  # triangle width + 1 m spacing
