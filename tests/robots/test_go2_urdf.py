"""Checks of resources/robots/go2/urdf/go2.urdf against independent figures from go2-facts.

The expected numbers below are typed in from shared/docs/go2-facts.md (sections 1, 2a, 2b, 3b, 4d),
not read back from the URDF, and the foot positions come from a small numpy forward kinematics
written here. One Newton model is finalized on the CPU (eval_fk only, no solver stepping).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

URDF = Path(__file__).resolve().parents[2] / "resources" / "robots" / "go2" / "urdf" / "go2.urdf"

LEGS = ("FL", "FR", "RL", "RR")
PARTS = ("hip", "thigh", "calf")
DOF_NAMES = [f"{leg}_{part}_joint" for leg in LEGS for part in PARTS]

# --- go2-facts figures (independent of the URDF text) -------------------------------------------
HIP_X, HIP_Y = 0.1934, 0.0465  # hip joint in base (section 1)
THIGH_Y = 0.0955  # hip -> thigh joint
THIGH_LEN = 0.213  # thigh joint -> calf joint
CALF_LEN = 0.213  # calf joint -> foot frame
FOOT_SPHERE_X = -0.002  # foot sphere centre in the foot frame (RLGYM/ROS URDF)
FOOT_RADIUS = 0.022
PUBLISHED_TOTAL_MASS = 15.019  # section 3b: RLGYM-URDF total without rotor links (derived there); SPEC ~15 kg
# section 4d (derived there): base height at the legged_gym default pose
FACTS_HEIGHT = {"F": 0.3235, "R": 0.3139}

# legged_gym / Isaac Lab default pose (section 5a)
DEFAULT_Q = {
    "hip": {"FL": 0.1, "RL": 0.1, "FR": -0.1, "RR": -0.1},
    "thigh": {"FL": 0.8, "FR": 0.8, "RL": 1.0, "RR": 1.0},
    "calf": {leg: -1.5 for leg in LEGS},
}

EFFORT = {"hip": 23.7, "thigh": 23.7, "calf": 45.43}
VELOCITY = {"hip": 30.1, "thigh": 30.1, "calf": 15.70}
POS_LIMITS = {
    "hip": {leg: (-1.0472, 1.0472) for leg in LEGS},
    "thigh": {"FL": (-1.5708, 3.4907), "FR": (-1.5708, 3.4907), "RL": (-0.5236, 4.5379), "RR": (-0.5236, 4.5379)},
    "calf": {leg: (-2.7227, -0.83776) for leg in LEGS},
}

FRAMES_IN_BASE = {  # section 1, fixed frames on the base
    "front_camera": (0.32715, -0.00003, 0.04297),
    "imu": (-0.02557, 0.0, 0.04232),
    "Head_upper": (0.285, 0.0, 0.01),
    "Head_lower": (0.293, 0.0, -0.06),
}


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def hand_fk(leg: str, q_hip: float, q_thigh: float, q_calf: float):
    """Independent FK in the base frame: returns (hip joint, foot frame origin, foot sphere centre)."""
    sx = 1.0 if leg[0] == "F" else -1.0
    sy = 1.0 if leg[1] == "L" else -1.0
    p_hip = np.array([sx * HIP_X, sy * HIP_Y, 0.0])
    r_hip = _rx(q_hip)  # hip axis 1 0 0
    p_thigh = p_hip + r_hip @ np.array([0.0, sy * THIGH_Y, 0.0])
    r_thigh = r_hip @ _ry(q_thigh)  # thigh axis 0 1 0
    p_calf = p_thigh + r_thigh @ np.array([0.0, 0.0, -THIGH_LEN])
    r_calf = r_thigh @ _ry(q_calf)  # calf axis 0 1 0
    p_foot = p_calf + r_calf @ np.array([0.0, 0.0, -CALF_LEN])
    p_sphere = p_foot + r_calf @ np.array([FOOT_SPHERE_X, 0.0, 0.0])
    return p_hip, p_foot, p_sphere


# --- XML-only checks ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def urdf_root():
    return ET.parse(URDF).getroot()


def test_urdf_structure(urdf_root):
    assert urdf_root.tag == "robot" and urdf_root.get("name") == "go2"
    links = {link.get("name") for link in urdf_root.findall("link")}
    joints = {j.get("name"): j for j in urdf_root.findall("joint")}
    children = {j.find("child").get("link") for j in joints.values()}
    roots = links - children
    assert roots == {"base"}
    for leg in LEGS:
        for part in PARTS + ("foot",):
            assert f"{leg}_{part}" in links
        assert joints[f"{leg}_foot_joint"].get("type") == "fixed"
    for frame in ("front_camera", "imu", "Head_upper", "Head_lower"):
        assert frame in links
        assert joints[f"{frame}_joint"].get("type") == "fixed"
    revolute = [j.get("name") for j in urdf_root.findall("joint") if j.get("type") == "revolute"]
    assert revolute == DOF_NAMES
    # primitives only, no meshes anywhere
    assert not urdf_root.findall(".//mesh")
    # camera frame has no collider
    cam = urdf_root.find("link[@name='front_camera']")
    assert cam.find("collision") is None
    # foot spheres r 0.022 on the foot links
    for leg in LEGS:
        foot = urdf_root.find(f"link[@name='{leg}_foot']")
        spheres = foot.findall("collision/geometry/sphere")
        assert len(spheres) == 1 and float(spheres[0].get("radius")) == pytest.approx(FOOT_RADIUS)
    # head colliders exist
    for head in ("Head_upper", "Head_lower"):
        assert urdf_root.find(f"link[@name='{head}']/collision") is not None


def test_urdf_inertials_physical(urdf_root):
    for link in urdf_root.findall("link"):
        name = link.get("name")
        inertial = link.find("inertial")
        assert inertial is not None, f"{name} has no <inertial>"
        mass = float(inertial.find("mass").get("value"))
        assert mass > 0.0, name
        a = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        tensor = np.array(
            [
                [a["ixx"], a["ixy"], a["ixz"]],
                [a["ixy"], a["iyy"], a["iyz"]],
                [a["ixz"], a["iyz"], a["izz"]],
            ]
        )
        eig = np.linalg.eigvalsh(tensor)
        assert eig.min() > 0.0, f"{name}: inertia not positive definite {eig}"
        i1, i2, i3 = eig
        tol = 1e-12
        assert i1 + i2 >= i3 - tol and i1 + i3 >= i2 - tol and i2 + i3 >= i1 - tol, f"{name}: triangle inequality {eig}"
        # diagonal triangle inequality as well (what many validators check)
        assert a["ixx"] + a["iyy"] >= a["izz"] - tol
        assert a["ixx"] + a["izz"] >= a["iyy"] - tol
        assert a["iyy"] + a["izz"] >= a["ixx"] - tol


def test_urdf_total_mass(urdf_root):
    total = sum(float(link.find("inertial/mass").get("value")) for link in urdf_root.findall("link"))
    assert total == pytest.approx(PUBLISHED_TOTAL_MASS, rel=0.01)


# --- Newton import --------------------------------------------------------------------------------

IMPORT_OPTIONS = dict(floating=True, collapse_fixed_joints=False, enable_self_collisions=False)


def _builder(**overrides):
    import newton

    b = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(b)
    b.add_urdf(str(URDF), **{**IMPORT_OPTIONS, **overrides})
    return b


@pytest.fixture(scope="module")
def newton_model():
    import warp as wp

    wp.config.quiet = True
    b = _builder()
    model = b.finalize(device="cpu")
    return b, model


def _dof_index(builder):
    """Map revolute joint name -> (q index, dof index)."""
    import newton

    out = {}
    for j, label in enumerate(builder.joint_label):
        if builder.joint_type[j] == newton.JointType.REVOLUTE:
            out[label.split("/")[-1]] = (builder.joint_q_start[j], builder.joint_qd_start[j])
    return out


def test_newton_dof_order_and_labels(newton_model):
    import newton

    b, model = newton_model
    assert b.joint_type[0] == newton.JointType.FREE
    rev = [label.split("/")[-1] for j, label in enumerate(b.joint_label) if b.joint_type[j] == newton.JointType.REVOLUTE]
    assert rev == DOF_NAMES
    assert model.joint_dof_count == 6 + 12
    assert model.joint_coord_count == 7 + 12
    idx = _dof_index(b)
    assert [idx[n][1] for n in DOF_NAMES] == list(range(6, 18))
    labels = list(b.body_label)
    assert labels[0] == "go2/base"
    for leg in LEGS:
        for part in PARTS + ("foot",):
            assert f"go2/{leg}_{part}" in labels
    for frame in FRAMES_IN_BASE:
        assert f"go2/{frame}" in labels


def test_newton_total_mass(newton_model):
    _, model = newton_model
    total = float(model.body_mass.numpy().sum())
    assert total == pytest.approx(PUBLISHED_TOTAL_MASS, rel=0.01)
    assert total == pytest.approx(15.0, rel=0.01)  # SPEC "~15 kg"


def test_newton_limits(newton_model):
    b, model = newton_model
    idx = _dof_index(b)
    eff = model.joint_effort_limit.numpy()
    vel = model.joint_velocity_limit.numpy()
    lo = model.joint_limit_lower.numpy()
    hi = model.joint_limit_upper.numpy()
    for leg in LEGS:
        for part in PARTS:
            _, d = idx[f"{leg}_{part}_joint"]
            assert eff[d] == pytest.approx(EFFORT[part], abs=1e-5), (leg, part)
            assert vel[d] == pytest.approx(VELOCITY[part], abs=1e-5), (leg, part)
            assert lo[d] == pytest.approx(POS_LIMITS[part][leg][0], abs=1e-6), (leg, part)
            assert hi[d] == pytest.approx(POS_LIMITS[part][leg][1], abs=1e-6), (leg, part)


def test_newton_fk_default_pose(newton_model):
    import warp as wp

    import newton

    b, model = newton_model
    idx = _dof_index(b)
    q = model.joint_q.numpy().copy()
    q[0:7] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]  # base at the origin, identity (xyzw)
    for leg in LEGS:
        for part in PARTS:
            q[idx[f"{leg}_{part}_joint"][0]] = DEFAULT_Q[part][leg]
    state = model.state()
    newton.eval_fk(model, wp.array(q, dtype=float, device=model.device), model.joint_qd, state)
    body_q = state.body_q.numpy()
    labels = list(b.body_label)
    shape_body = model.shape_body.numpy()
    shape_tf = model.shape_transform.numpy()
    shape_type = model.shape_type.numpy()
    shape_scale = model.shape_scale.numpy()

    def body_pos(name):
        return body_q[labels.index(f"go2/{name}")][:3]

    assert np.allclose(body_q[0], [0, 0, 0, 0, 0, 0, 1], atol=1e-7)
    for leg in LEGS:
        p_hip, p_foot, p_sphere = hand_fk(leg, DEFAULT_Q["hip"][leg], DEFAULT_Q["thigh"][leg], DEFAULT_Q["calf"][leg])
        np.testing.assert_allclose(body_pos(f"{leg}_hip"), p_hip, atol=1e-5)
        foot = body_pos(f"{leg}_foot")
        np.testing.assert_allclose(foot, p_foot, atol=1e-5)
        assert foot[2] < body_pos(f"{leg}_hip")[2] - 0.25  # well below the hip
        # the foot collider: the one sphere of radius 0.022 on the foot body
        fb = labels.index(f"go2/{leg}_foot")
        (s,) = [s for s in np.nonzero(shape_body == fb)[0] if shape_type[s] == int(newton.GeoType.SPHERE)]
        assert shape_scale[s][0] == pytest.approx(FOOT_RADIUS)
        world_sphere = wp.transform_point(_tf(body_q[fb]), wp.vec3(*shape_tf[s][:3]))
        np.testing.assert_allclose(np.array(world_sphere), p_sphere, atol=1e-5)
        # standing height of the base origin above flat ground touched by this foot
        height = -float(world_sphere[2]) + FOOT_RADIUS
        hand_height = -p_sphere[2] + FOOT_RADIUS
        assert height == pytest.approx(hand_height, abs=1e-3)
        assert height == pytest.approx(FACTS_HEIGHT[leg[0]], abs=1e-3)
        # the default pose puts the feet outward of the hips (hip +0.1 on left legs)
        assert abs(foot[1]) > HIP_Y + THIGH_Y
    for frame, xyz in FRAMES_IN_BASE.items():
        np.testing.assert_allclose(body_pos(frame), xyz, atol=1e-6)
        np.testing.assert_allclose(body_q[labels.index(f"go2/{frame}")][3:], [0, 0, 0, 1], atol=1e-7)


def _tf(row):
    import warp as wp

    return wp.transform(wp.vec3(*row[:3]), wp.quat(*row[3:]))


def test_newton_collapsed_variant_builder_only():
    """collapse_fixed_joints=True merges feet/head/frames; mass is conserved (builder only, no finalize)."""
    b = _builder(collapse_fixed_joints=True)
    labels = list(b.body_label)
    assert len(labels) == 13
    assert all(f"go2/{leg}_calf" in labels for leg in LEGS)
    assert not any(label.endswith("_foot") for label in labels)
    assert sum(b.body_mass) == pytest.approx(PUBLISHED_TOTAL_MASS, rel=0.01)
    assert b.body_mass[labels.index("go2/FL_calf")] == pytest.approx(0.154 + 0.04)
