"""Course outputs: inward normals, closedness, open ends, rising difficulty, determinism."""

import math

import numpy as np
import pytest

from squid.tunnels import TUNNEL_CLASSES, make_course

NUM_RAYS = 64


def _axis_rays(course, rays, every=1):
    """Return origins and directions of fans of rays from the pathway axis at every ring."""
    cl = course.centerline
    angles = np.linspace(0, 2 * math.pi, NUM_RAYS, endpoint=False)
    origins, dirs = [], []
    for j in range(1, len(cl.s) - 1, every):
        # The pathway axis sits between floor and ceiling heights (both measured on the centerline).
        mid = 0.5 * (course.floor_height[j] + course.ceiling_height[j]) - cl.points[j, 2]
        o = cl.points[j] + mid / cl.up[j, 2] * cl.up[j]
        d = np.cos(angles)[:, None] * cl.lateral[j] + np.sin(angles)[:, None] * cl.up[j]
        origins.append(np.repeat(o[None], NUM_RAYS, 0))
        dirs.append(d)
    return np.concatenate(origins), np.concatenate(dirs)


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_normals_point_into_pathway_and_section_is_closed(courses, rays, cls):
    cast, _ = rays
    course = courses[cls, "medium"]
    origins, dirs = _axis_rays(course, rays)
    hits, faces = cast(course.mesh, origins, dirs)
    assert np.all(faces >= 0), "a ray from the axis escaped: the section is not closed"
    facing = np.einsum("ij,ij->i", course.mesh.face_normals[faces], dirs)
    assert np.all(facing < 0)


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_mesh_is_closed_except_entry_and_exit(courses, cls):
    course = courses[cls, "high"]
    m, k = course.rings.shape[:2]
    edges = np.sort(course.mesh.edges, axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = unique[counts == 1]
    assert np.all(counts <= 2)
    ring_of = boundary // k
    assert len(boundary) == 2 * k
    assert set(ring_of.ravel().tolist()) == {0, m - 1}


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_entry_and_exit_are_open(courses, rays, cls):
    cast, _ = rays
    course = courses[cls, "low"]
    cl = course.centerline
    lift = 0.5 * (course.ceiling_height[0] + course.floor_height[0])
    entry_inside = cl.points[0] + 0.2 * cl.tangents[0] + [0, 0, lift]
    exit_inside = cl.points[-1] - 0.2 * cl.tangents[-1] + [0, 0, lift]
    _, faces = cast(course.mesh, np.stack([entry_inside, exit_inside]), np.stack([-cl.tangents[0], cl.tangents[-1]]))
    assert np.all(faces == -1)
    np.testing.assert_allclose(course.entry, 0.0)
    np.testing.assert_allclose(cl.tangents[0], [1, 0, 0], atol=1e-12)


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_floor_and_ceiling_heights_match_ray_casts(courses, rays, cls):
    cast, _ = rays
    course = courses[cls, "medium"]
    cl = course.centerline
    mid = 0.5 * (course.floor_height + course.ceiling_height)
    origins = np.stack([cl.points[:, 0], cl.points[:, 1], mid], axis=1)
    # Vertical rays: on a slope they meet the section a little off the ring; compare on level rings.
    level = np.abs(cl.tangents[:, 2]) < 1e-9
    down, _ = cast(course.mesh, origins[level], [0, 0, -1])
    up, _ = cast(course.mesh, origins[level], [0, 0, 1])
    np.testing.assert_allclose(down[:, 2], course.floor_height[level], atol=1e-6)
    np.testing.assert_allclose(up[:, 2], course.ceiling_height[level], atol=1e-6)
    expected_floor = -0.2 if cls == "gap" else 0.0  # gap: the trench below the void
    assert course.floor_height[0] == pytest.approx(expected_floor)


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_difficulty_rises_along_the_chain(cls):
    for kwargs in ({"difficulty": 1.0}, {"band": "medium"}, {}):
        course = make_course(cls, seed=7, **kwargs)
        d = np.array([b["difficulty"] for b in course.params])
        assert np.all(np.diff(d) >= 0), d
        assert np.all(np.diff(course.labels.difficulty) >= -1e-12)
        assert np.all(course.labels.class_index == TUNNEL_CLASSES.index(cls))
        assert np.all(np.diff(course.centerline.s) > 0)


def test_same_seed_same_course_different_seed_differs():
    a = make_course("triangle", difficulty=1.5, seed=11)
    b = make_course("triangle", difficulty=1.5, seed=11)
    c = make_course("triangle", difficulty=1.5, seed=12)
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    assert a.to_json() == b.to_json()
    assert a.mesh.vertices.shape != c.mesh.vertices.shape or not np.allclose(a.mesh.vertices, c.mesh.vertices)
    assert a.params != c.params


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_triangle_count_stays_modest(courses, cls):
    assert len(courses[cls, "high"].mesh.faces) <= 4000


def test_json_metadata_round_trips():
    import json

    course = make_course("half_circle", band="high", seed=2, num_blocks=3)
    data = json.loads(course.to_json(centerline=True))
    assert data["tunnel_class"] == "half_circle" and len(data["blocks"]) == 3
    assert data["length_m"] == pytest.approx(course.length)
    assert len(data["floor_height"]) == len(course.centerline.s)
    assert {b["z_normal"] for b in data["blocks"]} <= {-1, 1}


def test_options_that_fold_the_wall_or_vanish_raise():
    from squid.tunnels import CourseOptions

    with pytest.raises(ValueError, match=r"turn_max_deg=80.*folds"):
        make_course("gap", seed=1, options=CourseOptions(turn_max_deg=80, passage_segments=1))
    with pytest.raises(ValueError, match=r"wall_thickness=0.*\[0\.001, 1\.0\]"):
        make_course("circle", options=CourseOptions(wall_thickness=0))


def test_block_floor_raises_the_blocks_and_keeps_the_draws():
    """block_floor f puts block k in d (f + (1 - f) [k/n, (k+1)/n]); the draws stay (slopes and turns are the same;
    the triangle's rotation range grows with d in Table I, so its rotation follows the new difficulty)."""
    from squid.tunnels import CourseOptions

    d, n, f = 1.5, 3, 0.5
    base = make_course("triangle", difficulty=d, seed=4, num_blocks=n)
    high = make_course("triangle", difficulty=d, seed=4, num_blocks=n, options=CourseOptions(block_floor=f))
    for k, (b0, b1) in enumerate(zip(base.params, high.params)):
        lo, hi = d * (f + (1 - f) * k / n), d * (f + (1 - f) * (k + 1) / n)
        assert lo - 1e-9 <= b1["difficulty"] <= hi + 1e-9, (k, b1["difficulty"], lo, hi)
        # the same uniform draw, rescaled: (d_k / d) = k/n + u/n without a floor
        assert b1["difficulty"] == pytest.approx(d * (f + (1 - f) * b0["difficulty"] / d))
        assert b1["slope_deg"] == b0["slope_deg"] and b1["turn_after_deg"] == b0["turn_after_deg"]
    with pytest.raises(ValueError, match=r"CourseOptions.block_floor=0.95 is outside the allowed range \[0.0, 0.9\]"):
        CourseOptions(block_floor=0.95).check()


def test_training_approach_enters_through_the_easiest_circle(rays):
    """With training_approach a training course's entry is the difficulty-0 circle (r 0.24 m, by ray casts),
    and its blocks are those of the course without it."""
    from squid.tunnels import CourseOptions

    cast, _ = rays
    plain = make_course("circle", difficulty=1.4, seed=2, num_blocks=3)
    course = make_course("circle", difficulty=1.4, seed=2, num_blocks=3, options=CourseOptions(training_approach=True))
    assert [b["radius"] for b in course.params] == [b["radius"] for b in plain.params]
    for c, r in ((course, 0.24), (plain, plain.params[0]["radius"])):
        point, _ = c.centerline.sample(0.25)  # middle of the 0.5 m entry passage
        lat, up = c.centerline.lateral[0], c.centerline.up[0]
        angles = np.linspace(0, 2 * math.pi, 48, endpoint=False)
        origin = point[0] + r * up
        hits, _ = cast(c.mesh, np.repeat(origin[None], len(angles), 0),
                       np.cos(angles)[:, None] * lat + np.sin(angles)[:, None] * up)
        np.testing.assert_allclose(np.linalg.norm(hits - origin, axis=1), r, rtol=0.01)
    assert plain.params[0]["radius"] < 0.235  # so the two entries differ
    # the approach adds no length: the entry and lead-in only change their cross-sections
    assert course.centerline.s[-1] == pytest.approx(plain.centerline.s[-1])


@pytest.mark.parametrize("kwargs", [dict(band="medium"), dict(difficulty=0.5)])
def test_sections_tile_the_course_and_match_the_block_bounds(kwargs):
    c = make_course("half_circle", seed=3, num_blocks=3, **kwargs)
    names = [n for n, _, _ in c.sections]
    assert names == ["entry", "lead_in", "block 1", "passage 1-2", "block 2", "passage 2-3", "block 3", "lead_out",
                     "exit"]
    bounds = np.array([(s0, s1) for _, s0, s1 in c.sections])
    assert bounds[0, 0] == 0.0 and bounds[-1, 1] == pytest.approx(c.length)
    assert np.allclose(bounds[1:, 0], bounds[:-1, 1])  # contiguous, no gap or overlap
    for k, p in enumerate(c.params):  # the block sections are the blocks' own recorded bounds
        assert c.sections[2 + 2 * k][1:] == pytest.approx((p["s_start"], p["s_end"]))
    mid = 0.5 * (c.params[1]["s_start"] + c.params[1]["s_end"])
    assert c.section_at(mid) == "block 2"
    assert c.section_at(c.params[0]["s_start"] - 1e-3) == "lead_in"
    assert c.section_at(-1.0) == "entry" and c.section_at(c.length + 1.0) == "exit"


def test_joined_course_sections_have_no_passages():
    from squid.tunnels.course import make_fixed_course

    c = make_fixed_course("circle", [{"radius": 0.3}] * 2)
    assert [n for n, _, _ in c.sections] == ["entry", "block 1", "block 2", "exit"]
