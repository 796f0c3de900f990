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
