"""Check HeightScanner against trimesh vertical casts, the analytic circle tunnel and hand-worked grids."""

import numpy as np
import pytest
import trimesh
import warp as wp
from sensor_test_utils import (
    DEVICES,
    TUBE_AXIS_Z,
    TUBE_RADIUS,
    body_q_array,
    box_room,
    first_hit_distance,
    icosphere_scene,
    quat_from_rpy,
    random_poses,
    to_warp_mesh,
    tube_mesh,
    yaw_grid_origins,
)

from squid.envs.sensors import GO2_SCAN_POINTS_X, GO2_SCAN_POINTS_Y, HeightScanner

NUM_ENVS = 6
TOL = 1.0e-3  # m
MAX_DIST = 1.5  # m


def _scene_and_poses(name, rng):
    """Return a trimesh scene and base poses inside it."""
    if name == "tube":
        return tube_mesh(), random_poses(rng, NUM_ENVS, [-1.0, -0.1, 0.2], [1.0, 0.1, 0.6], max_yaw=np.pi)
    if name == "room":
        return box_room(), random_poses(rng, NUM_ENVS, [-1.0, -0.8, 0.2], [1.0, 0.8, 1.5], max_yaw=np.pi)
    return icosphere_scene(seed=3), random_poses(rng, NUM_ENVS, [-2.0, -2.0, 0.3], [2.0, 2.0, 1.8], max_yaw=np.pi)


def _reference(tm, poses, direction, max_dist):
    """Return trimesh (hit_z - base_z) per env and point with misses at the clip limit, and a near-limit mask."""
    origins = yaw_grid_origins(poses, GO2_SCAN_POINTS_X, GO2_SCAN_POINTS_Y)
    flat = origins.reshape(-1, 3)
    dist = first_hit_distance(tm, flat, np.tile([0.0, 0.0, direction], (len(flat), 1))).reshape(origins.shape[:2])
    ambiguous = np.abs(dist - max_dist) < TOL
    return direction * np.minimum(dist, max_dist), ambiguous


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("scene", ["tube", "room", "spheres"])
def test_height_scan_matches_trimesh_floor_and_ceiling(device, scene):
    """Both layers equal trimesh downward/upward casts within 1 mm, misses reading the clip limits."""
    tm, poses = _scene_and_poses(scene, np.random.default_rng(7))
    mesh = to_warp_mesh(tm, device)
    scan = HeightScanner(mesh, NUM_ENVS, GO2_SCAN_POINTS_X, GO2_SCAN_POINTS_Y, device=device, max_dist=MAX_DIST, layers=("floor", "ceiling"))
    out = scan.update(body_q_array(poses, device)).numpy().reshape(NUM_ENVS, 2, -1)
    assert out.shape[2] == 108 and scan.num_values == 216
    for layer, direction in ((0, -1.0), (1, 1.0)):
        ref, ambiguous = _reference(tm, poses, direction, MAX_DIST)
        err = np.abs(out[:, layer] - ref)[~ambiguous]
        assert err.max() < TOL, f"layer {layer}: max error {err.max():.2e} m"
    assert np.mean(out[:, 0] > -MAX_DIST) > 0.5  # most floor rays hit, so the comparison means something


@pytest.mark.parametrize("device", DEVICES)
def test_height_scan_in_closed_tube_never_reports_ceiling(device):
    """Inside a closed circle tube the floor layer equals axis_z - sqrt(r^2 - y^2) - base_z, never the roof."""
    rng = np.random.default_rng(11)
    n = 32
    px, py = np.linspace(-0.5, 0.5, 12), np.linspace(-0.2, 0.2, 9)  # |y| stays < 0.33 m < r with these poses
    poses = random_poses(rng, n, [-1.5, -0.05, 0.2], [1.5, 0.05, 0.7], max_roll=0.4, max_pitch=0.4, max_yaw=0.15)
    mesh = to_warp_mesh(tube_mesh(), device)
    # A ray long enough to cross the whole tube: a wrongly aimed ray would find the ceiling.
    scan = HeightScanner(mesh, n, px, py, device=device, max_dist=2.0, layers=("floor", "ceiling"))
    out = scan.update(body_q_array(poses, device)).numpy().reshape(n, 2, -1)
    y = yaw_grid_origins(poses, px, py)[..., 1]
    half = np.sqrt(TUBE_RADIUS**2 - y**2)
    base_z = poses[:, 2:3]
    np.testing.assert_allclose(out[:, 0], TUBE_AXIS_Z - half - base_z, atol=TOL)
    np.testing.assert_allclose(out[:, 1], TUBE_AXIS_Z + half - base_z, atol=TOL)
    assert np.all(out[:, 0] < 0.0) and np.all(out[:, 1] > 0.0)


@pytest.mark.parametrize("device", DEVICES)
def test_height_scan_grid_turns_with_yaw_only(device):
    """Worked by hand: yaw 90 deg maps base forward to world +y and base left to world -x; tilt changes nothing."""
    step = trimesh.creation.box(extents=(1.0, 0.8, 0.1))  # top at z = 0.1 over x in [0, 1], y in [0.2, 1]
    step.apply_translation([0.5, 0.6, 0.05])
    mesh = to_warp_mesh(step, device)
    px, py = [-0.3, 0.3, 0.5], [-0.1, 0.1]
    expected = np.array([[-0.5, -0.5], [-0.4, -0.5], [-0.4, -0.5]])  # (x, y): base at z = 0.5, ground z = 0
    quats = [quat_from_rpy(0.0, 0.0, np.pi / 2), quat_from_rpy(0.3, -0.25, np.pi / 2)]
    poses = [[0.0, 0.0, 0.5, *q] for q in quats]
    scan = HeightScanner(mesh, 2, px, py, device=device, ground_z=0.0, max_dist=1.0)
    out = scan.update(body_q_array(poses, device)).numpy().reshape(2, 3, 2)
    np.testing.assert_allclose(out[0], expected, atol=1e-5)
    np.testing.assert_allclose(out[1], expected, atol=1e-5)


@pytest.mark.parametrize("device", DEVICES)
def test_height_scan_ground_plane_without_mesh_and_body_stride(device):
    """With mesh=None the floor is ground_z - base_z, the roof a miss; the base is body 0 of each world."""
    poses = [[0.0, 0.0, 0.3, 0, 0, 0, 1], [5.0, -2.0, 0.45, *quat_from_rpy(0.2, 0.1, 1.0)]]
    scan = HeightScanner(None, 2, [0.0, 0.5], [0.0], device=device, ground_z=-0.1, max_dist=1.0,
                         layers=("floor", "ceiling"), bodies_per_world=13)
    out = scan.update(body_q_array(poses, device, bodies_per_world=13)).numpy()
    np.testing.assert_allclose(out[:, :2], [[-0.4, -0.4], [-0.55, -0.55]], atol=1e-6)
    np.testing.assert_allclose(out[:, 2:], scan.miss_values["ceiling"], atol=1e-6)
    assert scan.miss_values == {"floor": -1.0, "ceiling": 1.0}


def test_height_scan_accepts_mesh_id():
    """A wp.Mesh id (the caller keeps the mesh alive) gives the same scan as the wp.Mesh itself."""
    tm, poses = _scene_and_poses("room", np.random.default_rng(2))
    mesh = to_warp_mesh(tm, "cpu")
    by_mesh = HeightScanner(mesh, NUM_ENVS, [0.0, 0.2], [0.0], device="cpu").update(body_q_array(poses, "cpu"))
    by_id = HeightScanner(mesh.id, NUM_ENVS, [0.0, 0.2], [0.0], device="cpu").update(body_q_array(poses, "cpu"))
    np.testing.assert_array_equal(by_mesh.numpy(), by_id.numpy())


@pytest.mark.parametrize("device", DEVICES)
def test_height_scan_torch_view_is_zero_copy_and_refilled(device):
    """The torch view shares memory with the Warp output, which a captured update() refills in place."""
    scan = HeightScanner(None, 1, [0.0], [0.0], device=device, ground_z=0.0)
    view = scan.heights_torch
    assert view.data_ptr() == scan.heights.ptr and tuple(view.shape) == (1, 1)
    body_q = body_q_array([[0, 0, 0.3, 0, 0, 0, 1]], device)
    scan.update(body_q)
    assert abs(float(view[0, 0]) + 0.3) < 1e-6
    with wp.ScopedCapture(device=device) as capture:  # the step must be graph-capturable
        scan.update(body_q)
    body_q.assign(body_q_array([[0, 0, 0.6, 0, 0, 0, 1]], device))
    wp.capture_launch(capture.graph)
    wp.synchronize_device(device)
    assert abs(float(view[0, 0]) + 0.6) < 1e-6


def test_height_scan_offset_and_miss_values():
    """A start offset shifts the origin up: the floor reads offset - t and misses read offset - max_dist."""
    scan = HeightScanner(None, 1, [0.0], [0.0], device="cpu", ground_z=-5.0, max_dist=1.0, ray_start_offset=0.05)
    out = scan.update(body_q_array([[0, 0, 0.3, 0, 0, 0, 1]], "cpu")).numpy()
    assert abs(out[0, 0] - (0.05 - 1.0)) < 1e-6 and scan.miss_values["floor"] == pytest.approx(-0.95)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(num_envs=0), "num_envs"),
        (dict(num_envs=2.5), "num_envs"),
        (dict(points_x=[[0.0, 1.0]]), "points_x"),
        (dict(points_y=[]), "points_y"),
        (dict(points_y=[0.0, np.nan]), "points_y"),
        (dict(max_dist=0.0), "max_dist"),
        (dict(layers=("floor", "roof")), "layers"),
        (dict(layers=("floor", "floor")), "layers"),
        (dict(ground_z=None), "nothing to hit"),
        (dict(mesh="tunnel"), "mesh"),
        (dict(base_body_index=3, bodies_per_world=2), "base_body_index"),
        (dict(device="tpu"), "device"),
    ],
)
def test_height_scan_rejects_bad_arguments(kwargs, name):
    """Bad constructor arguments raise ValueError naming the value."""
    args = dict(mesh=None, num_envs=2, points_x=[0.0], points_y=[0.0], device="cpu", ground_z=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        HeightScanner(**args)


def test_height_scan_rejects_bad_body_q():
    """Wrong dtype, dimensionality or length of body_q raise ValueError naming body_q."""
    scan = HeightScanner(None, 2, [0.0], [0.0], device="cpu", ground_z=0.0, bodies_per_world=2)
    bad = [
        wp.zeros(4, dtype=wp.float32, device="cpu"),
        wp.zeros((4, 1), dtype=wp.transform, device="cpu"),
        wp.zeros(3, dtype=wp.transform, device="cpu"),
        np.zeros((4, 7), dtype=np.float32),
    ]
    for body_q in bad:
        with pytest.raises(ValueError, match="body_q"):
            scan.update(body_q)


@pytest.mark.parametrize("device", DEVICES)
def test_height_scan_reads_the_exit_apron(device):
    """A base 0.125 m before a course's exit (no ray grazes the tube's open end): every scan ray ahead of the exit
    hits the apron (trimesh: the same height), where the tube alone leaves the front rows reading misses
    (CourseOptions.exit_apron)."""
    from squid.tunnels import make_course

    course = make_course("half_circle", band="high", seed=1, num_blocks=3)
    t = course.centerline.tangents[-1]
    yaw = np.arctan2(t[1], t[0])
    base = course.exit - 0.125 * np.array([np.cos(yaw), np.sin(yaw), 0.0]) + [0.0, 0.0, 0.2]
    poses = np.concatenate([base, quat_from_rpy(0.0, 0.0, yaw)])[None]
    ahead = np.repeat(np.asarray(GO2_SCAN_POINTS_X) > 0.15, len(GO2_SCAN_POINTS_Y))  # rays >= 0.075 m past the exit
    for tm, hits_ahead in ((course.sensing_mesh, True), (course.mesh, False)):
        scan = HeightScanner(to_warp_mesh(tm, device), 1, GO2_SCAN_POINTS_X, GO2_SCAN_POINTS_Y, device=device,
                             max_dist=MAX_DIST)
        out = scan.update(body_q_array(poses, device)).numpy().reshape(-1)
        ref, ambiguous = _reference(tm, poses, -1.0, MAX_DIST)
        np.testing.assert_allclose(out[~ambiguous[0]], ref[0][~ambiguous[0]], atol=TOL)
        if hits_ahead:
            np.testing.assert_allclose(out[ahead], -0.2, atol=TOL)  # the apron, level with the exit's floor
        else:
            assert np.all(out[ahead] <= -MAX_DIST + TOL)  # misses: what the experts saw before the apron
