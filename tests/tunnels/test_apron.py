"""The floor apron past a course's exit: level at the exit's floor, as long and wide as CourseOptions says."""

import numpy as np
import pytest

from squid.tunnels import TUNNEL_CLASSES, CourseOptions, make_course


def _past_exit(course, ahead, lateral):
    """Return points (n, 3) ``ahead`` m past the exit along its horizontal tangent, ``lateral`` m to the left."""
    t = course.centerline.tangents[-1].copy()
    t[2] = 0.0
    t /= np.linalg.norm(t)
    n = np.array([-t[1], t[0], 0.0])
    a, b = np.meshgrid(ahead, lateral, indexing="ij")
    return course.exit + a.reshape(-1, 1) * t + b.reshape(-1, 1) * n


@pytest.mark.parametrize("cls", TUNNEL_CLASSES)
def test_apron_continues_the_exit_floor(rays, cls):
    cast, _ = rays
    course = make_course(cls, band="high", seed=5, num_blocks=3)  # turns and slopes: the exit is not along +x
    opt = CourseOptions()
    # the floor datum: the walking floor (the exit ring's lowest point) or, for the gap, its shelves' inner edges
    floor = course.exit[2]
    expected = course.floor_height[-1] + (0.2 if cls == "gap" else 0.0)  # gap: 0.2 m above its trench
    assert floor == pytest.approx(expected, abs=1e-9)
    inside = _past_exit(course, [0.05, 0.35, opt.exit_apron - 0.05], [-0.5, 0.0, 0.5]) + [0.0, 0.0, 0.3]
    hits, faces = cast(course.sensing_mesh, inside, np.array([0.0, 0.0, -1.0]))
    assert np.all(faces >= 0)
    np.testing.assert_allclose(hits[:, 2], floor, atol=1e-9)  # level
    _, faces = cast(course.mesh, inside, np.array([0.0, 0.0, -1.0]))
    assert np.all(faces == -1)  # the tube itself ends at the exit: the apron is what the sensors gain
    beyond = _past_exit(course, [opt.exit_apron + 0.05], [0.0])
    wide = _past_exit(course, [0.3], [-opt.apron_half_width - 0.05, opt.apron_half_width + 0.05])
    _, faces = cast(course.sensing_mesh, np.concatenate([beyond, wide]) + [0.0, 0.0, 0.3],
                    np.array([0.0, 0.0, -1.0]))
    assert np.all(faces == -1)
    assert np.all(course.apron.face_normals[:, 2] > 0.999)  # faces up, towards the sensors


def test_no_apron_and_bad_lengths():
    course = make_course("circle", band="low", seed=0, num_blocks=1, options=CourseOptions(exit_apron=0.0))
    assert course.apron is None and course.sensing_mesh is course.mesh
    with pytest.raises(ValueError, match=r"exit_apron=-0.1.*\[0.0, 10.0\]"):
        CourseOptions(exit_apron=-0.1).check()
    with pytest.raises(ValueError, match=r"apron_half_width=0.0"):
        CourseOptions(apron_half_width=0.0).check()
