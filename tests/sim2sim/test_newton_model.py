"""The MuJoCo Go2 of ``squid/sim2sim`` against the Newton model the env builds (issue 19).

The Newton side is ``NewtonScene`` itself (one world on the CPU, no stepping), built from a committed run's
config as ``LeggedRobot`` builds it: URDF import, armature, default joint angles and spawn pose written into
the model. The MuJoCo side is ``build_scene`` with the same run's asset and sim sections. Compared body by body,
joint by joint and collider by collider: masses, centres of mass and inertia tensors; joint limits, effort
limits and armature; and forward kinematics (bodies, feet, every collider's pose and size) from the same default
joint angles with the base at the spawn pose and at a tilted, yawed pose, within 1 mm (they agree to 2e-7 m;
a 0.01 rad error in one thigh angle moves its foot by 2-3 mm).
"""

from __future__ import annotations

import json
import os

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from squid import SQUID_ROOT_DIR
from squid.sim2sim.scene import build_scene

RUN = os.path.join(SQUID_ROOT_DIR, "logs", "squid_circle", "2026-12-13_12-47-08")
FEET = ("FL_foot", "FR_foot", "RL_foot", "RR_foot")
TOL_M = 1e-3  # positions [m]
# a second base pose (position, xyzw quaternion): away from the origin, yawed, rolled and pitched
POSE = (np.array([1.3, -0.4, 0.36]), Rotation.from_euler("xyz", [0.12, -0.07, 0.8]).as_quat())


@pytest.fixture(scope="module")
def engines():
    import warp as wp

    wp.config.quiet = True
    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg
    from squid.envs.base.newton_scene import NewtonScene
    from squid.utils.config import update_class_from_dict

    run = json.load(open(os.path.join(RUN, "config.json")))["env_cfg"]
    cfg = TunnelRobotCfg()
    update_class_from_dict(cfg, {k: run[k] for k in ("asset", "init_state", "control", "sim")})
    cfg.sim.device, cfg.sim.use_cuda_graph = "cpu", False
    ns = NewtonScene(cfg, 1, "cpu")
    sc = build_scene(None, run["asset"], run["sim"])
    return ns, sc, run


def _mj_id(m, kind, name):
    i = mujoco.mj_name2id(m, kind, name)
    assert i >= 0, name
    return i


def _newton_bodies(ns):
    return list(ns.body_names)  # template order: the model's body indices in world 0


def test_same_bodies_masses_inertias(engines):
    ns, sc, _ = engines
    m = sc.model
    names = _newton_bodies(ns)
    assert sorted(names) == sorted(m.body(i).name for i in range(1, m.nbody))  # body 0 is MuJoCo's world
    mass, com, inertia = ns.model.body_mass.numpy(), ns.model.body_com.numpy(), ns.model.body_inertia.numpy()
    for i, name in enumerate(names):
        b = _mj_id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        assert m.body_mass[b] == pytest.approx(float(mass[i]), rel=1e-6), name
        np.testing.assert_allclose(m.body_ipos[b], com[i], atol=1e-6, err_msg=name)
        w, x, y, z = m.body_iquat[b]
        R = Rotation.from_quat([x, y, z, w]).as_matrix()
        np.testing.assert_allclose(R @ np.diag(m.body_inertia[b]) @ R.T, inertia[i], atol=1e-7, rtol=1e-5, err_msg=name)
    assert sc.robot_mass == pytest.approx(ns.robot_mass, rel=1e-6)
    assert sc.robot_mass == pytest.approx(15.021, abs=1e-3)


def test_same_joints_limits_efforts_armature(engines):
    ns, sc, _ = engines
    m, nm = sc.model, ns.model
    assert sc.dof_names == ns.dof_names  # the policy's action order is the same in both engines
    lo, hi = nm.joint_limit_lower.numpy(), nm.joint_limit_upper.numpy()
    arm, eff = nm.joint_armature.numpy(), nm.joint_effort_limit.numpy()
    np.testing.assert_allclose(sc.effort, ns.torque_limit_np, rtol=1e-6)
    for k, name in enumerate(ns.dof_names):
        d = 6 + k  # Newton: the free joint's 6 DoFs first, then the hinges in DOF order
        j = _mj_id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and m.jnt_limited[j], name
        np.testing.assert_allclose(m.jnt_range[j], [lo[d], hi[d]], atol=1e-6, err_msg=name)
        np.testing.assert_allclose([sc.lower[k], sc.upper[k]], [lo[d], hi[d]], atol=1e-6, err_msg=name)
        assert m.dof_armature[m.jnt_dofadr[j]] == pytest.approx(float(arm[d]), rel=1e-6), name
        assert sc.effort[k] == pytest.approx(float(eff[d]), rel=1e-6), name
        assert abs(m.dof_damping[m.jnt_dofadr[j]]) == 0.0 and abs(m.dof_frictionloss[m.jnt_dofadr[j]]) == 0.0


def _newton_fk(ns, pos=None, quat_xyzw=None):
    """Body poses (n, 7: xyz, xyzw) of Newton's eval_fk from the model's joint_q (the env's default pose),
    the base optionally moved to ``pos`` / ``quat_xyzw``."""
    import newton
    import warp as wp

    q = ns.model.joint_q.numpy().copy()
    if pos is not None:
        q[0:3], q[3:7] = pos, quat_xyzw
    state = ns.model.state()
    newton.eval_fk(ns.model, wp.array(q, dtype=float, device=ns.model.device), ns.model.joint_qd, state)
    return q, state.body_q.numpy().astype(float)


def _mujoco_fk(sc, run, pos, quat_xyzw):
    m = sc.model
    d = mujoco.MjData(m)
    x, y, z, w = quat_xyzw
    d.qpos[0:3], d.qpos[3:7] = pos, [w, x, y, z]
    for name, v in run["init_state"]["default_joint_angles"].items():
        d.qpos[m.jnt_qposadr[_mj_id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = v
    mujoco.mj_kinematics(m, d)
    return d


@pytest.mark.parametrize("pose", ["spawn", "moved"])
def test_default_pose_forward_kinematics_agree(engines, pose):
    ns, sc, run = engines
    m = sc.model
    if pose == "spawn":  # the model's own joint_q: init_state pos / rot and the default angles NewtonScene writes
        q, body_q = _newton_fk(ns)
    else:
        q, body_q = _newton_fk(ns, *POSE)
    np.testing.assert_allclose(q[7:], [run["init_state"]["default_joint_angles"][n] for n in ns.dof_names], atol=1e-7)
    d = _mujoco_fk(sc, run, q[0:3], q[3:7])
    names = _newton_bodies(ns)
    for i, name in enumerate(names):
        b = _mj_id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        np.testing.assert_allclose(d.xpos[b], body_q[i, :3], atol=TOL_M, err_msg=name)
        R_newton = Rotation.from_quat(body_q[i, 3:]).as_matrix()
        np.testing.assert_allclose(d.xmat[b].reshape(3, 3), R_newton, atol=1e-5, err_msg=name)
    feet = np.array([d.xpos[_mj_id(m, mujoco.mjtObj.mjOBJ_BODY, f)] for f in FEET])
    feet_newton = np.array([body_q[names.index(f), :3] for f in FEET])
    assert np.abs(feet - feet_newton).max() < TOL_M, np.abs(feet - feet_newton).max()
    # not vacuous: the feet stand 0.28-0.36 m below the base along its own z axis
    R0 = Rotation.from_quat(q[3:7]).as_matrix()
    below = (feet - q[0:3]) @ R0[:, 2]
    assert np.all((below < -0.28) & (below > -0.36)), below


@pytest.mark.parametrize("pose", ["spawn", "moved"])
def test_colliders_agree_in_pose_type_and_size(engines, pose):
    """Every robot shape of the Newton model (in template order) is the MuJoCo robot geom of the same rank:
    same body, type, size, world position and axis at the default pose."""
    import newton

    ns, sc, run = engines
    m, nm = sc.model, ns.model
    q, body_q = _newton_fk(ns) if pose == "spawn" else _newton_fk(ns, *POSE)
    d = _mujoco_fk(sc, run, q[0:3], q[3:7])
    G = newton.GeoType
    types = {int(G.SPHERE): mujoco.mjtGeom.mjGEOM_SPHERE, int(G.CAPSULE): mujoco.mjtGeom.mjGEOM_CAPSULE,
             int(G.CYLINDER): mujoco.mjtGeom.mjGEOM_CYLINDER, int(G.BOX): mujoco.mjtGeom.mjGEOM_BOX}
    shape_body, shape_tf = nm.shape_body.numpy(), nm.shape_transform.numpy().astype(float)
    shape_type, shape_scale = nm.shape_type.numpy(), nm.shape_scale.numpy().astype(float)
    names = _newton_bodies(ns)
    assert ns.shapes_per_world == len(sc.robot_geoms) == 27
    for s, g in zip(range(ns.shapes_per_world), sc.robot_geoms):
        body = names[shape_body[s]]
        assert m.body(m.geom_bodyid[g]).name == body, (s, body)
        assert m.geom_type[g] == types[int(shape_type[s])], (s, body)
        n_size = {mujoco.mjtGeom.mjGEOM_SPHERE: 1, mujoco.mjtGeom.mjGEOM_BOX: 3}.get(m.geom_type[g], 2)
        np.testing.assert_allclose(m.geom_size[g][:n_size], shape_scale[s][:n_size], atol=1e-7, err_msg=body)
        Rb = Rotation.from_quat(body_q[shape_body[s], 3:])
        p = body_q[shape_body[s], :3] + Rb.apply(shape_tf[s, :3])
        R = (Rb * Rotation.from_quat(shape_tf[s, 3:])).as_matrix()
        np.testing.assert_allclose(d.geom_xpos[g], p, atol=TOL_M, err_msg=body)
        # the shape's axis (capsules, cylinders: their length) and, for boxes, the whole frame
        Rm = d.geom_xmat[g].reshape(3, 3)
        cols = [0, 1, 2] if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX else [2]
        np.testing.assert_allclose(Rm[:, cols], R[:, cols], atol=1e-5, err_msg=body)
