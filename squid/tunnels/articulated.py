"""Articulated passability: can a Go2 posture (hips adducted, legs folded) stand in a cross-section?

Static only (no gait, no dynamics): a posture is the Go2's URDF collision model (boxes, cylinders,
capsules, spheres of ``resources/robots/go2/urdf/go2.urdf``, the shapes Newton simulates) placed by
forward kinematics at a base roll (about the tunnel axis x), base height and base lateral offset,
with left/right-symmetric joint angles (one hip roll, thigh, calf for the front legs, one set for
the rear legs, hip roll mirrored). Every shape is projected onto the cross-section plane (u = y
lateral, v = z up, the robot facing +x); the union of the projections is the silhouette of the
robot walking straight along x. A posture PASSES a section if the silhouette (feet excepted) lies
inside the pathway eroded by ``margin``, the foot spheres do not penetrate it, and at least three
feet touch its boundary (gap <= ``FOOT_CONTACT_TOL``), so that the robot can stand.

Every Table I cross-section's usable pathway is convex (triangle, circle, half-circle; the gap
clipped to above the shelves' inner edges, v >= 0, as passability.py does: no body in the trench),
so a set lies inside the eroded pathway iff its convex hull does: each posture is stored as the
hull of its body silhouette in the base frame, and for a (roll, lateral offset) the feasible base
heights are an interval from linear inequalities, solved exactly; the base is put at the lowest
(feet on the floor). Circles are sampled by circumscribed polygons, so the check is conservative.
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

from .passability import DEFAULT_MARGIN
from .profiles import Profile

GO2_URDF = Path(__file__).resolve().parents[2] / "resources" / "robots" / "go2" / "urdf" / "go2.urdf"
FOOT_CONTACT_TOL = 0.015  # m, foot sphere to boundary for a foot to count as standing
MIN_FEET_IN_CONTACT = 3
CIRCLE_POINTS = 16  # polygon sides sampling a circle (circumscribed: contains the circle)
LEGS = ("FL", "FR", "RL", "RR")
# Default standing pose (legged_gym_style_configs/go2/go2_config.py): hip, thigh, calf (rad).
DEFAULT_FRONT = (0.1, 0.8, -1.5)
DEFAULT_REAR = (0.1, 1.0, -1.5)
DEFAULT_STAND_HEIGHT = 0.32  # m, base above a flat floor in the default pose (feet about 0.31 m down)
# Search grid: foot depth below the hip joints (m), hip roll (rad, + abducts, - adducts), base roll.
SEARCH_FOOT_DEPTHS = (0.10, 0.13, 0.16, 0.19, 0.22, 0.25, 0.28, 0.31)
SEARCH_HIP_ROLLS = (-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4)
SEARCH_BASE_ROLLS = (0.0, -0.1, 0.1, -0.2, 0.2, -0.3, 0.3)
SEARCH_LATERALS = 13  # lateral offsets sampled across the pathway (plus 0)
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


def usable_pathway(profile: Profile) -> np.ndarray:
    """Return the convex pathway the silhouette must stay in: the polygon (gap: clipped to v >= 0)."""
    poly = profile.polygon()
    if profile.tunnel_class == "gap":  # no body in the trench: above the shelves' inner edges
        poly = poly[poly[:, 1] >= 0.0]
    return poly


def _half_planes(poly: np.ndarray):
    """Return inward unit normals (E, 2) and offsets (E,) of a CCW convex polygon: inside n.x - c >= 0."""
    edge = np.roll(poly, -1, 0) - poly
    keep = np.linalg.norm(edge, axis=1) > 1e-12
    normal = np.stack([-edge[keep, 1], edge[keep, 0]], 1) / np.linalg.norm(edge[keep], axis=1)[:, None]
    return normal, np.einsum("ec,ec->e", normal, poly[keep])


def boundary_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Return the distance (m) from each point (..., 2) to the closed polygon's boundary segments."""
    a, b = poly, np.roll(poly, -1, 0)
    ab = b - a
    ap = points[..., None, :] - a
    t = np.clip(np.einsum("...ec,ec->...e", ap, ab) / np.maximum(np.einsum("ec,ec->e", ab, ab), 1e-18), 0, 1)
    return np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(-1)


@dataclass
class ArticulatedPassability:
    """Verdict for one section: the best posture found (None if none passes), its clearance and feet."""

    passable: bool
    posture: Posture | None
    clearance: float  # m, body silhouette to the usable pathway's boundary (>= margin when passable)
    feet_in_contact: int
    evaluated: int  # (posture, roll, lateral) configurations tried


def articulated_passability(profile: Profile, margin: float = DEFAULT_MARGIN,
                            library: PostureLibrary | None = None,
                            base_rolls: tuple = SEARCH_BASE_ROLLS) -> ArticulatedPassability:
    """Search the posture grid x base roll x lateral offset for a standing posture that fits ``profile``.

    For each configuration the base height is the lowest that keeps every foot sphere inside the
    pathway and the body ``margin`` inside (exact, half-plane inequalities); it passes if no other
    inequality is violated at that height and >= 3 feet touch the real boundary. Of the passing ones
    the one with the largest body clearance is returned.
    """
    lib = library or posture_library()
    usable, real = usable_pathway(profile), profile.polygon()
    normal, offset = _half_planes(usable)
    lo, hi = usable[:, 0].min() + 0.1, usable[:, 0].max() - 0.1
    laterals = np.unique(np.r_[0.0, np.linspace(lo, hi, SEARCH_LATERALS)]) if lo < hi else np.array([0.0])
    up = normal[:, 1] > 1e-9  # floor-like edges bound the base height from below
    best, evaluated = None, 0
    for roll in base_rolls:
        c, s = math.cos(roll), math.sin(roll)
        rot = np.array([[c, -s], [s, c]])  # roll about +x turns (y, z) by +roll
        pts = np.concatenate([lib.hulls, lib.feet], 1) @ rot.T  # (P, K + 4, 2)
        need = np.r_[np.full(lib.hulls.shape[1], margin), np.full(4, lib.foot_radius)]
        # slack(h) = n.(R p) - c - need + n_u lat + n_v h >= 0 for every point and edge; the point
        # terms do not depend on (lat, h), so only each edge's worst point matters: (P, E) minima.
        point = np.einsum("pkc,ec->pke", pts, normal) - offset - need[:, None]
        body_min, all_min = point[:, : lib.hulls.shape[1]].min(1), point.min(1)
        shift = laterals[:, None] * normal[:, 0]  # (L, E)
        h = (-(all_min[:, None, up] + shift[None, :, up]) / normal[up, 1]).max(-1)  # (P, L) lowest height
        lift = h[..., None] * normal[:, 1]
        ok = (all_min[:, None] + shift + lift).min(-1) >= -1e-9
        evaluated += ok.size
        if not ok.any():
            continue
        p_i, l_i = np.nonzero(ok)
        feet = pts[p_i, -4:] + np.stack([laterals[l_i], h[p_i, l_i]], 1)[:, None]
        touching = (boundary_distance(feet, real) - lib.foot_radius <= FOOT_CONTACT_TOL).sum(1)
        stand = touching >= MIN_FEET_IN_CONTACT
        if not stand.any():
            continue
        clear = (body_min[p_i] + shift[l_i] + lift[p_i, l_i]).min(-1) + margin
        j = int(np.argmax(np.where(stand, clear, -np.inf)))
        if best is None or clear[j] > best[0] + 1e-9:
            p = lib.postures[p_i[j]]
            best = (float(clear[j]), Posture(p.front, p.rear, roll, float(h[p_i[j], l_i[j]]), float(laterals[l_i[j]])),
                    int(touching[j]))
    if best is None:
        return ArticulatedPassability(False, None, -math.inf, 0, evaluated)
    return ArticulatedPassability(True, best[1], best[0], best[2], evaluated)


# --- Report: share of each Table II band passable, smallest passable sections, the posture figure ---

BAND_SAMPLES = 11  # samples of the main parameter per band
TRIANGLE_ROTATIONS_DEG = (0.0, 30.0, 60.0, 90.0)  # the triangle repeats every 120 deg


def articulated_band_profiles(tunnel_class: str, band: str, edge_per_l: float | None = None) -> list:
    """Return BAND_SAMPLES sections across a Table II band (triangle x rotations in its range, half-circle x flips)."""
    from .difficulty import TABLE_II
    from .profiles import make_profile

    ranges = {k: np.linspace(lo, hi, BAND_SAMPLES) for k, (lo, hi) in TABLE_II[tunnel_class][band].items()}
    if tunnel_class == "triangle":
        top = TABLE_II["triangle"][band]["rotation_deg"][1]
        extra = {} if edge_per_l is None else {"edge_per_l": edge_per_l}
        return [make_profile("triangle", l=l, rotation_deg=r, **extra)
                for l in ranges["l"] for r in TRIANGLE_ROTATIONS_DEG if r <= top]
    if tunnel_class == "half_circle":
        return [make_profile("half_circle", radius=r, z_normal=z) for r in ranges["radius"] for z in (1, -1)]
    names = list(ranges)  # circle: radius; gap: width and shelf angle rise together
    return [make_profile(tunnel_class, **dict(zip(names, values))) for values in zip(*ranges.values())]


# block parameters of course.params that are not cross-section parameters
_BLOCK_KEYS = ("block", "tunnel_class", "difficulty", "band", "slope_deg", "turn_after_deg", "s_start", "s_end")


@functools.lru_cache(maxsize=4096)
def _section_passes(tunnel_class: str, params: tuple, margin: float) -> bool:
    from .profiles import make_profile

    return bool(articulated_passability(make_profile(tunnel_class, **dict(params)), margin=margin).passable)


def course_passable(course, margin: float = DEFAULT_MARGIN) -> bool:
    """Return whether every block's cross-section of a course admits a static Go2 posture (see the module doc).

    Slopes, bends and the blending passages are not checked (a passage is never narrower than its wider
    neighbour, docs/TUNNELS.md). A triangle block is checked by its ``edge`` (metres), not by ``l``.
    """
    for block in course.params:
        params = {k: v for k, v in block.items() if k not in _BLOCK_KEYS}
        if block["tunnel_class"] == "triangle":
            params.pop("l", None)
        key = tuple(sorted((k, round(float(v), 4)) for k, v in params.items()))
        if not _section_passes(block["tunnel_class"], key, float(margin)):
            return False
    return True


def smallest_passable(make, lo: float, hi: float, margin: float = DEFAULT_MARGIN, tol: float = 0.002) -> float:
    """Return the smallest size in [lo, hi] (m) whose sections ``make(size)`` all pass, by bisection.

    Assumes passability grows with size (checked at ``hi``); returns NaN if ``hi`` does not pass.
    """
    def ok(size):
        return all(articulated_passability(p, margin).passable for p in make(size))

    if not ok(hi):
        return math.nan
    if ok(lo):
        return lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def plot_postures(path: str, sections: list, margin: float = DEFAULT_MARGIN) -> None:
    """Write a PNG: each section with the passing posture's silhouette (shape hulls) and feet drawn in."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    model = load_go2()
    fig, axes = plt.subplots(2, (len(sections) + 1) // 2, figsize=(4 * ((len(sections) + 1) // 2), 8))
    for ax, (title, profile) in zip(axes.ravel(), sections):
        poly = profile.polygon()
        fit = articulated_passability(profile, margin)
        ax.add_patch(Polygon(poly, closed=True, facecolor="white", edgecolor="k", lw=1.2))
        if fit.passable:
            frames = forward_kinematics(model, fit.posture)
            for shape in model.shapes:
                pts = shape_outline(shape, frames[shape.link])
                foot = shape.link.endswith("_foot")
                ax.add_patch(Polygon(pts[ConvexHull(pts).vertices], closed=True, alpha=0.5 if foot else 0.35,
                                     facecolor="tab:orange" if foot else "tab:blue", edgecolor="none"))
            p = fit.posture
            text = (f"front hip/thigh/calf {p.front[0]:+.2f}/{p.front[1]:.2f}/{p.front[2]:.2f}\n"
                    f"rear {p.rear[0]:+.2f}/{p.rear[1]:.2f}/{p.rear[2]:.2f} rad; roll {p.base_roll:+.1f} rad, "
                    f"h {p.base_height:.3f} m\nclearance {fit.clearance:.3f} m, {fit.feet_in_contact} feet down")
        else:
            text = "no passing posture"
        params = ", ".join(f"{k}={v:.3f}" for k, v in profile.params().items() if k in ("radius", "edge", "rotation_deg",
                                                                                          "z_normal", "gap_width", "shelf_angle_deg"))
        ax.set_title(f"{title}\n{params}\n{text}", fontsize=7)
        lo, hi = poly.min(0) - 0.05, poly.max(0) + 0.05
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[len(sections):]:
        ax.axis("off")
    fig.suptitle("Go2 static articulated passability: folded posture (URDF collision shapes projected on the "
                 f"cross-section, feet orange) in the smallest passable section found; margin {margin} m; (u, v) m",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def articulated_report(margin: float = DEFAULT_MARGIN, edge_per_l: float | None = None,
                       out: str = "docs/figures/articulated_postures.png") -> dict:
    """Print the share of each class x band passable and the smallest passable sections; write the figure."""
    import time

    from .difficulty import BANDS
    from .profiles import CircleProfile, GapProfile, HalfCircleProfile, TUNNEL_CLASSES, TriangleProfile

    t0 = time.perf_counter()
    print(f"Static articulated passability (no gait): {len(posture_library().postures)} postures x "
          f"{len(SEARCH_BASE_ROLLS)} base rolls x lateral offsets; margin {margin} m, >= {MIN_FEET_IN_CONTACT} feet "
          f"within {FOOT_CONTACT_TOL} m of the boundary")
    print(f"{'class':<12}{'band':<8}{'samples':>8}{'passable':>10}{'share':>8}")
    rows, n = [], 0
    for cls, band in itertools.product(TUNNEL_CLASSES, BANDS):
        fits = [articulated_passability(p, margin) for p in articulated_band_profiles(cls, band, edge_per_l)]
        n += len(fits)
        passed = sum(f.passable for f in fits)
        rows.append({"class": cls, "band": band, "samples": len(fits), "passable": passed, "share": passed / len(fits)})
        print(f"{cls:<12}{band:<8}{len(fits):>8}{passed:>10}{passed / len(fits):>8.0%}")
    print(f"({n} sections in {time.perf_counter() - t0:.1f} s: {(time.perf_counter() - t0) / n:.3f} s per section)")
    circle = smallest_passable(lambda r: [CircleProfile(r)], 0.05, 0.30, margin)
    tri_flat = smallest_passable(lambda a: [TriangleProfile(edge=a)], 0.30, 0.90, margin)
    tri_all = smallest_passable(lambda a: [TriangleProfile(edge=a, rotation_deg=r) for r in np.arange(0, 120, 15)],
                                0.30, 0.90, margin)
    half = {z: smallest_passable(lambda r: [HalfCircleProfile(r, z)], 0.10, 0.45, margin) for z in (1, -1)}
    print(f"smallest passable circle radius {circle:.3f} m")
    print(f"smallest passable triangle edge {tri_flat:.3f} m at rotation 0 (flat floor), {tri_all:.3f} m at every "
          f"rotation 0..105 deg step 15 (l = edge / {edge_per_l or math.sqrt(3):.4f})")
    print(f"smallest passable half-circle radius {half[1]:.3f} m (z_normal +1, vault), {half[-1]:.3f} m (-1, trough)")
    worst_rot = min(np.arange(0, 120, 15), key=lambda r: articulated_passability(
        TriangleProfile(edge=tri_all, rotation_deg=r), margin).clearance)
    plot_postures(out, [("circle", CircleProfile(circle)), ("triangle, rotation 0", TriangleProfile(edge=tri_flat)),
                        ("triangle, tightest rotation", TriangleProfile(edge=tri_all, rotation_deg=float(worst_rot))),
                        ("half-circle vault", HalfCircleProfile(half[1], 1)),
                        ("half-circle trough", HalfCircleProfile(half[-1], -1)),
                        ("gap, high band's hardest", GapProfile(0.40, 15.0))], margin)
    print(f"wrote {out}")
    return {"rows": rows, "circle_radius": circle, "triangle_edge_flat": tri_flat, "triangle_edge_all": tri_all,
            "half_circle_radius": half}
