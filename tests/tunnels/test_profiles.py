"""Cross-sections measured by ray casts from the centerline against analytic shapes."""

import math

import numpy as np
import pytest

from squid.tunnels import CircleProfile, GapProfile, HalfCircleProfile, TriangleProfile

BANDS = ("low", "medium", "high")


def _section_hits(course, k, center_v, angles, rays):
    cast, block_frame = rays
    p, lat, up = block_frame(course, k)
    origin = p + center_v * up
    dirs = np.cos(angles)[:, None] * lat + np.sin(angles)[:, None] * up
    hits, _ = cast(course.mesh, np.repeat(origin[None], len(angles), 0), dirs)
    uv = np.stack([(hits - p) @ lat, (hits - p) @ up], axis=1)
    return uv, np.linalg.norm(hits - origin, axis=1)


@pytest.mark.parametrize("band", BANDS)
def test_circle_radius_within_one_percent(courses, rays, band):
    course = courses["circle", band]
    angles = np.linspace(0, 2 * math.pi, 90, endpoint=False)
    for k, block in enumerate(course.params):
        r = block["radius"]
        _, dist = _section_hits(course, k, r, angles, rays)
        assert np.all(np.isfinite(dist))
        np.testing.assert_allclose(dist, r, rtol=0.01)


@pytest.mark.parametrize("band", BANDS)
def test_triangle_edge_and_rotation(courses, rays, band):
    course = courses["triangle", band]
    # 0.01 deg off the ring's own ray directions: a ray exactly along a mesh edge can slip between triangles
    angles = np.radians(np.arange(0.0, 360.0, 0.25) + 0.01)
    for k, block in enumerate(course.params):
        edge, theta = block["edge"], block["rotation_deg"]
        inradius = edge / (2 * math.sqrt(3))
        # Floor below the axis: the down ray meets the edge whose normal is nearest straight down.
        delta = min(abs((theta + 120 * q + 180) % 360 - 180) for q in range(3))
        lift = inradius / math.cos(math.radians(delta))
        _, dist = _section_hits(course, k, lift, angles, rays)
        assert dist.min() == pytest.approx(inradius, rel=0.005)
        assert dist.max() == pytest.approx(2 * inradius, rel=0.005)  # circumradius edge / sqrt(3)
        # Edge from circumradius; rotation from where the vertices are (90 deg + theta, mod 120).
        assert math.sqrt(3) * dist.max() == pytest.approx(edge, rel=0.005)
        # The paper's l is the centroid-to-vertex distance (edge = sqrt(3) l, docs/TUNNELS.md).
        assert dist.max() == pytest.approx(block["l"], rel=0.005)
        vertex = math.degrees(angles[np.argmax(dist)])
        assert abs(((vertex - 90 - theta) + 60) % 120 - 60) < 0.5


@pytest.mark.parametrize("band", BANDS)
def test_gap_width_and_shelf_angle(courses, rays, band):
    cast, block_frame = rays
    course = courses["gap", band]
    ceiling = 0.45
    for k, block in enumerate(course.params):
        g, phi = block["gap_width"], block["shelf_angle_deg"]
        p, lat, up = block_frame(course, k)
        u = np.arange(-0.4, 0.4, 0.001)
        origins = p + u[:, None] * lat + 0.5 * ceiling * up
        hits, _ = cast(course.mesh, origins, -up)
        v = (hits - p) @ up
        in_void = v < -0.1
        assert (in_void.sum() * 0.001) == pytest.approx(g, abs=0.003)
        shelf = (u > g / 2 + 0.02) & (u < g / 2 + 0.3)
        slope = np.polyfit(u[shelf], v[shelf], 1)[0]
        assert math.degrees(math.atan(slope)) == pytest.approx(phi, abs=0.1)
        assert v[in_void].min() == pytest.approx(-0.2, abs=1e-6)  # the trench floor closes the world


@pytest.mark.parametrize("band", BANDS)
def test_half_circle_open_side_follows_z_normal(courses, rays, band):
    course = courses["half_circle", band]
    up_angles = np.radians(np.arange(30, 151, 10))
    down_angles = -up_angles
    seen = set()
    for k, block in enumerate(course.params):
        r, n = block["radius"], block["z_normal"]
        seen.add(n)
        arc_center_v = 0.0 if n == 1 else r  # circle center: on the floor chord, or on the ceiling chord
        uv_up, _ = _section_hits(course, k, r / 2, up_angles, rays)
        uv_down, _ = _section_hits(course, k, r / 2, down_angles, rays)
        arc_side, flat_side = (uv_up, uv_down) if n == 1 else (uv_down, uv_up)
        np.testing.assert_allclose(np.hypot(arc_side[:, 0], arc_side[:, 1] - arc_center_v), r, rtol=0.01)
        np.testing.assert_allclose(flat_side[:, 1], arc_center_v, atol=1e-6)  # the arc's open side, on the chord
    assert seen <= {-1, 1}


@pytest.mark.parametrize(
    "profile",
    [TriangleProfile(edge=0.4, rotation_deg=37.0), CircleProfile(radius=0.2), HalfCircleProfile(radius=0.3, z_normal=-1),
     GapProfile(gap_width=0.3, shelf_angle_deg=12.0)],
)
def test_profiles_are_closed_ccw_and_star_shaped(profile):
    poly = profile.polygon()
    u, v = poly[:, 0], poly[:, 1]
    assert 0.5 * np.sum(u * np.roll(v, -1) - np.roll(u, -1) * v) > 0  # counter-clockwise: positive area
    # Star-shaped: every vertex is the first boundary point its own ray from the center meets.
    d = poly - profile.center()
    np.testing.assert_allclose(profile.radial(np.arctan2(d[:, 1], d[:, 0])), np.hypot(d[:, 0], d[:, 1]), rtol=1e-9)
    # The floor below the axis is at v = 0 (gap: the trench bottom, 0.2 m under the shelves' edges).
    floor = profile.center()[1] - profile.radial(np.array([-math.pi / 2]))[0]
    assert floor == pytest.approx(-0.2 if isinstance(profile, GapProfile) else 0.0, abs=1e-12)


@pytest.mark.parametrize("band", ("medium", "high"))
def test_band_course_enters_through_the_easiest_circle(courses, rays, band):
    """A band course's entry is the difficulty-0 circle (r 0.24 m); its blocks stay the band's (seeded)."""
    from squid.tunnels import CourseOptions, make_course

    course = courses["circle", band]
    cast, _ = rays
    point, _ = course.centerline.sample(0.25)  # middle of the 0.5 m entry passage
    lat, up = course.centerline.lateral[0], course.centerline.up[0]
    angles = np.linspace(0, 2 * math.pi, 60, endpoint=False)
    origin = point[0] + 0.24 * up
    hits, _ = cast(course.mesh, np.repeat(origin[None], len(angles), 0),
                   np.cos(angles)[:, None] * lat + np.sin(angles)[:, None] * up)
    np.testing.assert_allclose(np.linalg.norm(hits - origin, axis=1), 0.24, rtol=0.01)
    inside = make_course("circle", band=band, seed=3, options=CourseOptions(band_approach=False))
    assert [b["radius"] for b in inside.params] == [b["radius"] for b in course.params]
    assert inside.params[0]["radius"] < 0.22
    np.testing.assert_array_equal(inside.labels.block_index, course.labels.block_index)


@pytest.mark.parametrize("cls", ("triangle", "circle", "half_circle", "gap"))
def test_approach_profile_is_difficulty_zero_with_the_first_blocks_orientation(cls):
    from squid.tunnels.difficulty import approach_profile, difficulty_of, sample_band_profiles

    first = sample_band_profiles(cls, "high", 1, np.random.default_rng(4))[0]
    a = approach_profile(first)
    assert a.tunnel_class == cls and difficulty_of(a) == 0.0 and difficulty_of(first) > 0.0
    for key in ("rotation_deg", "z_normal", "shelf_width", "trench_depth", "ceiling"):
        if key in first.params():
            assert a.params()[key] == first.params()[key], key
