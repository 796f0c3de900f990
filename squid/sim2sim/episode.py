"""One trial in MuJoCo: the TunnelRobot step (explicit PD at 200 Hz, policy at 50 Hz), observations, commands,
terminations and the per-trial record of ``squid.eval.protocol.run_episodes``, all from MuJoCo's own state.

Privileged terms: friction and added mass are the trial's draws (as the env's), foot contacts are MuJoCo contact
forces above ``rewards.contact_force_threshold`` on the foot geoms, clearances are the base height over the
walkway's floor and under its ceiling at the nearest centreline point (as the env). Contact forces are read
after the policy step's last substep, summed per robot geom as world vectors (Newton's SensorContact total_force).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from squid.eval.metrics import FAILURE_REASONS
from squid.sim2sim.scene import build_scene
from squid.sim2sim.sensors import DepthCamera, HeightScan, normalize_depth, quat_to_mat


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _match(name: str, keys) -> bool:
    return any(k in name for k in keys)


@dataclass
class TrialSpec:
    """What one trial runs: the course data, the forward-speed command and the per-trial draws."""

    course: object  # CourseData
    speed: float
    friction: float
    added_mass: float
    seed: int = 0
    trial: int = 0
    band: str = ""
    col: int = 0
    extra: dict = field(default_factory=dict)


class MujocoTunnelTrial:
    """The Go2 on one course in MuJoCo, stepping a policy as TunnelRobot does (one env, numpy)."""

    def __init__(self, env_cfg: dict, spec: TrialSpec, depth: bool = False, recorder=None):
        self.cfg, self.spec, self.recorder = env_cfg, spec, recorder
        c = env_cfg
        self.scene = build_scene(spec.course, c["asset"], c["sim"], friction=spec.friction,
                                 panel_friction=c["tunnel"].get("panel_friction", 0.5), added_mass=spec.added_mass)
        self.m = self.scene.model
        self.d = mujoco.MjData(self.m)
        self.dt = float(c["sim"]["dt"])
        self.decimation = int(c["control"]["decimation"])
        self.step_dt = self.dt * self.decimation
        self.max_steps = int(math.ceil(float(c["env"]["episode_length_s"]) / self.step_dt))
        names = self.scene.dof_names
        per = lambda d: np.array([next(v for k, v in d.items() if k in n) for n in names], dtype=float)  # noqa: E731
        self.default = per(c["init_state"]["default_joint_angles"])
        self.kp, self.kd = per(c["control"]["stiffness"]), per(c["control"]["damping"])
        tl = c["asset"].get("torque_limits") or {}
        self.effort = np.array([next((v for k, v in tl.items() if k in n), e) for n, e in zip(names, self.scene.effort)])
        self.action_scale = float(c["control"]["action_scale"])
        self.clip_actions = float(c["normalization"]["clip_actions"])
        self.clip_obs = float(c["normalization"]["clip_observations"])
        self.sc = c["normalization"]["obs_scales"]
        hs = c["height_scan"]
        self.height_scan = HeightScan(hs["points_x"], hs["points_y"], hs["max_dist"]) if hs.get("enable", True) else None
        self.scan_offset = float(hs.get("offset", 0.0))
        dc = c["depth"]
        self.camera = DepthCamera(dc["width"], dc["height"], dc["hfov_deg"], dc["max_range"], dc["pitch_down_deg"]) if depth else None
        bodies = self.scene.geom_body_name
        a = c["asset"]
        self.foot = np.array([_match(b, [a["foot_name"]]) for b in bodies])
        self.penalised = np.array([_match(b, a["penalize_contacts_on"]) for b in bodies]) & ~self.foot
        self.terminal = np.array([_match(b, a["terminate_after_contacts_on"]) for b in bodies])
        self.geom_row = -np.ones(self.m.ngeom, dtype=int)
        self.geom_row[self.scene.robot_geoms] = np.arange(len(self.scene.robot_geoms))
        self.foot_rows = np.flatnonzero(self.foot)  # FL, FR, RL, RR: body order of the URDF
        self.reset()

    # ---------------------------------------------------------------------------------------- state
    def reset(self) -> None:
        c, sp = self.cfg, self.spec
        rng = np.random.default_rng([int(sp.seed), int(sp.trial), 17])
        mujoco.mj_resetData(self.m, self.d)
        spawn = sp.course.spawn(float(c["tunnel"]["spawn_s"]), float(c["tunnel"]["spawn_height"]))
        self.d.qpos[0:3], self.d.qpos[3:7] = spawn["pos"], spawn["quat"]
        noise = rng.uniform(-1.0, 1.0, 12) * float(c["init_state"]["joint_pos_noise"])
        self.d.qpos[7:] = np.clip(self.default + noise, self.scene.lower, self.scene.upper)
        self.d.qvel[0:6] = rng.uniform(-1.0, 1.0, 6) * float(c["init_state"]["root_vel_noise"])
        mujoco.mj_forward(self.m, self.d)
        self.actions = np.zeros(12)
        self.progress = 0.0
        self.episode_length = 0
        self.energy = 0.0
        self.collisions = 0.0
        self.touching = np.zeros(len(self.scene.robot_geoms), dtype=bool)
        self.commands = np.array([float(sp.speed), 0.0, 0.0])
        self._refresh()
        self.start = self.progress
        self._steer()  # the env's first observation carries a random yaw draw; here the heading command
        self.force_norm = np.zeros(len(self.scene.robot_geoms))
        self.in_contact = self.force_norm > 1.0

    def _refresh(self) -> None:
        d, cd = self.d, self.spec.course
        self.base_pos = d.qpos[0:3].copy()
        self.R = quat_to_mat(d.qpos[3:7])
        self.base_lin_vel = self.R.T @ d.qvel[0:3]
        self.base_ang_vel = d.qvel[3:6].copy()  # MuJoCo's free-joint angular velocity is in the body frame
        self.projected_gravity = self.R.T @ np.array([0.0, 0.0, -1.0])
        self.dof_pos, self.dof_vel = d.qpos[7:].copy(), d.qvel[6:].copy()
        k = cd.nearest(self.base_pos)
        self.cl_index, self.cl_point, self.cl_tangent = k, cd.points[k], cd.tangents[k]
        self.progress = max(self.progress, float(cd.s[k]))
        self.floor_clearance = self.base_pos[2] - cd.floor[k]
        self.ceiling_clearance = cd.ceiling[k] - self.base_pos[2]
        self.lateral_error = float(np.linalg.norm((self.base_pos - self.cl_point)[:2]))

    def _contacts(self) -> None:
        """Sum world-frame contact forces per robot geom (contacts with the course only)."""
        m, d = self.m, self.d
        F = np.zeros((len(self.scene.robot_geoms), 3))
        f6 = np.zeros(6)
        for i in range(d.ncon):
            con = d.contact[i]
            r1, r2 = self.geom_row[con.geom1], self.geom_row[con.geom2]
            if (r1 >= 0) == (r2 >= 0):
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            fw = con.frame.reshape(3, 3).T @ f6[:3]  # force on geom2 from geom1, world frame
            if r2 >= 0:
                F[r2] += fw
            else:
                F[r1] -= fw
        self.force_norm = np.linalg.norm(F, axis=1)
        self.in_contact = self.force_norm > float(self.cfg["rewards"]["contact_force_threshold"])

    def _steer(self) -> None:
        cmd = self.cfg["commands"]
        t = self.cl_tangent
        tyaw = math.atan2(t[1], t[0])
        left = np.array([-math.sin(tyaw), math.cos(tyaw)])
        lateral = float(np.dot(self.base_pos[:2] - self.cl_point[:2], left))
        target = tyaw - math.atan(float(cmd["lateral_gain"]) * lateral)
        fwd = self.R[:, 0]
        err = _wrap(target - math.atan2(fwd[1], fwd[0]))
        lo, hi = cmd["ranges"]["ang_vel_yaw"]
        self.commands[2] = float(np.clip(float(cmd["heading_gain"]) * err, lo, hi))

    # ---------------------------------------------------------------------------------------- outputs
    def observations(self) -> dict:
        sc = self.sc
        cmd_scale = np.array([sc["lin_vel"], sc["lin_vel"], sc["ang_vel"]])
        proprio_tail = [self.base_ang_vel * sc["ang_vel"], self.projected_gravity, self.commands * cmd_scale,
                        (self.dof_pos - self.default) * sc["dof_pos"], self.dof_vel * sc["dof_vel"], self.actions]
        out = {"student": np.clip(np.concatenate(proprio_tail), -self.clip_obs, self.clip_obs)}
        parts = [self.base_lin_vel * sc["lin_vel"]] + proprio_tail
        if self.height_scan is not None:
            h = self.height_scan(self.m, self.d, self.base_pos, self.R)
            parts.append(np.clip(h + self.scan_offset, -1.0, 1.0) * sc["height_measurements"])
        parts += [np.array([self.spec.friction]), np.array([self.spec.added_mass]),
                  self.in_contact[self.foot_rows].astype(float), np.array([self.floor_clearance, self.ceiling_clearance])]
        out["policy"] = np.clip(np.concatenate(parts), -self.clip_obs, self.clip_obs)
        if self.camera is not None:
            self.depth_m = self.camera(self.m, self.d, self.base_pos, self.R)
            out["depth"] = normalize_depth(self.depth_m, self.camera.max_range)
        return out

    # ---------------------------------------------------------------------------------------- step
    def step(self, actions: np.ndarray) -> dict | None:
        """Apply one policy action; return the trial's record if the episode ended, else None."""
        finite = bool(np.all(np.isfinite(actions)))
        self.actions = np.clip(actions, -self.clip_actions, self.clip_actions) if finite else np.zeros(12)
        target = self.default + self.action_scale * self.actions
        m, d = self.m, self.d
        self.abs_tau = np.zeros(12)
        for _ in range(self.decimation):
            tau = np.clip(self.kp * (target - d.qpos[7:]) - self.kd * d.qvel[6:], -self.effort, self.effort)
            d.qfrc_applied[6:] = tau
            self.abs_tau += np.abs(tau) * self.dt
            mujoco.mj_step(m, d)
        self.episode_length += 1
        self._contacts()
        self._refresh()
        self.energy += float(self.abs_tau.sum())
        self._steer()
        touching = self.in_contact & self.penalised
        self.collisions += float(np.sum(touching & ~self.touching))
        self.touching = touching
        tm = self.cfg["termination"]
        reasons = {"contact": bool(np.any((self.force_norm > float(tm["body_force"])) & self.terminal)),
                   "orientation": bool(self.projected_gravity[2] > -math.cos(float(tm["max_tilt"]))),
                   "left_tunnel": self.lateral_error > float(self.cfg["tunnel"]["max_lateral_error"])}
        success = self.progress >= self.spec.course.length - float(self.cfg["tunnel"]["exit_margin"])
        timeout = self.episode_length >= self.max_steps
        if self.recorder is not None:
            self.recorder(self)
        if not (any(reasons.values()) or success or timeout or not finite):
            return None
        failed = any(reasons.values()) or not finite
        reason = next((k for k in FAILURE_REASONS if reasons[k]), "nonfinite" if not finite else "")
        return {"success": bool(success), "failed": bool(failed), "timeout": bool(timeout and not success),
                "time": self.episode_length * self.step_dt, "progress": self.progress, "start": self.start,
                "course_length": self.spec.course.length, "collisions": self.collisions, "energy": self.energy,
                "reason": reason, "truncated": False, "steps": self.episode_length}

    def live_record(self) -> dict:
        """The record of a trial cut by a step limit (neither success nor failure), as run_episodes keeps it."""
        return {"success": False, "failed": False, "timeout": False, "time": self.episode_length * self.step_dt,
                "progress": self.progress, "start": self.start, "course_length": self.spec.course.length,
                "collisions": self.collisions, "energy": self.energy, "reason": "", "truncated": True,
                "steps": self.episode_length}


def run_trial(policy, env_cfg: dict, spec: TrialSpec, max_steps: int | None = None, recorder=None) -> dict:
    """Run ``policy`` (ExpertPolicy or StudentJitPolicy) for one trial; return its record."""
    student = getattr(policy, "kind", "ppo") == "student"
    trial = MujocoTunnelTrial(env_cfg, spec, depth=student, recorder=recorder)
    policy.reset()
    limit = int(max_steps or trial.max_steps + 1)
    for _ in range(limit):
        obs = trial.observations()
        a = policy(obs["student"], obs["depth"]) if student else policy(obs["policy"])
        rec = trial.step(a)
        if rec is not None:
            return rec
    return trial.live_record()
