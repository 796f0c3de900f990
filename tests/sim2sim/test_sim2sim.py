"""Sim-to-sim MuJoCo checks: the Go2 model against its URDF, ray-cast sensing against trimesh, a short trial."""

from __future__ import annotations

import json
import math
import os

import mujoco
import numpy as np
import pytest

from squid import SQUID_ROOT_DIR
from squid.sim2sim.course_data import course_data, trial_course
from squid.sim2sim.robot import parse_urdf, urdf_fk
from squid.sim2sim.scene import build_scene
from squid.sim2sim.sensors import DepthCamera, HeightScan, quat_to_mat

CIRCLE_RUN = os.path.join(SQUID_ROOT_DIR, "logs", "squid_circle", "2026-12-13_12-47-08")
STUDENT_RUN = os.path.join(SQUID_ROOT_DIR, "logs", "squid_student", "2026-12-13_15-28-39")
DEFAULT = {"FL_hip_joint": 0.1, "RL_hip_joint": 0.1, "FR_hip_joint": -0.1, "RR_hip_joint": -0.1,
           "FL_thigh_joint": 0.8, "FR_thigh_joint": 0.8, "RL_thigh_joint": 1.0, "RR_thigh_joint": 1.0,
           "FL_calf_joint": -1.5, "FR_calf_joint": -1.5, "RL_calf_joint": -1.5, "RR_calf_joint": -1.5}


@pytest.fixture(scope="module")
def circle():
    return course_data(trial_course("circle", "low", seed=0, col=0))


def test_go2_mass_limits_armature_match_urdf():
    urdf = parse_urdf()
    sc = build_scene()
    m = sc.model
    assert m.nq == 19 and m.nv == 18
    assert math.isclose(float(m.body_mass.sum()), urdf.mass, rel_tol=1e-9)
    assert math.isclose(urdf.mass, 15.021, abs_tol=1e-6)
    for j in urdf.revolute:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        np.testing.assert_allclose(m.jnt_range[jid], [j.lower, j.upper], atol=1e-12)  # radians, not degrees
        assert m.jnt_limited[jid]
        arm = 0.009059 if "calf" in j.name else 0.004026
        assert m.dof_armature[m.jnt_dofadr[jid]] == pytest.approx(arm)
    np.testing.assert_allclose(sc.effort, [23.7, 23.7, 45.43] * 4)


def test_default_pose_feet_match_urdf_forward_kinematics():
    urdf = parse_urdf()
    sc = build_scene()
    m, d = sc.model, mujoco.MjData(sc.model)
    d.qpos[0:3], d.qpos[3:7] = [0.0, 0.0, 0.42], [1.0, 0.0, 0.0, 0.0]
    for name, q in DEFAULT.items():
        d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q
    mujoco.mj_kinematics(m, d)
    fk = urdf_fk(urdf, DEFAULT, (0.0, 0.0, 0.42))
    for foot in ("FL_foot", "FR_foot", "RL_foot", "RR_foot"):
        got = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, foot)]
        np.testing.assert_allclose(got, fk[foot], atol=1e-9)
    # an independent figure: the Go2 stands with its feet about 0.30-0.33 m below the base
    z = np.array([fk[f][2] for f in ("FL_foot", "FR_foot", "RL_foot", "RR_foot")]) - 0.42
    assert np.all((z < -0.28) & (z > -0.36)), z
    # hip pitch axis +y: FL foot lies on the left (+y) and ahead of the RL foot
    assert fk["FL_foot"][1] > 0 and fk["FR_foot"][1] < 0 and fk["FL_foot"][0] > fk["RL_foot"][0]


def _trimesh_first_t(mesh, origins, dirs):
    """Ray parameter of the nearest hit of each ray (directions not normalised), inf on a miss."""
    locs, ray, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=True)
    t = np.full(len(dirs), np.inf)
    par = np.einsum("ij,ij->i", locs - origins[ray], dirs[ray]) / np.einsum("ij,ij->i", dirs[ray], dirs[ray])
    np.minimum.at(t, ray, par)
    return t


def _posed(cd, yaw=0.15, roll=0.05, s=1.4):
    sc = build_scene(cd)
    d = mujoco.MjData(sc.model)
    k = int(np.argmin(np.abs(cd.s - s)))
    d.qpos[0:3] = cd.points[k] + np.array([0.0, 0.02, 0.28])
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.array([roll, 0.0, yaw]), "xyz")
    d.qpos[3:7] = q
    d.qpos[7:] = list(DEFAULT.values())
    mujoco.mj_forward(sc.model, d)
    return sc.model, d


def test_depth_matches_trimesh_ray_cast(circle):
    m, d = _posed(circle)
    cam = DepthCamera(64, 48, 87.0, 3.0, 10.0)
    pos, R = d.qpos[0:3].copy(), quat_to_mat(d.qpos[3:7])
    depth = cam(m, d, pos, R)
    origin, dirs = cam.pose(pos, R)
    ref = np.minimum(_trimesh_first_t(circle.mesh, np.repeat(origin[None], len(dirs), 0), dirs), 3.0).reshape(48, 64)
    assert depth.shape == (48, 64) and np.isfinite(depth).all()
    assert (depth < 3.0).mean() > 0.5  # the tunnel fills most of the image
    err = np.abs(depth - ref)
    assert np.percentile(err, 99) < 0.003 and err.max() < 0.01, (err.max(), np.percentile(err, 99))
    # the project's pinhole model (depth_camera.camera_ray_directions) gives the same camera-frame rays
    from squid.envs.sensors.depth_camera import camera_ray_directions

    np.testing.assert_allclose(cam.dirs_cam.reshape(48, 64, 3), camera_ray_directions(64, 48, 87.0), atol=1e-6)


def test_height_scan_matches_trimesh(circle):
    cfg = json.load(open(os.path.join(CIRCLE_RUN, "config.json")))["env_cfg"]["height_scan"]
    m, d = _posed(circle)
    hs = HeightScan(cfg["points_x"], cfg["points_y"], cfg["max_dist"])
    pos, R = d.qpos[0:3].copy(), quat_to_mat(d.qpos[3:7])
    h = hs(m, d, pos, R)
    yaw = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    o = np.stack([pos[0] + c * hs.points[:, 0] - s * hs.points[:, 1], pos[1] + s * hs.points[:, 0] + c * hs.points[:, 1],
                  np.full(len(hs.points), pos[2])], axis=1)
    t = np.minimum(_trimesh_first_t(circle.mesh, o, np.tile([0.0, 0.0, -1.0], (len(o), 1))), cfg["max_dist"])
    assert len(h) == 108
    np.testing.assert_allclose(h, -t, atol=2e-3)


@pytest.mark.parametrize("run", [CIRCLE_RUN, STUDENT_RUN])
def test_short_trial_finite_metrics(run):
    from squid.sim2sim.evaluate import protocol_env_cfg, run_trials, summary, trial_specs
    from squid.sim2sim.policy import load_exported

    policy, config = load_exported(run)
    env_cfg = protocol_env_cfg(config)
    specs = trial_specs(env_cfg, "circle", "low", trials=1, seed=0)
    trials = run_trials(policy, env_cfg, specs, max_steps=50, verbose=False)
    row = summary(trials)
    assert row["trials"] == 1 and int(trials["steps"][0]) <= 50
    for k in ("collisions_per_m", "energy_per_m", "covered_fraction"):
        assert np.isfinite(row[k]), (k, row[k])
    assert trials["energy"][0] > 0 and trials["progress"][0] >= trials["start"][0]


def test_cli_reruns_some_trials_with_one_factor_changed():
    import importlib.util

    spec = importlib.util.spec_from_file_location("sim2sim_cli", os.path.join(SQUID_ROOT_DIR, "squid", "scripts", "sim2sim.py"))
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    base = ["--load_run", CIRCLE_RUN, "--tunnel", "circle", "--trials", "4", "--max_steps", "3"]
    ref = cli.main(base + ["--only", "3"])["trials"]
    out = cli.main(base + ["--only", "3", "--friction", "0.8", "--noise_seed", "5"])["trials"]
    assert list(ref["trial"]) == list(out["trial"]) == [3] and list(out["col"]) == [3]
    assert out["friction"][0] == 0.8 and ref["friction"][0] != 0.8
    assert out["speed"][0] == ref["speed"][0] and out["added_mass"][0] == ref["added_mass"][0]
    with pytest.raises(SystemExit):
        cli.main(base + ["--only", "4"])
