"""The Go2 from ``resources/robots/go2/urdf/go2.urdf`` as MuJoCo bodies (``mujoco.MjSpec``), and URDF kinematics.

The URDF uses Newton's ``<capsule radius height>`` extension (height = cylinder segment between cap centres),
which MuJoCo's own URDF importer rejects, so it is parsed here: links become bodies (fixed joints keep their
child as a welded body, as Newton's ``collapse_fixed_joints=False``), revolute joints hinges with the URDF
limits, collisions primitive geoms. A free joint carries the base. Joint damping and MuJoCo servos are off:
torques come from the project's explicit PD (``episode.py``), clipped to the URDF effort limits.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from squid import SQUID_ROOT_DIR

GO2_URDF = os.path.join(SQUID_ROOT_DIR, "resources", "robots", "go2", "urdf", "go2.urdf")
ROBOT_GROUP = 0  # geom group of the robot's colliders (ray casts skip it)


def _vec(text: str | None, default=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.array(default, dtype=float)


def _origin(el) -> tuple[np.ndarray, np.ndarray]:
    """Return (xyz, quaternion wxyz) of an element's <origin> (URDF rpy: fixed-axis roll, pitch, yaw)."""
    o = el.find("origin") if el is not None else None
    xyz = _vec(o.get("xyz") if o is not None else None)
    rpy = _vec(o.get("rpy") if o is not None else None)
    x, y, z, w = Rotation.from_euler("xyz", rpy).as_quat()
    return xyz, np.array([w, x, y, z])


@dataclass
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray
    quat: np.ndarray  # wxyz
    axis: np.ndarray
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0


@dataclass
class Urdf:
    """Links (name -> element), joints in file order, and the root link."""

    links: dict = field(default_factory=dict)
    joints: list = field(default_factory=list)
    root: str = ""

    @property
    def mass(self) -> float:
        return float(sum(float(l.find("inertial/mass").get("value")) for l in self.links.values()
                         if l.find("inertial/mass") is not None))

    @property
    def revolute(self) -> list[UrdfJoint]:
        return [j for j in self.joints if j.type in ("revolute", "continuous")]

    def children(self, link: str) -> list[UrdfJoint]:
        return [j for j in self.joints if j.parent == link]


def parse_urdf(path: str = GO2_URDF) -> Urdf:
    """Parse links and joints of a URDF file."""
    root = ET.parse(path).getroot()
    u = Urdf()
    for l in root.findall("link"):
        u.links[l.get("name")] = l
    for j in root.findall("joint"):
        xyz, quat = _origin(j)
        lim = j.find("limit")
        u.joints.append(UrdfJoint(
            j.get("name"), j.get("type"), j.find("parent").get("link"), j.find("child").get("link"), xyz, quat,
            _vec(j.find("axis").get("xyz") if j.find("axis") is not None else None, (1.0, 0.0, 0.0)),
            float(lim.get("lower", 0.0)) if lim is not None else 0.0, float(lim.get("upper", 0.0)) if lim is not None else 0.0,
            float(lim.get("effort", 0.0)) if lim is not None else 0.0))
    children = {j.child for j in u.joints}
    u.root = next(n for n in u.links if n not in children)
    return u


def urdf_fk(urdf: Urdf, joint_pos: dict[str, float], base_pos=(0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """Return each link origin's world position for the base at ``base_pos`` (identity rotation), pure numpy."""
    out = {}

    def walk(link, R, p):
        out[link] = p
        for j in urdf.children(link):
            w, x, y, z = j.quat
            Rj = R @ Rotation.from_quat([x, y, z, w]).as_matrix()
            if j.type in ("revolute", "continuous"):
                Rj = Rj @ Rotation.from_rotvec(j.axis / np.linalg.norm(j.axis) * joint_pos.get(j.name, 0.0)).as_matrix()
            walk(j.child, Rj, p + R @ j.xyz)

    walk(urdf.root, np.eye(3), np.asarray(base_pos, dtype=float))
    return out


def _add_link_geoms(body, link_el, link_name: str) -> None:
    for k, col in enumerate(link_el.findall("collision")):
        xyz, quat = _origin(col)
        g = col.find("geometry")[0]
        name = col.get("name") or f"{link_name}_col{k}"
        kw = dict(name=name, pos=xyz, quat=quat, group=ROBOT_GROUP)
        if g.tag == "box":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=0.5 * _vec(g.get("size")), **kw)
        elif g.tag == "sphere":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[float(g.get("radius")), 0, 0], **kw)
        elif g.tag == "cylinder":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[float(g.get("radius")), 0.5 * float(g.get("length")), 0], **kw)
        elif g.tag == "capsule":  # Newton's extension: height = segment between the cap centres, along local z
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[float(g.get("radius")), 0.5 * float(g.get("height")), 0], **kw)
        else:
            raise ValueError(f"{link_name}: unsupported collision geometry <{g.tag}>")


def _set_inertial(body, link_el) -> None:
    inert = link_el.find("inertial")
    if inert is None:
        body.mass, body.inertia = 1e-6, [1e-9] * 3
        return
    xyz, quat = _origin(inert)
    i = inert.find("inertia")
    f = {k: float(i.get(k, 0.0)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    body.mass = float(inert.find("mass").get("value"))
    body.ipos = xyz
    # the inertial frame's rotation applied to the tensor (all zero rpy in the Go2 URDF)
    w, x, y, z = quat
    R = Rotation.from_quat([x, y, z, w]).as_matrix()
    I = np.array([[f["ixx"], f["ixy"], f["ixz"]], [f["ixy"], f["iyy"], f["iyz"]], [f["ixz"], f["iyz"], f["izz"]]])
    I = R @ I @ R.T
    body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    body.explicitinertial = True


def add_go2(spec: mujoco.MjSpec, armature: dict[str, float], urdf: Urdf | None = None, base_name: str = "base"):
    """Add the URDF robot under a free joint to ``spec``'s world body; return the Urdf (its revolute order)."""
    urdf = urdf or parse_urdf()
    spec.compiler.degree = False  # joint ranges in radians, as the URDF

    def build(parent, link, xyz, quat):
        body = parent.add_body(name=link, pos=xyz, quat=quat)
        _set_inertial(body, urdf.links[link])
        _add_link_geoms(body, urdf.links[link], link)
        return body

    base = build(spec.worldbody, urdf.root, np.zeros(3), np.array([1.0, 0, 0, 0]))
    base.add_freejoint(name="root")

    def walk(body, link):
        for j in urdf.children(link):
            child = build(body, j.child, j.xyz, j.quat)
            if j.type in ("revolute", "continuous"):
                arm = next((v for k, v in armature.items() if k in j.name), 0.0)
                child.add_joint(name=j.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=j.axis, range=[j.lower, j.upper],
                                limited=mujoco.mjtLimited.mjLIMITED_TRUE if j.type == "revolute" else mujoco.mjtLimited.mjLIMITED_FALSE,
                                armature=float(arm), damping=0.0, frictionloss=0.0)
            elif j.type != "fixed":
                raise ValueError(f"joint {j.name}: unsupported type {j.type}")
            walk(child, j.child)

    walk(base, urdf.root)
    return urdf
