"""TunnelRobot in Newton on the CPU: hollow tunnels hold the robot, sensors match trimesh, labels, success.

One small circle-class env (2 rows x 1 course of 2 blocks) is built per module; the class-label test builds a
tiny mixed grid. References are independent of the env: trimesh ray casts and the course's own geometry.
"""

import numpy as np
import pytest
import torch
import warp as wp
from tunnel_helpers import small_tunnel_cfg

from squid.tunnels import TUNNEL_CLASSES

@pytest.fixture(scope="module")
def env():
    """A 2-env squid_circle env on the CPU."""
    from squid.envs.squid.tunnel_robot import TunnelRobot

    return TunnelRobot(small_tunnel_cfg("squid_circle"))


def _base_poses(env) -> np.ndarray:
    """Return the base transforms (N, 7) [x y z qx qy qz qw] of every world."""
    bq = env.scene.state_0.body_q.numpy().reshape(env.num_envs, env.scene.bodies_per_world, 7)
    return bq[:, 0]


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by the xyzw quaternion q (4,)."""
    x, y, z, w = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return v @ r.T


def test_robot_stays_inside_a_closed_circle_tunnel(env):
    """After 2 s of stepping every body is inside the circle's radius and only touches tunnel shapes."""
    env.reset_idx(torch.ones(env.num_envs, dtype=torch.bool))
    for _ in range(100):  # 2 s at 50 Hz
        env.step(torch.zeros(env.num_envs, env.num_actions))
    bq = env.scene.state_0.body_q.numpy().reshape(env.num_envs, env.scene.bodies_per_world, 7)
    for i in range(env.num_envs):
        row, col = int(env.levels[i]), int(env.cols[i])
        course = env.terrain.grid.courses[row][col]
        offset = env.terrain.grid.origins[row, col] - course.entry
        cl = course.centerline
        s = np.linspace(0.0, course.length, 2000)  # dense: the stored centerline has one point per 0.5 m or so
        pts, tangents = cl.sample(s)
        pts = pts + offset
        up = np.stack([np.interp(s, cl.s, cl.up[:, k]) for k in range(3)], axis=1)
        up /= np.linalg.norm(up, axis=1, keepdims=True)
        radius = max(p["radius"] for p in course.params if "radius" in p)
        for b in range(env.scene.bodies_per_world):
            p = bq[i, b, :3]
            k = np.argmin(np.linalg.norm(pts - p, axis=1))
            rel = p - (pts[k] + up[k] * radius)  # circle centre sits one radius above the floor
            radial = rel - np.dot(rel, tangents[k]) * tangents[k]
            assert np.linalg.norm(radial) < radius, f"env {i} body {env.scene.body_names[b]} left the tunnel"
    c = env.scene.contacts
    n = int(c.rigid_contact_count.numpy()[0])
    shape_body = env.scene.model.shape_body.numpy()
    a, b = c.rigid_contact_shape0.numpy()[:n], c.rigid_contact_shape1.numpy()[:n]
    other = np.where(shape_body[a] >= 0, b, a)
    assert n > 0 and np.all(shape_body[other] < 0), "contacts must be robot vs static tunnel panels only"


def test_depth_matches_trimesh_ray_casts(env):
    """Depth along the optical axis equals trimesh casts of the same course mesh and camera pose (1 mm)."""
    env.step(torch.zeros(env.num_envs, env.num_actions))
    cam = env.depth_camera
    depth = cam.depth.numpy()
    mesh = env.terrain.mesh_trimesh
    for i, pose in enumerate(_base_poses(env)):
        x_cam = wp.transform_multiply(wp.transform(wp.vec3(*pose[:3]), wp.quat(*pose[3:])), cam.cam_offset)
        origin = np.array(wp.transform_get_translation(x_cam))
        q = np.array(wp.transform_get_rotation(x_cam))
        dirs = _rotate(q, cam.ray_dirs_camera.reshape(-1, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)  # the camera stores rays with unit optical component
        axis = _rotate(q, np.array([1.0, 0.0, 0.0]))
        loc, ray, _ = mesh.ray.intersects_location(np.repeat(origin[None], len(dirs), 0), dirs, multiple_hits=True)
        ref = np.full(len(dirs), np.inf)
        np.minimum.at(ref, ray, np.linalg.norm(loc - origin, axis=1))
        ref = ref * (dirs @ axis)
        hit = ref < cam.max_range - 1e-3
        assert hit.mean() > 0.5, "a camera inside a tunnel sees walls in most pixels"
        np.testing.assert_allclose(depth[i].ravel()[hit], ref[hit], atol=1e-3)


def test_height_scan_matches_trimesh_downward_casts(env):
    """Each floor value equals (first hit below the point, from the base height) - base z."""
    scan = env.height_scanner
    heights = scan.heights.numpy()
    mesh = env.terrain.mesh_trimesh
    for i, pose in enumerate(_base_poses(env)):
        fwd = _rotate(pose[3:], np.array([1.0, 0.0, 0.0]))
        yaw = np.arctan2(fwd[1], fwd[0])
        c, s = np.cos(yaw), np.sin(yaw)
        pts = scan.points_base
        xy = pose[:2] + np.stack([c * pts[:, 0] - s * pts[:, 1], s * pts[:, 0] + c * pts[:, 1]], axis=1)
        origins = np.column_stack([xy, np.full(len(xy), pose[2])])
        loc, ray, _ = mesh.ray.intersects_location(origins, np.tile([0.0, 0.0, -1.0], (len(xy), 1)), multiple_hits=True)
        ref = np.full(len(xy), -scan.max_dist)
        drop = origins[ray, 2] - loc[:, 2]
        ok = drop <= scan.max_dist
        best = np.full(len(xy), np.inf)
        np.minimum.at(best, ray[ok], drop[ok])
        ref[np.isfinite(best)] = -best[np.isfinite(best)]
        np.testing.assert_allclose(heights[i], ref, atol=1e-3)


def test_collision_counter_sees_a_forced_wall_contact_and_not_the_feet(env):
    """Standing on the floor counts no collisions; a base pushed into the wall counts at least one."""
    env.reset_idx(torch.ones(env.num_envs, dtype=torch.bool))
    for _ in range(30):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    assert env.foot_contact.any(), "the feet should rest on the tunnel floor"
    standing = env._reward_collision().clone()
    settling = float(env.collision_count[0])  # events while the robot settled after its spawn
    # lift env 0 so that its base presses into the ceiling of the circle
    env.joint_q[0, 2] += env.ceiling_clearance[0] - 0.02
    env.scene.reset_worlds(wp.from_torch(torch.tensor([True] + [False] * (env.num_envs - 1))))
    _, _, dones, _ = env.step(torch.zeros(env.num_envs, env.num_actions))
    assert float(standing.sum()) == 0.0
    pressed = float(env._reward_collision()[0])
    assert pressed >= 1.0
    # the hard ceiling contact ends the episode; its metric counts the touch as events (one per shape that
    # began touching), not once per step held
    assert bool(dones[0])
    events = float(env.metrics.last["collisions_per_m"][0] * torch.clamp(env.metrics.last["distance"][0], min=1e-3))
    assert 1.0 <= round(events - settling, 3) <= pressed


def test_restored_curriculum_state_respawns_robots_on_their_courses(env):
    """set_state (resume) moves every robot to the entry of its restored course: no instant success."""
    env.reset_idx(torch.ones(env.num_envs, dtype=torch.bool))
    for _ in range(3):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    state = env.get_state()
    state["levels"] = (state["levels"] + 1) % env.terrain.num_rows  # other rows than the robots stand on
    env.set_state(state)
    torch.testing.assert_close(env.levels.cpu(), state["levels"])
    spawn = env.spawn_cells["point"][env.levels, env.cols]
    torch.testing.assert_close(env.base_pos[:, :2], spawn[:, :2], atol=1e-3, rtol=0)
    _, _, dones, _ = env.step(torch.zeros(env.num_envs, env.num_actions))
    assert float(env.progress.max()) < 0.5
    assert not bool(env.success_buf.any())


def test_success_when_the_base_reaches_the_exit(env):
    """Teleporting a robot to the course exit ends its episode as a success (a truncation, not a failure)."""
    env.reset_idx(torch.ones(env.num_envs, dtype=torch.bool))
    env.step(torch.zeros(env.num_envs, env.num_actions))
    row, col = int(env.levels[0]), int(env.cols[0])
    end = env.terrain.cl_points[row, col, -3]
    env.joint_q[0, 0:2] = end[0:2]
    env.joint_q[0, 2] = env.terrain.cl_floor[row, col, -3] + 0.3
    env.scene.reset_worlds(wp.from_torch(torch.tensor([True] + [False] * (env.num_envs - 1))))
    _, _, dones, extras = env.step(torch.zeros(env.num_envs, env.num_actions))
    assert bool(dones[0]) and bool(extras["time_outs"][0])
    assert float(env.metrics.last["success"][0]) == 1.0
    assert not bool(dones[1])


def test_energy_buffer_sums_abs_torque_dt(env):
    """energy_buf grows by exactly sum_j |tau| dt of each policy step's substeps (Eq. 2's numerator)."""
    env.reset_idx(torch.ones(env.num_envs, dtype=torch.bool))
    before = env.energy_buf.clone()
    env.step(0.2 * torch.ones(env.num_envs, env.num_actions))
    step_energy = env.abs_torque_dt.sum(dim=-1)
    assert torch.all(step_energy > 0)
    torch.testing.assert_close(env.energy_buf - before, step_energy)


def test_observation_groups_have_the_documented_shapes(env):
    """policy/critic/student are flat, depth is (N, 1, 48, 64), tunnel_class is (N, 1) int64."""
    obs = env.get_observations()
    assert obs["policy"].shape == (env.num_envs, 48 + 108 + 8)
    assert obs["student"].shape == (env.num_envs, 45)
    assert obs["depth"].shape == (env.num_envs, 1, 48, 64)
    assert obs["tunnel_class"].dtype == torch.int64
    assert torch.all(obs["tunnel_class"] == TUNNEL_CLASSES.index("circle"))


def test_class_labels_match_the_courses_in_a_mixed_grid():
    """In squid_mixed each env's tunnel_class equals the class of the course it was spawned in."""
    from squid.envs.squid.tunnel_robot import TunnelRobot

    cfg = small_tunnel_cfg("squid_mixed", num_envs=4, num_cols=4)
    cfg.depth.enable = False
    env = TunnelRobot(cfg)
    labels = env.get_observations()["tunnel_class"].squeeze(-1)
    for i in range(env.num_envs):
        course = env.terrain.grid.courses[int(env.levels[i])][int(env.cols[i])]
        assert TUNNEL_CLASSES[int(labels[i])] == course.tunnel_class
    assert sorted(TUNNEL_CLASSES[int(c)] for c in labels) == sorted(TUNNEL_CLASSES)
    # the triangle's calves cost no collision reward (rewards.collision_ignore_by_class); every other class keeps them
    calf = torch.tensor(["calf" in lbl.split("/")[-1] for lbl in env.scene.shape_body_labels])
    assert calf.any()
    for i in range(env.num_envs):
        rewarded = env.rewarded_collision_shapes[i].cpu()
        is_triangle = TUNNEL_CLASSES[int(labels[i])] == "triangle"
        assert not rewarded[calf].any() if is_triangle else torch.equal(rewarded, env.penalised_shapes.cpu())
    # a checkpoint of the grid's narrower past (2 columns, as the runs resumed after num_cols grew 8 -> 32):
    # its rows are restored (clamped to the grid), the envs keep their own columns and with them every class
    own = env.cols.clone()
    env.set_state({"levels": torch.tensor([1, 7, 0, 1]), "cols": torch.tensor([0, 1, 0, 1])})
    torch.testing.assert_close(env.cols, own)
    torch.testing.assert_close(env.levels.cpu(), torch.tensor([1, 1, 0, 1]))
    labels = env.get_observations()["tunnel_class"].squeeze(-1)
    assert sorted(TUNNEL_CLASSES[int(c)] for c in labels) == sorted(TUNNEL_CLASSES)


def test_spawn_rolls_to_a_floor_tilted_across_the_tunnel():
    """In the 40-degree real-world triangle the robot spawns rolled to the line joining its two footholds.

    The spawn is inside the scenario's own section (``scenario_approach=False``), where its ceiling also lowers
    the spawn height; with the approach the robot spawns in the larger approach section of the same tilt.

    The footholds +-0.19 m either side of the centreline lie on the 40-degree edge and on the 20-degree edge that
    meets it at the lowest vertex, so the roll is measured independently with trimesh casts at the spawn point.
    """
    from squid.envs.squid.tunnel_robot import TunnelRobot

    cfg = small_tunnel_cfg("squid_triangle", num_envs=1, scenario="real_triangle", num_rows=1, num_blocks=3,
                           scenario_approach=False)
    cfg.depth.enable = False
    env = TunnelRobot(cfg)
    course = env.terrain.grid.courses[0][0]
    offset = env.terrain.grid.origins[0, 0] - course.entry
    _, t = course.centerline.sample(cfg.tunnel.spawn_s)
    left = np.array([-t[0, 1], t[0, 0], 0.0]) / np.linalg.norm(t[0, :2])
    walk = env.env_origins[0].numpy() - offset  # the walkway point the robot spawns over
    # the walkway's offsets lie on a 12.5 mm grid and this one is 0.05 m, which float32 origins put either side of
    # 0.05: the bound allows that rounding (1e-6 m) and no more
    assert 0.05 - 1e-6 < float(np.dot(walk, left)) < 0.25, "the walkway sits on the middle of the tilted floor edge"
    mid = 0.5 * np.interp(cfg.tunnel.spawn_s, course.centerline.s, course.ceiling_height)
    origins = np.stack([walk + 0.19 * left, walk - 0.19 * left])
    origins[:, 2] = mid
    loc, ray, _ = course.mesh.ray.intersects_location(origins, np.tile([0.0, 0.0, -1.0], (2, 1)))
    z = [max(loc[ray == k, 2]) for k in (0, 1)]
    expected = np.arctan2(z[0] - z[1], 0.38)
    assert abs(expected) > np.deg2rad(15.0), "the floor under the feet is clearly tilted"
    assert abs(float(env.spawn_roll[0]) - expected) < 0.03
    gravity_y = float(env.projected_gravity[0, 1])
    assert abs(gravity_y + np.sin(expected)) < 0.05, "the base is rolled at spawn (left side up: g_y = -sin roll)"
    # the spawn height is measured over the mid-stance floor (between the footholds, or the centre floor if
    # higher), not over the higher foothold, which lies ~0.09 m above it here: measured from that one the Go2
    # spawned 0.11 m above its floor with its feet in the floor and stood still (docs/RESULTS.md, session 16)
    up = walk.copy()
    up[2] = mid
    loc, _, _ = course.mesh.ray.intersects_location(up[None], np.array([[0.0, 0.0, 1.0]]))
    centre = np.interp(cfg.tunnel.spawn_s, course.centerline.s, course.floor_height)
    floor_mid = max(centre, 0.5 * (z[0] + z[1]))
    room = min(loc[:, 2]) - floor_mid
    assert room - 0.08 < cfg.tunnel.spawn_height, "the ceiling lowers this spawn (the case the rule is for)"
    assert abs(float(env.spawn_height[0]) - (room - 0.08)) < 0.01
    # the MuJoCo sim-to-sim check places its robot with its own mirror of the spawn (trimesh casts): the same
    # base pose relative to the course entry
    from squid.sim2sim.course_data import course_data

    mirror = course_data(course).spawn(cfg.tunnel.spawn_s, cfg.tunnel.spawn_height)
    base = env.base_pos[0].numpy() - (env.terrain.grid.origins[0, 0] - course.entry) - course.entry
    np.testing.assert_allclose(mirror["pos"], base, atol=0.01)
    for _ in range(10):
        env.step(torch.zeros(1, env.num_actions))
    assert torch.isfinite(env.base_pos).all()
    assert float(env.lateral_error[0]) < 0.3, "the robot stays inside the tilted triangle after spawning"


def test_progress_reward_pays_only_new_ground(env):
    """The progress term is the new best progress per second: (s - best) / dt, 0 behind the best, capped at 2 m/s."""
    env.reset_idx(torch.ones(env.num_envs, dtype=torch.bool))
    env.step(torch.zeros(env.num_envs, env.num_actions))
    # s of the nearest centreline point, found here with numpy from the course's own samples
    pts = env.terrain.cl_points[env.levels, env.cols].cpu().numpy()
    base = env.base_pos.cpu().numpy()
    nearest = np.argmin(((pts - base[:, None]) ** 2).sum(-1), axis=1)
    s_here = env.terrain.cl_s[env.levels, env.cols].cpu().numpy()[np.arange(env.num_envs), nearest]
    dt = env.step_dt
    env.progress = torch.tensor(s_here - np.array([0.01, -1.0]), dtype=torch.float32)  # 1 cm behind, 1 m ahead
    env._refresh_state()
    torch.testing.assert_close(env._reward_progress(), torch.tensor([0.01 / dt, 0.0]), atol=1e-4, rtol=1e-4)
    env.progress = torch.tensor(s_here - 0.5, dtype=torch.float32)  # a jump of 0.5 m in one step: capped
    env._refresh_state()
    torch.testing.assert_close(env._reward_progress(), torch.tensor([2.0, 2.0]))
    assert "progress" in env.reward_scales


def test_a_nonfinite_action_resets_only_its_env_and_is_counted(env):
    """A NaN action is replaced by the default pose, that env is reset as a failure and counted; others go on."""
    env.reset_idx(torch.ones(env.num_envs, dtype=torch.bool))
    env.step(torch.zeros(env.num_envs, env.num_actions))
    before = int(env.nonfinite_action_count)
    actions = torch.zeros(env.num_envs, env.num_actions)
    actions[0, 3] = float("nan")
    obs, rew, dones, extras = env.step(actions)
    assert bool(dones[0]) and not bool(dones[1]) and not bool(extras["time_outs"][0])
    assert int(env.nonfinite_action_count) == before + 1
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(rew).all()
    assert torch.isfinite(env.joint_q).all()


def test_curriculum_state_of_another_env_count_is_remapped(env):
    """A checkpoint of 3 envs restored into 2: env i takes saved env i mod 3's row (not silently dropped)."""
    state = {"levels": torch.tensor([1, 0, 1]), "cols": torch.tensor([0, 0, 0])}
    env.set_state(state)
    torch.testing.assert_close(env.levels.cpu(), torch.tensor([1, 0]))
    env.set_state({"levels": torch.tensor([0]), "cols": torch.tensor([0])})
    torch.testing.assert_close(env.levels.cpu(), torch.tensor([0, 0]))
