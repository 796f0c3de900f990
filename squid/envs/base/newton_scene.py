"""Newton scene of N robot worlds: model building, MuJoCo-Warp solver, contacts, explicit PD, graph stepping.

Kept out of the env class so that the task logic (observations, rewards, resets) never touches builders or
solvers. All buffers are allocated once; ``step`` launches the same kernels every call, so one policy step
(``decimation`` physics steps) can be captured as a Warp graph on CUDA and on the CPU.
"""

from __future__ import annotations

import fnmatch
from typing import Callable

import numpy as np
import torch
import warp as wp

import newton
from newton.sensors import SensorContact


@wp.kernel
def pd_torque_kernel(
    joint_q: wp.array[wp.float32],
    joint_qd: wp.array[wp.float32],
    target: wp.array2d[wp.float32],
    kp: wp.array2d[wp.float32],
    kd: wp.array2d[wp.float32],
    limit: wp.array2d[wp.float32],
    coords_per_world: int,
    dofs_per_world: int,
    dt: float,
    joint_f: wp.array[wp.float32],
    torque: wp.array2d[wp.float32],
    abs_torque_dt: wp.array2d[wp.float32],
):
    """Write tau = clip(kp (q* - q) - kd qd, +-limit) [N m] into joint_f and keep it, and sum |tau| dt."""
    w, j = wp.tid()
    # the 7 free-joint coordinates (6 DoFs) of the floating base come first in each world
    q = joint_q[w * coords_per_world + 7 + j]
    qd = joint_qd[w * dofs_per_world + 6 + j]
    tau = kp[w, j] * (target[w, j] - q) - kd[w, j] * qd
    tau = wp.clamp(tau, -limit[w, j], limit[w, j])
    joint_f[w * dofs_per_world + 6 + j] = tau
    torque[w, j] = tau
    abs_torque_dt[w, j] = abs_torque_dt[w, j] + wp.abs(tau) * dt


def shape_mask(labels: list[str], names: list[str]) -> np.ndarray:
    """Return, per robot shape (its body label), whether its body's name contains any of ``names``."""
    return np.array([_match(lbl, names) for lbl in labels], dtype=bool)


def _match(label: str, names: list[str]) -> bool:
    """Tell whether the last path element of a Newton label contains any of the given substrings."""
    leaf = label.split("/")[-1]
    return any(n in leaf for n in names)


def _per_joint(values: dict, joint_names: list[str], what: str, default: float | None = None) -> np.ndarray:
    """Resolve a {substring: value} config dict into one value per joint, in joint order."""
    out = []
    for name in joint_names:
        hits = [v for k, v in values.items() if k in name]
        if not hits:
            if default is None:
                raise ValueError(f"no {what} given for joint '{name}' (config keys: {sorted(values)})")
            hits = [default]
        out.append(float(hits[0]))
    return np.asarray(out, dtype=np.float32)


BROAD_PHASES = ("auto", "explicit", "sap", "nxn")


def choose_broad_phase(sim_cfg, pair_count: int, num_envs: int) -> str:
    """Return Newton's broad-phase mode for ``sim.broad_phase``; "auto" picks "explicit" when few pairs exist.

    "explicit" tests the AABBs of the shape pairs the collision filters allow (``pair_count``, listed once at
    build time) and needs no per-step sort; with the per-world collision window that is ~7k pairs per world
    and cheaper than sort-and-sweep ("sap", 54 % of the tunnel step's GPU time at 4096 envs, docs/PERFORMANCE.md).
    A grid shared by every world lists every panel against every robot, so "auto" keeps "sap" there. The default
    limit (16,384 pairs per world) stays under the 20,000 at which Newton itself warns that explicit pairs are many.
    """
    mode = str(getattr(sim_cfg, "broad_phase", "auto"))
    if mode not in BROAD_PHASES:
        raise ValueError(f"sim.broad_phase must be one of {', '.join(BROAD_PHASES)}, got {mode!r}")
    if mode != "auto":
        return mode
    limit = int(getattr(sim_cfg, "explicit_pairs_per_world_max", 16384))
    return "explicit" if pair_count <= limit * max(int(num_envs), 1) else "sap"


class NewtonScene:
    """Own the Newton model, solver, collision pipeline, contact sensor and PD buffers of ``num_envs`` worlds."""

    def __init__(self, cfg, num_envs: int, device: str, add_static_geometry: Callable | None = None,
                 add_world_geometry: Callable | None = None):
        """Build ``num_envs`` worlds; ``add_static_geometry(builder)`` adds shapes shared by every world (body -1,
        world -1), ``add_world_geometry(builder)`` adds static shapes to the template world (one copy per world)."""
        self.cfg = cfg
        self.num_envs = num_envs
        self.device = wp.get_device(device)
        self.dt = float(cfg.sim.dt)
        self.decimation = int(cfg.control.decimation)
        if self.decimation % 2:
            # even substep counts bring state_0 back to the same buffer after each replay (graph-safe)
            raise ValueError(f"control.decimation must be even for graph stepping, got {self.decimation}")

        robot = self._build_robot()
        if add_world_geometry is not None:
            add_world_geometry(robot)
        self.shape_stride = robot.shape_count  # model shapes per world: the robot's, then the per-world statics
        scene = newton.ModelBuilder(gravity=tuple(float(g) for g in cfg.sim.gravity))
        newton.solvers.SolverMuJoCo.register_custom_attributes(scene)
        scene.replicate(robot, copy_count=num_envs)
        if cfg.sim.ground_plane:
            scene.add_ground_plane(cfg=newton.ModelBuilder.ShapeConfig(mu=float(cfg.sim.ground_friction)))
        if add_static_geometry is not None:
            add_static_geometry(scene)
        self.model = scene.finalize(device=self.device)

        self.solver = newton.solvers.SolverMuJoCo(
            self.model,
            use_mujoco_contacts=False,
            iterations=int(cfg.sim.solver_iterations),
            ls_iterations=int(cfg.sim.solver_ls_iterations),
            nconmax=int(cfg.sim.nconmax),
            njmax=int(cfg.sim.njmax),
        )
        self._quiet_iteration_warnings()
        # explicit capacities: Newton's estimates scale with (robot + static shapes)^2 per world, which for a grid
        # of ~10k tunnel panels exceeds 2^31 entries; real candidates are a few hundred per world
        self.broad_phase = choose_broad_phase(cfg.sim, self.model.shape_contact_pair_count, num_envs)
        self.pipeline = newton.CollisionPipeline(
            self.model, broad_phase=self.broad_phase,
            rigid_contact_max=num_envs * int(cfg.sim.rigid_contacts_per_world),
            shape_pairs_max=num_envs * int(cfg.sim.shape_pairs_per_world),
        )
        self.contacts = self.pipeline.contacts()
        self.sensor = SensorContact(self.model, sensing_shapes=self.sensed_shapes, request_contact_attributes=False)
        kinds = set(self.sensor.solver_observable_kinds) | {newton.solvers.SolverMuJoCo.ObservableKind.OVERFLOW}
        self.observables = self.solver.observables(kinds=kinds, contacts=self.contacts)

        self.state_0 = self.model.state()
        self.state_1 = self.model.state()
        self.control = self.model.control()
        newton.eval_fk(self.model, self.model.joint_q, self.model.joint_qd, self.state_0)

        n, j = num_envs, self.num_dof
        self.coords_per_world = self.model.joint_coord_count // n
        self.dofs_per_world = self.model.joint_dof_count // n
        self.bodies_per_world = self.model.body_count // n
        self.target = wp.array(np.tile(self.default_dof_pos, (n, 1)), dtype=wp.float32, device=self.device)
        self.kp = wp.array(np.tile(self.kp_np, (n, 1)), dtype=wp.float32, device=self.device)
        self.kd = wp.array(np.tile(self.kd_np, (n, 1)), dtype=wp.float32, device=self.device)
        self.torque_limit = wp.array(np.tile(self.torque_limit_np, (n, 1)), dtype=wp.float32, device=self.device)
        self.torque = wp.zeros((n, j), dtype=wp.float32, device=self.device)
        self.abs_torque_dt = wp.zeros((n, j), dtype=wp.float32, device=self.device)
        self._world_mask_buf = wp.zeros(n + 1, dtype=wp.bool, device=self.device)  # last entry: world -1
        self.graph = None
        self.use_graph = bool(cfg.sim.use_cuda_graph)
        # launches run at the start of every policy step, inside the captured graph (e.g. the collision window)
        self.pre_physics: list[Callable[[], None]] = []

    def _quiet_iteration_warnings(self) -> None:
        """Stop MuJoCo-Warp's per-world printf when a solver or line search hits its iteration cap.

        Hitting the cap is expected with 10/20 iterations and harmless (the overflow bitmask still records it);
        printed from inside the kernels it floods the training log with thousands of lines per step.
        Capacity overflows (contacts, constraints) keep their warnings and raise in the env.
        """
        import mujoco_warp as mjw

        opt = self.solver.mjw_model.opt
        quiet = int(mjw.OverflowType.ITERATIONS) | int(mjw.OverflowType.LS_ITERATIONS)
        opt.warn_overflow = int(opt.warn_overflow) & ~quiet

    # ----------------------------------------------------------------------------------------- building
    def _build_robot(self) -> newton.ModelBuilder:
        """Import the URDF once as the template world and record joint, body and shape metadata."""
        cfg = self.cfg
        b = newton.ModelBuilder()
        newton.solvers.SolverMuJoCo.register_custom_attributes(b)
        b.default_shape_cfg.mu = float(np.mean(cfg.domain_rand.friction_range))
        b.default_shape_cfg.gap = float(cfg.sim.contact_gap)
        path = cfg.asset.file.format(SQUID_ROOT_DIR=_root_dir())
        b.add_urdf(
            path,
            xform=wp.transform(tuple(cfg.init_state.pos), tuple(cfg.init_state.rot)),
            floating=True,
            enable_self_collisions=bool(cfg.asset.self_collisions),
            collapse_fixed_joints=bool(cfg.asset.collapse_fixed_joints),
        )
        joint_labels = [lbl.split("/")[-1] for lbl in b.joint_label]
        revolute = [i for i, t in enumerate(b.joint_type) if t == newton.JointType.REVOLUTE]
        self.dof_names = [joint_labels[i] for i in revolute]
        self.num_dof = len(self.dof_names)
        if self.num_dof != cfg.env.num_actions:
            raise ValueError(f"{path} has {self.num_dof} revolute joints, env.num_actions is {cfg.env.num_actions}")
        self.default_dof_pos = _per_joint(cfg.init_state.default_joint_angles, self.dof_names, "default angle")
        self.kp_np = _per_joint(cfg.control.stiffness, self.dof_names, "stiffness")
        self.kd_np = _per_joint(cfg.control.damping, self.dof_names, "damping")
        armature = _per_joint(cfg.asset.armature, self.dof_names, "armature", default=0.0)
        urdf_limits = np.array([b.joint_effort_limit[b.joint_qd_start[i]] for i in revolute], dtype=np.float32)
        self.torque_limit_np = np.array(
            [
                _per_joint(cfg.asset.torque_limits, [n], "torque limit", default=urdf_limits[k])[0]
                for k, n in enumerate(self.dof_names)
            ],
            dtype=np.float32,
        )
        self.dof_lower = np.array([b.joint_limit_lower[b.joint_qd_start[i]] for i in revolute], dtype=np.float32)
        self.dof_upper = np.array([b.joint_limit_upper[b.joint_qd_start[i]] for i in revolute], dtype=np.float32)
        for k, i in enumerate(revolute):
            qi, di = b.joint_q_start[i], b.joint_qd_start[i]
            b.joint_q[qi] = float(self.default_dof_pos[k])
            b.joint_target_q[qi] = float(self.default_dof_pos[k])
            # torques come from our own PD kernel (known exactly each substep), so MuJoCo's servo is off
            b.joint_target_ke[di] = 0.0
            b.joint_target_kd[di] = 0.0
            b.joint_target_mode[di] = int(newton.JointTargetMode.NONE)
            b.joint_armature[di] = float(armature[k])

        self.body_names = [lbl.split("/")[-1] for lbl in b.body_label]
        self.robot_mass = float(np.sum(b.body_mass))
        shape_body = list(b.shape_body)
        # every robot shape is sensed; rows of the sensor are grouped per world in template order
        self.template_shapes = list(range(len(shape_body)))
        self.shape_is_foot = np.array([_match(b.body_label[s], [cfg.asset.foot_name]) for s in shape_body])
        self.shape_is_penalised = np.array([_match(b.body_label[s], cfg.asset.penalize_contacts_on) for s in shape_body])
        self.shape_body_labels = [b.body_label[s] for s in shape_body]  # per robot shape, for later masks
        self.shape_is_terminal = np.array(
            [_match(b.body_label[s], cfg.asset.terminate_after_contacts_on) for s in shape_body]
        )
        if not self.shape_is_foot.any():
            raise ValueError(f"no body label contains asset.foot_name='{cfg.asset.foot_name}': {self.body_names}")
        # foot order FL, FR, RL, RR as in the body list
        self.foot_shape_rows = np.flatnonzero(self.shape_is_foot)
        self.shapes_per_world = len(shape_body)  # robot shapes per world (the contact sensor's rows)
        self._robot_builder = b
        return b

    @property
    def sensed_shapes(self) -> list[int]:
        """Return the model shape indices of every robot shape of every world (worlds are contiguous)."""
        return [w * self.shape_stride + s for w in range(self.num_envs) for s in self.template_shapes]

    @property
    def robot_shape_rows(self) -> np.ndarray:
        """Return the model shape indices of the robot shapes, (num_envs, shapes_per_world)."""
        return np.arange(self.num_envs)[:, None] * self.shape_stride + np.arange(self.shapes_per_world)[None, :]

    def body_index(self, pattern: str) -> int:
        """Return the template index of the first body whose label leaf matches a glob pattern."""
        for i, name in enumerate(self.body_names):
            if fnmatch.fnmatch(name, pattern):
                return i
        raise KeyError(f"no body matches '{pattern}' (bodies: {self.body_names})")

    # ----------------------------------------------------------------------------------------- stepping
    def _physics_steps(self) -> None:
        """Run ``decimation`` physics steps with PD torques; leaves the result in ``state_0``."""
        self.abs_torque_dt.zero_()
        for launch in self.pre_physics:
            launch()
        for _ in range(self.decimation):
            wp.launch(
                pd_torque_kernel,
                dim=(self.num_envs, self.num_dof),
                inputs=[
                    self.state_0.joint_q,
                    self.state_0.joint_qd,
                    self.target,
                    self.kp,
                    self.kd,
                    self.torque_limit,
                    self.coords_per_world,
                    self.dofs_per_world,
                    self.dt,
                ],
                outputs=[self.control.joint_f, self.torque, self.abs_torque_dt],
                device=self.device,
            )
            self.state_0.clear_forces()
            self.pipeline.collide(self.state_0, self.contacts)
            self.solver.step(self.state_0, self.state_1, self.control, self.contacts, self.dt, observables=self.observables)
            self.state_0, self.state_1 = self.state_1, self.state_0
        self.sensor.update(self.state_0, self.contacts, observables=self.observables)

    def step(self) -> None:
        """Advance one policy step; the first call runs eagerly (compiles), later calls replay a graph."""
        with wp.ScopedDevice(self.device):
            if self.graph is not None:
                wp.capture_launch(self.graph)
                return
            self._physics_steps()
            if self.use_graph:
                with wp.ScopedCapture() as capture:
                    self._physics_steps()
                self.graph = capture.graph

    # ----------------------------------------------------------------------------------------- exact resume
    # MuJoCo's state across steps beyond the joint state: the solver's warm start and the applied-force inputs
    # (what SolverMuJoCo.reset clears per world), plus its own copy of the joint state and time
    SOLVER_STATE = ("qpos", "qvel", "qacc", "qacc_warmstart", "qfrc_applied", "xfrc_applied", "ctrl", "act", "time")

    def _physics_arrays(self) -> dict[str, wp.array]:
        """Return every Warp array the next step reads that earlier steps wrote: both Newton states, the
        control, and MuJoCo-Warp's carried data (contacts and sensor outputs are recomputed each substep)."""
        arrays = {}
        for prefix, obj in (("state_0", self.state_0), ("state_1", self.state_1), ("control", self.control)):
            arrays.update({f"{prefix}.{k}": v for k, v in vars(obj).items() if isinstance(v, wp.array)})
        data = self.solver.mjw_data
        arrays.update({f"mjw.{k}": getattr(data, k) for k in self.SOLVER_STATE
                       if isinstance(getattr(data, k, None), wp.array)})
        return arrays

    def physics_state(self) -> dict[str, torch.Tensor]:
        """Return CPU copies of the physics state (``_physics_arrays``), for an exact resume."""
        return {k: wp.to_torch(a).detach().clone().cpu() for k, a in self._physics_arrays().items() if a.size}

    def set_physics_state(self, saved: dict[str, torch.Tensor]) -> None:
        """Write a ``physics_state`` back in place (the captured step graph keeps pointing at the same arrays)."""
        for k, a in self._physics_arrays().items():
            if a.size and k in saved:
                wp.to_torch(a).copy_(saved[k])

    def reset_worlds(self, mask: wp.array) -> None:
        """Refresh body poses of the masked worlds from their (already written) joint state; clear warm starts."""
        newton.eval_fk(self.model, self.state_0.joint_q, self.state_0.joint_qd, self.state_0, mask=mask)
        self.solver.reset(self.state_0, world_mask=self._world_mask(mask), flags=0)

    def _world_mask(self, mask: wp.array) -> wp.array:
        """Extend a per-env mask by the global world's entry (False), as SolverMuJoCo.reset wants."""
        wp.copy(self._world_mask_buf, mask, count=self.num_envs)
        return self._world_mask_buf


def _root_dir() -> str:
    """Return the repository root (where resources/ lives)."""
    from squid import SQUID_ROOT_DIR

    return SQUID_ROOT_DIR
