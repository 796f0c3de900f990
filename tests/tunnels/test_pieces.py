"""Convex pieces: convex, boxes consistent, and their union's boundary is the inner surface."""

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from squid.tunnels import TUNNEL_CLASSES

EPS = 0.002  # m: probe distance off the surface, far above float noise, far below the 0.05 m walls


def _inside_any(pieces, points, tol=1e-9):
    inside = np.zeros(len(points), bool)
    for p in pieces:
        eq = ConvexHull(p.vertices).equations  # outward normals n, offsets c: n.x + c <= 0 inside
        inside |= np.all(points @ eq[:, :3].T + eq[:, 3] <= tol, axis=1)
    return inside


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_pieces_are_convex_with_volume(courses, cls):
    for p in courses[cls, "medium"].pieces:
        hull = trimesh.convex.convex_hull(p.vertices)
        assert hull.is_convex and hull.volume > 0
        assert len(ConvexHull(p.vertices).vertices) == len(p.vertices)  # no vertex inside its own hull


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_boxes_match_their_vertices(courses, cls):
    boxes = [p for p in courses[cls, "low"].pieces if p.is_box]
    assert boxes, "straight blocks should give boxes"
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    for p in boxes:
        corners = p.center + (signs * p.half_extents) @ Rotation.from_quat(p.quat_xyzw).as_matrix().T
        d = np.linalg.norm(corners[:, None] - p.vertices[None], axis=-1)
        assert d.min(axis=1).max() < 1e-9


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_pieces_reproduce_the_inner_surface(courses, cls):
    course = courses[cls, "high"]
    points, faces = trimesh.sample.sample_surface(course.mesh, 400, seed=0)
    inward = course.mesh.face_normals[faces]
    # Near a sharp corner the inward probe would leave the pathway through the next face: skip those.
    _, dist, _ = trimesh.proximity.closest_point(course.mesh, points + EPS * inward)
    points, inward = points[dist > 0.99 * EPS], inward[dist > 0.99 * EPS]
    assert len(points) > 300
    # Just outside the pathway is wall (some piece); just inside is free (no piece).
    assert _inside_any(course.pieces, points - EPS * inward).all()
    assert not _inside_any(course.pieces, points + EPS * inward).any()


def test_quad_skew_is_how_far_a_quad_is_from_a_parallelogram():
    """A unit square tube: flat quads have skew 0; moving one corner of the second ring by h (off its quad's
    plane, or along it) gives that quad, and the neighbour sharing the corner, skew h."""
    from squid.tunnels.pieces import quad_skew

    h = 0.03
    ring0 = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    ring1 = ring0 + [0.0, 0.0, 1.0]
    assert np.allclose(quad_skew(np.stack([ring0, ring1])), 0.0)
    ring1[0, 1] += h  # a2 of quad 0 (twist: off the y = 0 plane), b2 of quad 3 (taper: within x = 0)
    skew = quad_skew(np.stack([ring0, ring1]))
    assert skew[0, 0] == pytest.approx(h, rel=1e-6) and skew[0, 3] == pytest.approx(h, rel=1e-6)
    assert np.allclose(skew[0, 1:3], 0.0)


def test_twisting_passages_get_segments_until_their_quads_are_near_parallelograms():
    """Blocks of unlike rotation: the passages between them are cut finer, to about the skew limit; a circle
    course of two radii keeps the fewest segments."""
    from squid.tunnels import CourseOptions, make_course
    from squid.tunnels.pieces import quad_skew

    params = [{"edge": 0.8, "rotation_deg": 0.0}, {"edge": 0.8, "rotation_deg": 60.0}]
    coarse = make_course("triangle", block_params=params, options=CourseOptions(passage_max_skew=1.0))
    fine = make_course("triangle", block_params=params, options=CourseOptions(passage_max_skew=0.02))
    assert quad_skew(coarse.rings).max() > 0.05  # the 2-segment passage is far from flat
    assert quad_skew(fine.rings).max() <= 0.02 * 1.25  # the count grows by the skew's ratio: about the limit
    assert len(fine.rings) > len(coarse.rings)
    assert [b["s_start"] for b in fine.params] == [b["s_start"] for b in coarse.params]  # same course layout
    circle = [{"radius": 0.24}, {"radius": 0.2}]
    loose = make_course("circle", block_params=circle, options=CourseOptions(passage_max_skew=1.0))
    assert len(make_course("circle", block_params=circle).rings) == len(loose.rings)
