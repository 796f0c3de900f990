"""Check DepthCamera against trimesh ray casts and hand-worked images (z-depth, axes, pitch, roll)."""

import math

import numpy as np
import pytest
import trimesh
import warp as wp
from sensor_test_utils import (
    DEVICES,
    body_q_array,
    box_room,
    first_hit_distance,
    icosphere_scene,
    quat_from_rpy,
    quat_to_matrix,
    random_poses,
    to_warp_mesh,
    tube_mesh,
)

from squid.envs.sensors import GO2_FRONT_CAMERA_POS, DepthCamera

NUM_ENVS = 3
WIDTH, HEIGHT = 64, 48
HFOV_DEG = 87.0
MAX_RANGE = 4.0  # m
TOL = 1.0e-3  # m


def _reference_depth(tm, poses, pitch_down=0.0):
    """Return trimesh optical-axis depth (n, H, W) for the Go2 front camera on each pose (inf on a miss)."""
    f = (WIDTH / 2) / math.tan(math.radians(HFOV_DEG) / 2)
    u = (np.arange(WIDTH) + 0.5 - WIDTH / 2) / f
    v = (HEIGHT / 2 - np.arange(HEIGHT) - 0.5) / f
    # Camera axes = base axes: optical +x, image right -y, image up +z.
    d_cam = np.stack(np.broadcast_arrays(1.0, -u[None, :], v[:, None]), -1).reshape(-1, 3)
    unit_cam = d_cam / np.linalg.norm(d_cam, axis=1, keepdims=True)
    cp, sp = math.cos(pitch_down), math.sin(pitch_down)
    r_pitch = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    out = []
    for pose in poses:
        r = quat_to_matrix(pose[3:]) @ r_pitch
        origin = pose[:3] + quat_to_matrix(pose[3:]) @ np.array(GO2_FRONT_CAMERA_POS)
        dirs = unit_cam @ r.T
        dist = first_hit_distance(tm, np.tile(origin, (len(dirs), 1)), dirs)
        out.append((dist * unit_cam[:, 0]).reshape(HEIGHT, WIDTH))  # ray length -> optical-axis depth
    return np.stack(out)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("scene", ["tube", "room", "spheres"])
def test_depth_matches_trimesh(device, scene):
    """Every hit pixel equals the trimesh cast within 1 mm; misses and far hits read max_range."""
    rng = np.random.default_rng(5)
    if scene == "tube":
        tm, poses = tube_mesh(), random_poses(rng, NUM_ENVS, [-2.0, -0.1, 0.2], [0.0, 0.1, 0.4], max_yaw=0.4)
    elif scene == "room":
        tm, poses = box_room(), random_poses(rng, NUM_ENVS, [-1.0, -0.8, 0.3], [0.8, 0.8, 1.5])
    else:
        tm, poses = icosphere_scene(seed=4), random_poses(rng, NUM_ENVS, [-2.0, -2.0, 0.3], [2.0, 2.0, 1.5])
    pitch = math.radians(10.0)
    cam = DepthCamera(to_warp_mesh(tm, device), NUM_ENVS, WIDTH, HEIGHT, HFOV_DEG, MAX_RANGE,
                      pitch_down_deg=10.0, device=device)
    depth = cam.update(body_q_array(poses, device)).numpy()
    ref = _reference_depth(tm, poses, pitch)
    assert depth.shape == (NUM_ENVS, HEIGHT, WIDTH) and depth.dtype == np.float32
    hit = ref < MAX_RANGE - TOL
    far = ref > MAX_RANGE + TOL
    assert hit.mean() > 0.3, "too few hits for a meaningful comparison"
    err = np.abs(depth - ref)[hit]
    assert err.max() < TOL, f"max depth error {err.max():.2e} m over {hit.sum()} hit pixels"
    np.testing.assert_array_equal(depth[far], np.float32(MAX_RANGE))


@pytest.mark.parametrize("device", DEVICES)
def test_depth_is_along_optical_axis_on_a_facing_wall(device):
    """A wall square to the optical axis gives one depth on every pixel (z-depth, not ray length)."""
    room = box_room(extents=(4.0, 20.0, 20.0), center=(0.0, 0.0, 0.0))  # wall at x = 2 m
    cam = DepthCamera(to_warp_mesh(room, device), 1, hfov_deg=60.0, max_range=5.0, device=device)
    depth = cam.update(body_q_array([[0, 0, 0, 0, 0, 0, 1]], device)).numpy()
    np.testing.assert_allclose(depth, 2.0 - GO2_FRONT_CAMERA_POS[0], atol=1e-5)


@pytest.mark.parametrize("device", DEVICES)
def test_depth_image_axes_pitch_and_roll(device):
    """Hand-worked: ground fills the bottom rows, a box on the base's right (-y) the right columns."""
    box = trimesh.creation.box(extents=(0.4, 0.4, 0.4))
    box.apply_translation([1.5, -0.6, 0.5])
    level = [0.0, 0.0, 0.5, 0, 0, 0, 1]
    rolled = [0.0, 0.0, 0.5, *quat_from_rpy(math.pi / 2, 0.0, 0.0)]  # base +z -> world -y, base -y -> world -z
    cam = DepthCamera(to_warp_mesh(box, device), 2, max_range=3.0, device=device, ground_z=0.0)
    d = cam.update(body_q_array([level, rolled], device)).numpy()
    lvl, rol = d[0] < 3.0, d[1] < 3.0  # hit masks
    left = slice(0, WIDTH // 2)  # the base's left (+y) side, where there is no box
    up = (HEIGHT / 2 - np.arange(HEIGHT) - 0.5) / cam.fy  # image up per row, per unit optical depth
    with np.errstate(divide="ignore"):
        ground = np.where(up < 0.0, (0.5 + GO2_FRONT_CAMERA_POS[2]) / -up, np.inf)  # ground z-depth per row
    expected_left = np.broadcast_to(np.minimum(ground, 3.0)[:, None], (HEIGHT, WIDTH // 2))
    np.testing.assert_allclose(d[0][:, left], expected_left, atol=1e-4)  # ground below the horizon only
    mid = HEIGHT // 2 - 4  # a row above the horizon crosses the box (top at z = 0.7 m) only, on the right
    assert lvl[mid, WIDTH // 2 + 8 :].any() and not lvl[mid, left].any()
    # Rolled 90 deg: image right looks down (ground), the box (+-7.6 deg about the axis) stays near the centre.
    assert rol[:, -1].all() and not rol[:, : WIDTH // 2 - 8].any()
    # Odd image: the centre pixel lies on the optical axis, pitched 30 deg down from h = 0.5 + 0.04297 m.
    cam3 = DepthCamera(None, 1, width=3, height=3, max_range=5.0, pitch_down_deg=30.0, device=device, ground_z=0.0)
    c = cam3.update(body_q_array([level], device)).numpy()[0, 1, 1]
    assert c == pytest.approx((0.5 + GO2_FRONT_CAMERA_POS[2]) / math.sin(math.radians(30.0)), abs=1e-5)


@pytest.mark.parametrize("device", DEVICES)
def test_depth_torch_view_zero_copy_and_graph_capture(device):
    """The torch view aliases the output, and a captured graph (CUDA, or Warp's CPU graphs) refills it."""
    tm = tube_mesh()
    cam = DepthCamera(to_warp_mesh(tm, device), 2, device=device)
    rng = np.random.default_rng(1)
    poses_a = random_poses(rng, 2, [-1, -0.1, 0.2], [0, 0.1, 0.4], max_yaw=0.3)
    poses_b = random_poses(rng, 2, [-1, -0.1, 0.2], [0, 0.1, 0.4], max_yaw=0.3)
    body_q = body_q_array(poses_a, device)
    view = cam.depth_torch
    assert view.data_ptr() == cam.depth.ptr and tuple(view.shape) == (2, HEIGHT, WIDTH)
    cam.update(body_q)  # warm-up: compile and load outside the capture
    expected_b = DepthCamera(to_warp_mesh(tm, device), 2, device=device).update(body_q_array(poses_b, device)).numpy()
    with wp.ScopedCapture(device=device) as capture:
        cam.update(body_q)
    body_q.assign(body_q_array(poses_b, device))
    wp.capture_launch(capture.graph)
    wp.synchronize_device(device)
    np.testing.assert_allclose(view.cpu().numpy(), expected_b, atol=1e-6)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(width=0), "width"),
        (dict(height=-4), "height"),
        (dict(width=64.0), "width"),
        (dict(hfov_deg=0.0), "hfov_deg"),
        (dict(hfov_deg=180.0), "hfov_deg"),
        (dict(hfov_deg=-30.0), "hfov_deg"),
        (dict(max_range=-1.0), "max_range"),
        (dict(num_envs=0), "num_envs"),
        (dict(cam_offset=[0.3, 0.0, 0.0]), "cam_offset"),
        (dict(cam_offset=[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0]), "cam_offset"),
        (dict(ground_z=None), "nothing to hit"),
        (dict(ground_z=float("inf")), "ground_z"),
    ],
)
def test_depth_rejects_bad_arguments(kwargs, name):
    """Bad constructor arguments raise ValueError naming the value."""
    args = dict(mesh=None, num_envs=1, device="cpu", ground_z=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        DepthCamera(**args)


def test_depth_rejects_bad_body_q():
    """Wrong dtype or too few bodies raise ValueError naming body_q."""
    cam = DepthCamera(None, 2, device="cpu", ground_z=0.0)
    for body_q in (wp.zeros(2, dtype=wp.vec3, device="cpu"), wp.zeros(1, dtype=wp.transform, device="cpu")):
        with pytest.raises(ValueError, match="body_q"):
            cam.update(body_q)
