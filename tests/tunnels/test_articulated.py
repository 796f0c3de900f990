"""Static articulated passability (squid/tunnels/articulated.py) against independent geometry."""

import math

import numpy as np
import pytest
import trimesh
from shapely.geometry import MultiPoint, Point, Polygon

from squid.tunnels import CircleProfile, TriangleProfile
from squid.tunnels.articulated import articulated_passability, usable_pathway
from squid.tunnels.postures import (DEFAULT_FRONT, DEFAULT_REAR, Posture, foot_centers, forward_kinematics, load_go2,
                                    silhouette)

MARGIN = 0.01


def _hand_foot(hip_xyz, y0, hip, thigh, calf, height):
    """Foot-sphere centre of one leg from the URDF numbers by trimesh's transform chain."""
    rot = trimesh.transformations.rotation_matrix
    tr = trimesh.transformations.translation_matrix
    chain = [tr([0, 0, height]), tr(hip_xyz), rot(hip, [1, 0, 0]), tr([0, y0, 0]), rot(thigh, [0, 1, 0]),
             tr([0, 0, -0.213]), rot(calf, [0, 1, 0]), tr([0, 0, -0.213]), tr([-0.002, 0, 0])]
    return trimesh.transformations.concatenate_matrices(*chain)[:3, 3]


def test_default_pose_feet_match_hand_chain():
    model = load_go2()
    posture = Posture(base_height=0.32)
    feet = foot_centers(model, posture)
    legs = {"FL": ((0.1934, 0.0465, 0), 0.0955, DEFAULT_FRONT, 1), "FR": ((0.1934, -0.0465, 0), -0.0955, DEFAULT_FRONT, -1),
            "RL": ((-0.1934, 0.0465, 0), 0.0955, DEFAULT_REAR, 1), "RR": ((-0.1934, -0.0465, 0), -0.0955, DEFAULT_REAR, -1)}
    for got, (hip_xyz, y0, (hip, thigh, calf), sign) in zip(feet, legs.values()):
        np.testing.assert_allclose(got, _hand_foot(hip_xyz, y0, sign * hip, thigh, calf, 0.32), atol=1e-9)
    # FL by hand: x = 0.1934 - 0.213 (sin 0.8 + sin(-0.7)) - 0.002 cos(-0.7); feet about 0.31 m below the hips
    assert feet[0, 0] == pytest.approx(0.1934 - 0.213 * (math.sin(0.8) + math.sin(-0.7)) - 0.002 * math.cos(-0.7), abs=1e-9)
    assert np.all(np.abs(feet[:, 2] - 0.32 + 0.30) < 0.02)


def test_default_silhouette_width():
    model = load_go2()
    # Hip roll 0 (legs vertical in the cross-section): thighs and calves 0.31 m across, as docs/TUNNELS.md says.
    upright = Posture(front=(0.0, 0.8, -1.5), rear=(0.0, 1.0, -1.5))
    u = np.concatenate([o[:, 0] for o in silhouette(model, upright, feet=False)])
    assert u.max() - u.min() == pytest.approx(0.31, abs=0.01)
    # The default standing pose (hip roll 0.1 rad outward) spreads the feet: wider, 0.36-0.40 m with them.
    u = np.concatenate([o[:, 0] for o in silhouette(model, Posture())])
    assert 0.36 < u.max() - u.min() < 0.40


def _exact_shapes(model, posture):
    """Project every collision shape independently: shapely discs for spheres and capsule caps, hulls of corners."""
    frames = forward_kinematics(model, posture)
    out = []
    for s in model.shapes:
        t = frames[s.link] @ s.origin
        if s.kind == "box":
            corners = trimesh.creation.box(extents=s.size, transform=t).vertices
            geom = MultiPoint(corners[:, 1:]).convex_hull
        elif s.kind == "sphere":
            geom = Point(t[1:3, 3]).buffer(s.size[0], 256)
        else:
            r, length = s.size
            ends = [t[:3, 3] + t[:3, 2] * length / 2 * k for k in (1, -1)]
            if s.kind == "capsule":
                geom = MultiPoint([e[1:] for e in ends]).buffer(r, 256).convex_hull
            else:
                a = np.linspace(0, 2 * np.pi, 720, endpoint=False)
                rim = r * (np.outer(np.cos(a), t[:3, 0]) + np.outer(np.sin(a), t[:3, 1]))
                geom = MultiPoint(np.vstack([(rim + e)[:, 1:] for e in ends])).convex_hull
        out.append((s.link.endswith("_foot"), geom))
    return out


@pytest.mark.parametrize("profile", [CircleProfile(radius=0.18), TriangleProfile(l=0.32, rotation_deg=60.0)])
def test_found_posture_really_fits(profile):
    fit = articulated_passability(profile, MARGIN)
    assert fit.passable and fit.feet_in_contact >= 3
    model = load_go2()
    assert fit.posture.within_limits(model)
    section = Polygon(usable_pathway(profile))
    real = Polygon(profile.polygon()).exterior
    touching = 0
    for is_foot, geom in _exact_shapes(model, fit.posture):
        assert section.buffer(1e-9).contains(geom)
        gap = geom.distance(section.exterior)
        if is_foot:
            touching += geom.distance(real) <= 0.015
        else:
            assert gap >= MARGIN - 1e-6
    assert touching >= 3


def test_circle_smaller_than_trunk_is_impassable():
    assert not articulated_passability(CircleProfile(radius=0.05), MARGIN).passable


def test_low_band_circle_is_passable():
    fit = articulated_passability(CircleProfile(radius=0.23), MARGIN)
    assert fit.passable and fit.clearance >= MARGIN - 1e-9


def test_course_marks_follow_the_sections_of_every_block():
    """A low-band circle course passes; a high-band one (r 0.12-0.18 m, below the smallest passable 0.169 m at
    its hardest block) does not; a fixed course is judged by its own block."""
    from squid.tunnels import make_course, make_fixed_course
    from squid.tunnels.articulated import course_passable

    assert course_passable(make_course("circle", band="low", seed=0, num_blocks=3))
    assert not course_passable(make_course("circle", band="high", seed=0, num_blocks=3))
    assert course_passable(make_fixed_course("circle", [{"radius": 0.20}]))
    assert not course_passable(make_fixed_course("circle", [{"radius": 0.15}]))
