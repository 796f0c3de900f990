"""The Go2 as the articulated passability check sees it: URDF collision shapes, forward kinematics, postures.

A posture is the Go2's URDF collision model (boxes, cylinders, capsules, spheres of
``resources/robots/go2/urdf/go2.urdf``, the shapes Newton simulates) placed by forward kinematics at a base
roll (about the tunnel axis x), base height and base lateral offset, with left/right-symmetric joint angles
(one hip roll, thigh, calf for the front legs, one set for the rear legs, hip roll mirrored). Every shape is
projected onto the cross-section plane (u = y lateral, v = z up, the robot facing +x); the union of the
projections is the silhouette of the robot walking straight along x. ``posture_library`` is the folded-posture
grid that ``articulated.py`` searches; circles are sampled by circumscribed polygons, so it is conservative.
"""

from __future__ import annotations

import functools
import itertools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

GO2_URDF = Path(__file__).resolve().parents[2] / "resources" / "robots" / "go2" / "urdf" / "go2.urdf"
CIRCLE_POINTS = 16  # polygon sides sampling a circle (circumscribed: contains the circle)
LEGS = ("FL", "FR", "RL", "RR")
# Default standing pose (legged_gym_style_configs/go2/go2_config.py): hip, thigh, calf (rad).
DEFAULT_FRONT = (0.1, 0.8, -1.5)
DEFAULT_REAR = (0.1, 1.0, -1.5)
DEFAULT_STAND_HEIGHT = 0.32  # m, base above a flat floor in the default pose (feet about 0.31 m down)
# Posture grid: foot depth below the hip joints (m), hip roll (rad, + abducts, - adducts).
SEARCH_FOOT_DEPTHS = (0.10, 0.13, 0.16, 0.19, 0.22, 0.25, 0.28, 0.31)
SEARCH_HIP_ROLLS = (-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4)
SELF_COLLISION_GAP = 0.002  # m, half the least gap between mirrored legs (no left leg across the midline)
FOOT_FORE_AFT = {"F": -0.015, "R": -0.077}  # m, foot x relative to the thigh joint (default pose's)


def _rotation(axis, angle: float) -> np.ndarray:
    """Return the 3x3 rotation about unit ``axis`` by ``angle`` (rad), Rodrigues."""
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def _origin(element) -> np.ndarray:
    """Return the 4x4 transform of a URDF <origin> (xyz, rpy as fixed-axis roll-pitch-yaw)."""
    t = np.eye(4)
    if element is None:
        return t
    r, p, y = (float(a) for a in element.get("rpy", "0 0 0").split())
    t[:3, :3] = _rotation((0, 0, 1), y) @ _rotation((0, 1, 0), p) @ _rotation((1, 0, 0), r)
    t[:3, 3] = [float(a) for a in element.get("xyz", "0 0 0").split()]
    return t


@dataclass(frozen=True)
class Shape:
    """One collision primitive: ``kind`` box/cylinder/capsule/sphere, its link, pose in the link, sizes (m)."""

    link: str
    kind: str
    origin: np.ndarray  # 4x4 in the link frame
    size: tuple  # box (x, y, z); cylinder/capsule (radius, length along local z); sphere (radius,)
    name: str


@dataclass(frozen=True)
class Joint:
    """A URDF joint: parent and child links, origin (4x4), axis, limits (rad; None if fixed)."""

    name: str
    parent: str
    child: str
    origin: np.ndarray
    axis: tuple
    limits: tuple | None


@dataclass(frozen=True)
class Go2Model:
    """The Go2's kinematic tree (joints in parent-first order) and collision shapes."""

    joints: tuple
    shapes: tuple

    def limits(self, joint: str) -> tuple:
        """Return (lower, upper) of a revolute joint (rad)."""
        return next(j.limits for j in self.joints if j.name == joint)


@functools.lru_cache(maxsize=4)
def load_go2(path: str | Path = GO2_URDF) -> Go2Model:
    """Parse the URDF's collision shapes and joints (xml.etree); joints sorted parent before child."""
    root = ET.parse(path).getroot()
    shapes = []
    for link in root.findall("link"):
        for col in link.findall("collision"):
            geo = col.find("geometry")[0]
            if geo.tag == "box":
                size = tuple(float(a) for a in geo.get("size").split())
            elif geo.tag == "sphere":
                size = (float(geo.get("radius")),)
            elif geo.tag in ("cylinder", "capsule"):
                length = geo.get("length") if geo.tag == "cylinder" else geo.get("height")
                size = (float(geo.get("radius")), float(length))
            else:
                raise ValueError(f"{path}: collision geometry {geo.tag!r} of {link.get('name')} is not a primitive")
            shapes.append(Shape(link.get("name"), geo.tag, _origin(col.find("origin")), size, col.get("name", "")))
    joints = {}
    for j in root.findall("joint"):
        lim = j.find("limit")
        axis = tuple(float(a) for a in j.find("axis").get("xyz").split()) if j.find("axis") is not None else (1, 0, 0)
        joints[j.find("child").get("link")] = Joint(
            j.get("name"), j.find("parent").get("link"), j.find("child").get("link"), _origin(j.find("origin")), axis,
            (float(lim.get("lower")), float(lim.get("upper"))) if j.get("type") == "revolute" else None)
    ordered, known = [], {"base"}
    while len(ordered) < len(joints):  # parent-first order
        for child, j in joints.items():
            if j.parent in known and child not in known:
                ordered.append(j)
                known.add(child)
    return Go2Model(tuple(ordered), tuple(shapes))


@dataclass(frozen=True)
class Posture:
    """A symmetric Go2 posture: base roll (rad, about x), height and lateral offset (m), legs (rad).

    ``front`` and ``rear`` are (hip roll, thigh, calf) of the left legs; the right legs mirror the
    hip roll (negated) and share thigh and calf. Hip roll > 0 abducts (feet out), < 0 adducts.
    """

    front: tuple = DEFAULT_FRONT
    rear: tuple = DEFAULT_REAR
    base_roll: float = 0.0
    base_height: float = DEFAULT_STAND_HEIGHT
    base_lateral: float = 0.0

    def joint_angles(self) -> dict:
        """Return the 12 joint angles (rad) by URDF joint name."""
        angles = {}
        for leg in LEGS:
            hip, thigh, calf = self.front if leg[0] == "F" else self.rear
            sign = 1.0 if leg[1] == "L" else -1.0
            angles.update({f"{leg}_hip_joint": sign * hip, f"{leg}_thigh_joint": thigh, f"{leg}_calf_joint": calf})
        return angles

    def within_limits(self, model: Go2Model) -> bool:
        """Return whether every joint angle lies within the URDF limits."""
        return all(lo <= q <= hi for name, q in self.joint_angles().items() for lo, hi in [model.limits(name)])


def base_transform(posture: Posture) -> np.ndarray:
    """Return the base's 4x4 world pose: roll about x, at (0, lateral, height)."""
    t = np.eye(4)
    t[:3, :3] = _rotation((1, 0, 0), posture.base_roll)
    t[:3, 3] = (0.0, posture.base_lateral, posture.base_height)
    return t


def forward_kinematics(model: Go2Model, posture: Posture) -> dict:
    """Return every link's 4x4 world transform (x along the tunnel, y lateral = u, z up = v)."""
    angles = posture.joint_angles()
    frames = {"base": base_transform(posture)}
    for j in model.joints:
        motion = np.eye(4)
        if j.limits is not None:
            motion[:3, :3] = _rotation(j.axis, angles.get(j.name, 0.0))
        frames[j.child] = frames[j.parent] @ j.origin @ motion
    return frames


def foot_centers(model: Go2Model, posture: Posture) -> np.ndarray:
    """Return the four foot-sphere centres (4, 3) in the world, order FL, FR, RL, RR."""
    frames = forward_kinematics(model, posture)
    feet = {s.link: s for s in model.shapes if s.link.endswith("_foot")}
    return np.array([(frames[f"{leg}_foot"] @ feet[f"{leg}_foot"].origin)[:3, 3] for leg in LEGS])


def _circle(center2: np.ndarray, radius: float) -> np.ndarray:
    """Return a circumscribed CIRCLE_POINTS-gon of a circle (it contains the circle)."""
    a = np.linspace(0, 2 * math.pi, CIRCLE_POINTS, endpoint=False)
    r = radius / math.cos(math.pi / CIRCLE_POINTS)
    return center2 + r * np.stack([np.cos(a), np.sin(a)], 1)


def shape_outline(shape: Shape, world: np.ndarray) -> np.ndarray:
    """Return (N, 2) points in (u, v) whose convex hull contains the shape's projection on the y-z plane.

    Box: its 8 corners. Cylinder: both rims sampled (circumscribed). Capsule: circles about both cap
    centres. Sphere: a circumscribed polygon of its circle.
    """
    t = world @ shape.origin
    rot, pos = t[:3, :3], t[:3, 3]
    if shape.kind == "box":
        corners = np.array(list(itertools.product(*[(-s / 2, s / 2) for s in shape.size])))
        return (corners @ rot.T + pos)[:, 1:]
    if shape.kind == "sphere":
        return _circle(pos[1:], shape.size[0])
    radius, length = shape.size
    ends = [pos + rot[:, 2] * length / 2, pos - rot[:, 2] * length / 2]
    if shape.kind == "capsule":
        return np.vstack([_circle(e[1:], radius) for e in ends])
    a = np.linspace(0, 2 * math.pi, 2 * CIRCLE_POINTS, endpoint=False)
    r = radius / math.cos(math.pi / (2 * CIRCLE_POINTS))
    rim = r * (np.outer(np.cos(a), rot[:, 0]) + np.outer(np.sin(a), rot[:, 1]))
    return np.vstack([(rim + e)[:, 1:] for e in ends])


def silhouette(model: Go2Model, posture: Posture, feet: bool = True) -> list:
    """Return the projected outline (N_i, 2) of every collision shape (feet optional), in (u, v) m."""
    frames = forward_kinematics(model, posture)
    return [shape_outline(s, frames[s.link]) for s in model.shapes if feet or not s.link.endswith("_foot")]


def silhouette_width(model: Go2Model, posture: Posture) -> float:
    """Return the lateral extent (m) of the silhouette."""
    u = np.concatenate([o[:, 0] for o in silhouette(model, posture)])
    return float(u.max() - u.min())


def leg_ik(model: Go2Model, leg: str, hip_roll: float, foot_depth: float, fore_aft: float) -> tuple | None:
    """Return (thigh, calf) (rad) putting the foot ``foot_depth`` (m) below the hip joints, or None.

    The foot is ``fore_aft`` (m) ahead of the thigh joint; the knee points backward (calf < 0).
    """
    joints = {j.name: j for j in model.joints}
    y0 = abs(joints[f"{leg}_thigh_joint"].origin[1, 3])
    l1 = -joints[f"{leg}_calf_joint"].origin[2, 3]
    l2 = -joints[f"{leg}_foot_joint"].origin[2, 3]
    z = (-foot_depth - y0 * math.sin(hip_roll)) / math.cos(hip_roll)  # in the hip frame, below the thigh joint
    x, d = fore_aft, math.hypot(fore_aft, z)
    cos_knee = (d * d - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= cos_knee <= 1.0:
        return None
    calf = -math.acos(cos_knee)
    thigh = math.atan2(-x, -z) - math.atan2(l2 * math.sin(calf), l1 + l2 * math.cos(calf))
    return thigh, calf


@dataclass(frozen=True)
class PostureLibrary:
    """Candidate postures (base at the origin, roll 0) with their body hulls and foot centres (u, v)."""

    postures: tuple  # Posture, base_height 0
    hulls: np.ndarray  # (P, K, 2), padded by repeating a hull vertex
    feet: np.ndarray  # (P, 4, 2)
    foot_radius: float


@functools.lru_cache(maxsize=2)
def posture_library(depths: tuple = SEARCH_FOOT_DEPTHS, hip_rolls: tuple = SEARCH_HIP_ROLLS) -> PostureLibrary:
    """Build the folded-posture grid: foot depth x front hip roll x rear hip roll, legs by IK.

    Kept: joint angles within the URDF limits and no leg across the midline (left/right self-collision).
    """
    model = load_go2()
    postures, hulls, feet = [], [], []
    for depth, hf, hr in itertools.product(depths, hip_rolls, hip_rolls):
        legs = [leg_ik(model, leg, h, depth, FOOT_FORE_AFT[leg[0]]) for leg, h in (("FL", hf), ("RL", hr))]
        if None in legs:
            continue
        p = Posture((hf, *legs[0]), (hr, *legs[1]), 0.0, 0.0, 0.0)
        if not p.within_limits(model):
            continue
        frames = forward_kinematics(model, p)
        left = [shape_outline(sh, frames[sh.link]) for sh in model.shapes if sh.link[:2] in ("FL", "RL")]
        if min(o[:, 0].min() for o in left) < SELF_COLLISION_GAP:
            continue  # a left leg crosses the midline: it would hit its mirrored right leg
        pts = np.vstack(silhouette(model, p, feet=False))
        postures.append(p)
        hulls.append(pts[ConvexHull(pts).vertices])
        feet.append(foot_centers(model, p)[:, 1:])
    k = max(len(h) for h in hulls)
    padded = np.array([np.vstack([h, np.repeat(h[:1], k - len(h), 0)]) for h in hulls])
    radius = next(s.size[0] for s in model.shapes if s.link.endswith("_foot"))
    return PostureLibrary(tuple(postures), padded, np.array(feet), radius)

