"""The MuJoCo scene of one trial: the Go2 (``robot.py``) inside one course, 200 Hz, Newton's solver settings.

Contact geometry: every convex panel of the course, boxes as box geoms and the others as mesh geoms of their
hull vertices (MuJoCo convexifies meshes; the Newton env's default "window" mode instead fits oriented boxes to
the curved panels). Sensing geometry: the course's inner triangle mesh as a non-colliding geom in its own group,
the surface the env's Warp ray casts use. Robot geoms never collide with each other (Newton: self_collisions
off). Solver: Newton's SolverMuJoCo defaults as the env builds it (Newton solver, pyramidal cone,
implicitfast, 10 iterations, 20 line-search iterations); contacts come from MuJoCo's own collision detection
with zero margin, where the env uses Newton's collision pipeline with a 1 cm contact gap.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from squid.sim2sim.robot import ROBOT_GROUP, add_go2, parse_urdf

PANEL_GROUP = 3  # course panels (contact)
SENSE_GROUP = 4  # inner mesh (ray casts only)
ROBOT_BITS, WORLD_BITS = 1, 2


@dataclass
class Scene:
    """The compiled model with the indices the episode needs."""

    model: mujoco.MjModel
    dof_names: list
    effort: np.ndarray  # (12,) URDF effort limits [N m]
    lower: np.ndarray
    upper: np.ndarray
    base_body: int
    robot_geoms: np.ndarray  # geom ids of the robot
    geom_body_name: list  # per robot geom: its body name
    robot_mass: float


def build_scene(course_data=None, asset_cfg: dict | None = None, sim_cfg: dict | None = None, friction: float = 0.875,
                panel_friction: float = 0.5, added_mass: float = 0.0) -> Scene:
    """Compile the Go2 (and, if given, the placed course of a ``CourseData``) into one MjModel."""
    asset_cfg = asset_cfg or {}
    sim_cfg = sim_cfg or {}
    armature = asset_cfg.get("armature", {"hip": 0.004026, "thigh": 0.004026, "calf": 0.009059})
    spec = mujoco.MjSpec()
    spec.modelname = "go2_sim2sim"
    o = spec.option
    o.timestep = float(sim_cfg.get("dt", 0.005))
    o.gravity = list(sim_cfg.get("gravity", [0.0, 0.0, -9.81]))
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    o.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    o.solver = mujoco.mjtSolver.mjSOL_NEWTON
    o.iterations = int(sim_cfg.get("solver_iterations", 10))
    o.ls_iterations = int(sim_cfg.get("solver_ls_iterations", 20))
    urdf = parse_urdf()
    add_go2(spec, armature, urdf)
    for g in spec.geoms:
        g.contype, g.conaffinity = ROBOT_BITS, WORLD_BITS
        g.friction = [float(friction), 0.005, 0.0001]
        g.condim = 3
    if course_data is not None:
        _add_course(spec, course_data, panel_friction)
    m = spec.compile()
    base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, urdf.root)
    m.body_mass[base] += float(added_mass)  # inertia unchanged, as the env's randomisation
    rev = urdf.revolute
    robot_geoms = np.flatnonzero(m.geom_group == ROBOT_GROUP)
    names = [m.body(m.geom_bodyid[g]).name for g in robot_geoms]
    return Scene(m, [j.name for j in rev], np.array([j.effort for j in rev]), np.array([j.lower for j in rev]),
                 np.array([j.upper for j in rev]), base, robot_geoms, names, float(m.body_mass[1:].sum()))


def _add_course(spec: mujoco.MjSpec, cd, panel_friction: float) -> None:
    wb = spec.worldbody
    off = np.asarray(cd.offset, dtype=float)
    common = dict(contype=WORLD_BITS, conaffinity=ROBOT_BITS, group=PANEL_GROUP, condim=3,
                  friction=[float(panel_friction), 0.005, 0.0001], rgba=[0.6, 0.6, 0.6, 0.3])
    for k, piece in enumerate(cd.course.pieces):
        if piece.is_box:
            x, y, z, w = (float(v) for v in piece.quat_xyzw)
            wb.add_geom(name=f"panel_{k}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=np.asarray(piece.center) + off,
                        quat=[w, x, y, z], size=np.asarray(piece.half_extents, dtype=float), **common)
        else:
            v = np.asarray(piece.vertices, dtype=float) + off
            c = v.mean(axis=0)
            spec.add_mesh(name=f"hull_{k}", uservert=(v - c).ravel().tolist())
            wb.add_geom(name=f"panel_{k}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"hull_{k}", pos=c, **common)
    mv = np.asarray(cd.mesh.vertices, dtype=float)
    mesh = spec.add_mesh(name="tunnel_inner", uservert=mv.ravel().tolist(),
                         userface=np.asarray(cd.mesh.faces, dtype=int).ravel().tolist())
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    wb.add_geom(name="tunnel_inner", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="tunnel_inner", contype=0, conaffinity=0,
                group=SENSE_GROUP, rgba=[0.8, 0.7, 0.5, 1.0])
