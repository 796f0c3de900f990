"""``LeggedRobot``: a legged-gym-style velocity-tracking task on Newton that speaks rsl-rl's VecEnv contract.

The env owns task logic only: actions -> PD targets, observations, rewards, terminations, command resampling
and per-env resets. Scene building, solver and graph stepping live in ``NewtonScene``; rewards are the
``_reward_<name>`` methods of ``LeggedRewards``, switched on by non-zero scales. Nothing in ``step`` copies to
the host: resets are masked tensor writes, so the whole step can run on the GPU without synchronising.
"""

from __future__ import annotations

import numpy as np
import torch
import warp as wp
from tensordict import TensorDict

from rsl_rl.env import VecEnv

from squid.envs.base.exact_state import config_fingerprint, load_tensors, tensors_of
from squid.envs.base.newton_scene import NewtonScene
from squid.envs.base.observations import ObsGroup, ObsTerm
from squid.envs.base.rewards import LeggedRewards
from squid.envs.base.step_graph import StepGraph
from squid.utils.checkpoint import generator_state, set_generator_state
from squid.utils.math import quat_rotate_inverse, wrap_to_pi, yaw_from_quat

# MuJoCo-Warp NEFC | NJMAX_NNZ | BROADPHASE | NARROWPHASE | NVMAX, and Newton's CONTACT_PIPELINE | SOLVER_NCONMAX
CAPACITY_OVERFLOW_BITS = 1 | 2 | 4 | 8 | 128 | 65536 | 131072


class LeggedRobot(LeggedRewards, VecEnv):
    """Velocity-tracking legged robot in ``num_envs`` Newton worlds (one robot per world)."""

    def __init__(self, cfg, device: str | None = None, scene_geometry=None, world_geometry=None):
        self.cfg = cfg
        self.device = torch.device(device or cfg.sim.device)
        self.num_envs = int(cfg.env.num_envs)
        self.num_actions = int(cfg.env.num_actions)
        self.step_dt = float(cfg.sim.dt) * int(cfg.control.decimation)
        self.max_episode_length_s = float(cfg.env.episode_length_s)
        self.max_episode_length = int(np.ceil(self.max_episode_length_s / self.step_dt))
        self.common_step_counter = 0
        self.overflow_check_interval = int(cfg.sim.overflow_check_interval)
        self.seed = int(cfg.seed)
        torch.manual_seed(self.seed)
        self._rng = np.random.default_rng(self.seed)

        wp.config.quiet = True
        wp.init()
        self.wp_device = "cpu" if self.device.type == "cpu" else f"cuda:{self.device.index or 0}"
        if self.device.type == "cuda":
            # torch runs on Warp's stream, so kernels, graph replays and tensor ops are ordered without syncs
            torch.cuda.set_stream(wp.stream_to_torch(wp.get_stream(self.wp_device)))
        self.scene = NewtonScene(cfg, self.num_envs, self.wp_device, add_static_geometry=scene_geometry,
                                 add_world_geometry=world_geometry)
        self._bind_views()
        self._init_buffers()
        self._randomize_physics()
        self.obs_groups = self._make_observation_groups()
        self._prepare_rewards()
        self.reset_idx(torch.ones(self.num_envs, dtype=torch.bool, device=self.device))
        self.scene.step()  # compile and capture once; physics then runs from the reset state
        self.reset_idx(torch.ones(self.num_envs, dtype=torch.bool, device=self.device))
        self._refresh_state()
        self.obs_buf = self.compute_observations()
        self.step_graph = StepGraph.for_env(self)

    # ------------------------------------------------------------------------------------------ set-up
    def _bind_views(self) -> None:
        """Make zero-copy torch views of the Newton state and PD buffers (they stay valid across steps)."""
        s, n = self.scene, self.num_envs
        self.joint_q = wp.to_torch(s.state_0.joint_q).view(n, s.coords_per_world)
        self.joint_qd = wp.to_torch(s.state_0.joint_qd).view(n, s.dofs_per_world)
        self.dof_target = wp.to_torch(s.target)
        self.torques = wp.to_torch(s.torque)
        self.abs_torque_dt = wp.to_torch(s.abs_torque_dt)
        self.contact_forces = wp.to_torch(s.sensor.total_force).view(n, s.shapes_per_world, 3)
        self.overflow = wp.to_torch(s.observables.overflow)

    def _init_buffers(self) -> None:
        """Allocate every task buffer once, so ``step`` only updates them in place."""
        n, d, dev = self.num_envs, self.device, self.device
        s = self.scene
        self.default_dof_pos = torch.tensor(s.default_dof_pos, device=dev)
        self.dof_lower = torch.tensor(s.dof_lower, device=dev)
        self.dof_upper = torch.tensor(s.dof_upper, device=dev)
        mid, half = 0.5 * (self.dof_lower + self.dof_upper), 0.5 * (self.dof_upper - self.dof_lower)
        self.soft_dof_lower = mid - half * self.cfg.rewards.soft_dof_pos_limit
        self.soft_dof_upper = mid + half * self.cfg.rewards.soft_dof_pos_limit
        self.env_origins = torch.zeros(n, 3, device=dev)
        self.base_init_pos = torch.tensor(self.cfg.init_state.pos, device=dev, dtype=torch.float)
        self.base_init_rot = torch.tensor(self.cfg.init_state.rot, device=dev, dtype=torch.float)
        self.actions = torch.zeros(n, self.num_actions, device=d)
        self.last_actions = torch.zeros_like(self.actions)
        self.last_dof_vel = torch.zeros(n, s.num_dof, device=d)
        self.commands = torch.zeros(n, 3, device=d)  # lin_vel_x [m/s], lin_vel_y [m/s], yaw rate [rad/s]
        self.heading_target = torch.zeros(n, device=d)
        self.feet_air_time = torch.zeros(n, len(s.foot_shape_rows), device=d)
        self.last_foot_contact = torch.zeros(n, len(s.foot_shape_rows), dtype=torch.bool, device=d)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=d)
        self.energy_buf = torch.zeros(n, device=d)  # [N m s] sum_t sum_j |tau| dt of the episode (paper Eq. 2)
        self.reset_buf = torch.zeros(n, dtype=torch.bool, device=d)
        self.time_out_buf = torch.zeros(n, dtype=torch.bool, device=d)
        self.rew_buf = torch.zeros(n, device=d)
        self.foot_rows = torch.tensor(s.foot_shape_rows, device=d, dtype=torch.long)
        self.penalised_shapes = torch.tensor(s.shape_is_penalised & ~s.shape_is_foot, device=d)
        self.rewarded_collision_shapes = self.penalised_shapes  # TunnelRobot narrows it per tunnel class
        self.terminal_shapes = torch.tensor(s.shape_is_terminal, device=d)
        self.gravity_dir = torch.tensor([0.0, 0.0, -1.0], device=d).repeat(n, 1)
        self.obs_scales = self.cfg.normalization.obs_scales
        self.command_scale = torch.tensor(
            [self.obs_scales.lin_vel, self.obs_scales.lin_vel, self.obs_scales.ang_vel], device=d
        )
        self.push_interval = int(np.ceil(self.cfg.domain_rand.push_interval_s / self.step_dt))
        self.resample_interval = int(np.ceil(self.cfg.commands.resampling_time / self.step_dt))
        self.termination_reasons = {"contact": torch.zeros_like(self.reset_buf), "orientation": torch.zeros_like(self.reset_buf),
                                    "nonfinite_action": torch.zeros_like(self.reset_buf)}
        self.nonfinite_action_count = torch.zeros((), dtype=torch.long, device=d)  # envs given NaN/inf actions, ever
        self.action_finite = torch.ones(n, dtype=torch.bool, device=d)  # this step's actions were finite
        self._push_now = torch.zeros((), dtype=torch.bool, device=d)  # set on the host before each step

    def _randomize_physics(self) -> None:
        """Draw per-env friction and added base mass once (legged_gym's start-up randomisation)."""
        s, n, dr = self.scene, self.num_envs, self.cfg.domain_rand
        friction = np.full(n, float(np.mean(dr.friction_range)), dtype=np.float32)
        if dr.randomize_friction:
            friction = self._rng.uniform(*dr.friction_range, size=n).astype(np.float32)
        mu = s.model.shape_material_mu.numpy()
        mu[s.robot_shape_rows] = friction[:, None]  # robot shapes only; per-world statics keep their own
        s.model.shape_material_mu.assign(mu)
        added = np.zeros(n, dtype=np.float32)
        if dr.randomize_base_mass:
            added = self._rng.uniform(*dr.added_mass_range, size=n).astype(np.float32)
        mass = s.model.body_mass.numpy()
        base_rows = np.arange(n) * s.bodies_per_world
        mass[base_rows] += added
        s.model.body_mass.assign(mass)
        inv = s.model.body_inv_mass.numpy()
        inv[base_rows] = 1.0 / mass[base_rows]
        s.model.body_inv_mass.assign(inv)
        import newton

        s.solver.notify_model_changed(newton.ModelFlags.SHAPE_PROPERTIES | newton.ModelFlags.BODY_INERTIAL_PROPERTIES)
        self.friction_coeffs = torch.tensor(friction, device=self.device).unsqueeze(-1)
        self.added_mass = torch.tensor(added, device=self.device).unsqueeze(-1)

    def _make_observation_groups(self) -> dict[str, ObsGroup]:
        """Return the named groups: ``policy`` (noisy proprioception) and ``critic`` (clean + privileged)."""
        sc, ns = self.obs_scales, self.cfg.noise.noise_scales
        proprio = [
            ObsTerm("base_lin_vel", lambda: self.base_lin_vel, sc.lin_vel, ns.lin_vel),
            ObsTerm("base_ang_vel", lambda: self.base_ang_vel, sc.ang_vel, ns.ang_vel),
            ObsTerm("projected_gravity", lambda: self.projected_gravity, 1.0, ns.gravity),
            ObsTerm("commands", lambda: self.commands * self.command_scale),
            ObsTerm("dof_pos", lambda: self.dof_pos - self.default_dof_pos, sc.dof_pos, ns.dof_pos),
            ObsTerm("dof_vel", lambda: self.dof_vel, sc.dof_vel, ns.dof_vel),
            ObsTerm("actions", lambda: self.actions),
        ]
        privileged = [
            ObsTerm("friction", lambda: self.friction_coeffs),
            ObsTerm("added_mass", lambda: self.added_mass),
            ObsTerm("foot_contact", lambda: self.foot_contact.float()),
            ObsTerm("base_height", lambda: self.base_height.unsqueeze(-1)),
        ]
        clip, noise = self.cfg.normalization.clip_observations, self.cfg.noise
        clean = [ObsTerm(t.name, t.fn, t.scale) for t in proprio]
        return {
            "policy": ObsGroup(proprio, clip, noise.add_noise, noise.noise_level),
            "critic": ObsGroup(clean + privileged, clip, False),
        }

    # ------------------------------------------------------------------------------------------ VecEnv
    def get_observations(self) -> TensorDict:
        """Return the current observation groups (rsl-rl calls this once before the first step)."""
        return self.obs_buf

    def step(self, actions: torch.Tensor):
        """Apply actions for one policy step, then return (obs, rewards, dones, extras) with auto-reset.

        Three parts: the actions become PD targets (eager, a few ops), the physics runs as a Warp graph, and
        the task logic after it (``_after_physics``: rewards, terminations, resets, observations, several
        hundred small torch ops) is replayed as one CUDA graph on the GPU (``sim.step_graph``, ``StepGraph``).
        """
        if self.step_graph is not None:
            self.step_graph.prepare(self._graph_key())
        self._apply_actions(actions)
        self.scene.step()
        if self.common_step_counter % self.overflow_check_interval == 0:
            self.check_overflow()
        self.common_step_counter += 1
        if self.cfg.domain_rand.push_robots:
            self._push_now.fill_(self.common_step_counter % self.push_interval == 0)
        if self.step_graph is not None:
            outputs, cloned = self.step_graph.run()
        else:
            outputs, cloned = self._after_physics(), False
        return self._step_outputs(outputs, cloned)

    def _apply_actions(self, actions: torch.Tensor) -> None:
        """Clip the actions into ``self.actions`` and set the PD targets (buffers the graphs read, in place)."""
        clip = self.cfg.normalization.clip_actions
        actions = actions.to(self.device)
        # a NaN or inf action would turn that world's physics, observations and rewards into NaN for good: it is
        # replaced by the default pose, and the env is reset at the end of this step and counted (no host sync)
        self.action_finite.copy_(torch.isfinite(actions).all(dim=-1))
        self.actions.copy_(torch.where(self.action_finite.unsqueeze(-1), torch.clamp(actions, -clip, clip), 0.0))
        self.dof_target.copy_(self.default_dof_pos + self.cfg.control.action_scale * self.actions)

    def _after_physics(self) -> dict[str, torch.Tensor]:
        """Everything of a step after the physics, as named tensors (``StepGraph`` captures this on CUDA).

        Graph-safe: no host reads, fixed shapes, and every tensor carried to the next step is written in place
        (a replay reads the memory the capture saw; tests/envs/base/test_step_graph.py poisons the rest).
        """
        # only capacity bits drop contacts or constraints; solver iteration limits are not failures
        self.overflow_seen |= (self.overflow & CAPACITY_OVERFLOW_BITS).any()
        self.episode_length_buf += 1
        self._refresh_state()
        self.energy_buf += self.abs_torque_dt.sum(dim=-1)
        self._post_physics()
        self.check_termination()
        finite = self.action_finite
        self.termination_reasons["nonfinite_action"] = ~finite
        self.reset_buf |= ~finite
        self.nonfinite_action_count += (~finite).sum()
        self.compute_reward()
        episode = self._episode_extras(self.reset_buf)["episode"]
        self.reset_idx(self.reset_buf)
        self._refresh_state()
        obs = self._observation_groups()
        self.last_actions.copy_(self.actions)
        self.last_dof_vel.copy_(self.dof_vel)
        out = {f"obs/{k}": v for k, v in obs.items()}
        out.update({f"episode/{k}": v for k, v in episode.items()})
        out.update(rew=self.rew_buf, reset=self.reset_buf, time_outs=self.time_out_buf)
        return out

    def _step_outputs(self, out: dict[str, torch.Tensor], cloned: bool) -> tuple:
        """Turn ``_after_physics``'s tensors into rsl-rl's (obs, rewards, dones, extras).

        A graph's outputs live in its memory and the next replay overwrites them, so ``StepGraph`` hands out
        copies (``cloned``); the eager step's are fresh tensors already, except the buffers cloned here.
        """
        obs = TensorDict({k[4:]: v for k, v in out.items() if k.startswith("obs/")},
                         batch_size=[self.num_envs], device=self.device)
        self.obs_buf = self._finish_observations(obs)
        extras = {"episode": {k[8:]: v for k, v in out.items() if k.startswith("episode/")}}
        if cloned:
            extras["time_outs"] = out["time_outs"]
            return self.obs_buf, out["rew"], out["reset"], extras
        extras["time_outs"] = out["time_outs"].clone()
        return self.obs_buf, out["rew"].clone(), out["reset"].clone(), extras

    def _graph_key(self) -> tuple:
        """Host-side settings ``_after_physics`` branches on: a change makes ``StepGraph`` capture again."""
        return ()

    def check_overflow(self) -> None:
        """Raise if any world overflowed its contact or constraint buffers (dropped contacts sink robots)."""
        if bool(self.overflow_seen):  # one host read every overflow_check_interval steps, not every step
            raise RuntimeError(
                f"MuJoCo-Warp contact/constraint buffers overflowed (sim.nconmax={self.cfg.sim.nconmax}, "
                f"sim.njmax={self.cfg.sim.njmax}): raise them, dropped contacts let robots fall through geometry"
            )

    # ------------------------------------------------------------------------------------------ state
    def _refresh_state(self) -> None:
        """Derive base-frame quantities, joint state and contacts from the Newton state views."""
        q, qd = self.joint_q, self.joint_qd
        self.base_pos = q[:, 0:3]
        self.base_quat = q[:, 3:7]
        # one batched rotation of (linear velocity, angular velocity, gravity) instead of three
        world = torch.stack([qd[:, 0:3], qd[:, 3:6], self.gravity_dir], dim=1)
        local = quat_rotate_inverse(self.base_quat.unsqueeze(1), world)
        self.base_lin_vel, self.base_ang_vel, self.projected_gravity = local.unbind(dim=1)
        self.dof_pos = q[:, 7:]
        self.dof_vel = qd[:, 6:]
        self.base_height = self.base_pos[:, 2] - self.env_origins[:, 2]
        force = torch.linalg.vector_norm(self.contact_forces, dim=-1)
        self.shape_in_contact = force > self.cfg.rewards.contact_force_threshold
        self.foot_contact = self.shape_in_contact[:, self.foot_rows]

    def _post_physics(self) -> None:
        """Update air time, resample commands and push robots on their schedules."""
        contact_filt = self.foot_contact | self.last_foot_contact
        self.first_contact = (self.feet_air_time > 0.0) & contact_filt
        self.feet_air_time += self.step_dt
        self.feet_air_time_at_contact = self.feet_air_time * self.first_contact
        self.feet_air_time *= ~contact_filt
        self.last_foot_contact.copy_(self.foot_contact)
        resample = (self.episode_length_buf % self.resample_interval) == 0
        self._resample_commands(resample)
        if self.cfg.commands.heading_command:
            heading = yaw_from_quat(self.base_quat)
            err = wrap_to_pi(self.heading_target - heading)
            self.commands[:, 2] = torch.clamp(self.cfg.commands.heading_gain * err, -1.0, 1.0)
        if self.cfg.domain_rand.push_robots:
            # drawn every step and applied where the host set _push_now: the same ops on every step, so that the
            # step graph needs no host branch (the pushes fall on the same steps as legged_gym's)
            v = self.cfg.domain_rand.max_push_vel_xy
            push = (2.0 * torch.rand(self.num_envs, 2, device=self.device) - 1.0) * v
            self.joint_qd[:, 0:2] = torch.where(self._push_now, push, self.joint_qd[:, 0:2])

    def check_termination(self) -> None:
        """Set ``reset_buf``: a contact on a terminal body, a flip past 90 degrees tilt, or the time limit."""
        contact = (self.shape_in_contact & self.terminal_shapes).any(dim=-1)
        flipped = self.projected_gravity[:, 2] > 0.0
        self.termination_reasons["contact"] = contact
        self.termination_reasons["orientation"] = flipped
        self.time_out_buf.copy_(self.episode_length_buf >= self.max_episode_length)
        self.reset_buf.copy_(contact | flipped | self.time_out_buf)

    def _resample_commands(self, mask: torch.Tensor) -> None:
        """Draw new velocity commands for the masked envs; small planar commands become zero."""
        r, n = self.cfg.commands.ranges, self.num_envs
        new = torch.empty(n, 3, device=self.device)
        for k, (lo, hi) in enumerate([r.lin_vel_x, r.lin_vel_y, r.ang_vel_yaw]):
            new[:, k].uniform_(lo, hi)
        small = torch.linalg.vector_norm(new[:, :2], dim=-1) < self.cfg.commands.small_command_threshold
        new[:, :2] *= (~small).unsqueeze(-1)
        # in-place: buffers made inside rsl-rl's inference_mode must not be replaced (later resets write them)
        self.commands.copy_(torch.where(mask.unsqueeze(-1), new, self.commands))
        heading = torch.empty(n, device=self.device).uniform_(*r.heading)
        self.heading_target.copy_(torch.where(mask, heading, self.heading_target))

    def reset_idx(self, mask: torch.Tensor) -> None:
        """Reset the masked envs to a perturbed default pose at their origins; others stay untouched."""
        n, dev, init = self.num_envs, self.device, self.cfg.init_state
        m = mask.unsqueeze(-1)
        q = torch.empty_like(self.joint_q)
        q[:, 0:3] = self._spawn_position()
        q[:, 3:7] = self._spawn_rotation()
        noise = (2.0 * torch.rand(n, self.scene.num_dof, device=dev) - 1.0) * init.joint_pos_noise
        q[:, 7:] = torch.clamp(self.default_dof_pos + noise, self.dof_lower, self.dof_upper)
        qd = torch.zeros_like(self.joint_qd)
        qd[:, 0:6] = (2.0 * torch.rand(n, 6, device=dev) - 1.0) * init.root_vel_noise
        self.joint_q.copy_(torch.where(m, q, self.joint_q))
        self.joint_qd.copy_(torch.where(m, qd, self.joint_qd))
        self.scene.reset_worlds(wp.from_torch(mask.contiguous(), dtype=wp.bool))
        keep = (~mask).float()
        keep2 = keep.unsqueeze(-1)
        self.actions.mul_(keep2)
        self.last_actions.mul_(keep2)
        self.last_dof_vel.mul_(keep2)
        self.feet_air_time.mul_(keep2)
        self.last_foot_contact &= ~m
        self.episode_length_buf.mul_(keep.long())
        self.energy_buf.mul_(keep)
        self._episode_sums.mul_(keep2)
        self._resample_commands(mask)

    def _spawn_position(self) -> torch.Tensor:
        """Return spawn base positions (N, 3) [m]; subclasses place robots inside their course."""
        return self.env_origins + self.base_init_pos

    def _spawn_rotation(self) -> torch.Tensor:
        """Return spawn quaternions (N, 4, xyzw); subclasses align them with their course."""
        return self.base_init_rot.expand(self.num_envs, 4)

    def compute_observations(self) -> TensorDict:
        """Return a TensorDict of every observation group."""
        obs = TensorDict(self._observation_groups(), batch_size=[self.num_envs], device=self.device)
        return self._finish_observations(obs)

    def _observation_groups(self) -> dict[str, torch.Tensor]:
        """Return every observation group's tensor (graph-safe: it runs inside ``_after_physics``)."""
        return {name: group.compute() for name, group in self.obs_groups.items()}

    def _finish_observations(self, obs: TensorDict) -> TensorDict:
        """Add observations made outside the step graph (TunnelRobot: the depth augmentation's own generator)."""
        return obs

    def _episode_extras(self, done: torch.Tensor) -> dict:
        """Return per-episode means over each env's last finished episode (rolling, host-sync free)."""
        duration = torch.clamp(self.episode_length_buf * self.step_dt, min=self.step_dt)
        figures = torch.cat([
            self._episode_sums / self.max_episode_length_s,
            torch.stack([f.float() for f in self.termination_reasons.values()], dim=-1),
            (self.energy_buf / duration).unsqueeze(-1),
        ], dim=-1)
        self._last_episode.copy_(torch.where(done.unsqueeze(-1), figures, self._last_episode))
        self.finished_once |= done
        return {"episode": self.episode_means()}

    def episode_means(self, envs: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """Return the means of each logged figure over the last finished episode of the envs (all, or ``envs``)
        that have finished one (tensors, no host sync)."""
        last, finished = self._last_episode, self.finished_once
        if envs is not None:
            last, finished = last[envs], finished[envs]
        weight = finished.float()
        means = (weight @ last) / torch.clamp(weight.sum(), min=1.0)
        return {name: means[k] for k, name in enumerate(self.last_episode)}

    # ------------------------------------------------------------------------------------------ resume
    EXACT_STATE_PARTS: tuple[str, ...] = ()  # attributes of subclasses that hold per-env tensors too
    EXACT_STATE_SCALARS: tuple[str, ...] = ("common_step_counter",)  # it times pushes and overflow checks

    def get_rng_state(self) -> dict:
        """Return the env's own generators' states (numpy's, for the start-up randomisation); the rest of the
        env's randomness is torch's global generator, which the runner saves."""
        return {"numpy": generator_state(self._rng)}

    def set_rng_state(self, state: dict) -> None:
        """Restore ``get_rng_state``."""
        set_generator_state(self._rng, state["numpy"])

    def get_exact_state(self) -> dict:
        """Return what a resumed env needs for its next step to equal the uninterrupted run's: every tensor
        the env (and ``EXACT_STATE_PARTS``) holds, ``EXACT_STATE_SCALARS`` and the physics state."""
        parts = {p: tensors_of(getattr(self, p)) for p in self.EXACT_STATE_PARTS if getattr(self, p) is not None}
        return {"config": config_fingerprint(self.cfg), "num_envs": self.num_envs, "tensors": tensors_of(self),
                "parts": parts, "scalars": {k: getattr(self, k) for k in self.EXACT_STATE_SCALARS},
                "physics": self.scene.physics_state()}

    def fits_exact_state(self, state: dict) -> bool:
        """Return whether ``state`` was saved by an env of this config and env count."""
        return state.get("config") == config_fingerprint(self.cfg) and state.get("num_envs") == self.num_envs

    def set_exact_state(self, state: dict) -> None:
        """Restore ``get_exact_state`` (check ``fits_exact_state`` first)."""
        with torch.inference_mode():  # rollout buffers are inference tensors
            load_tensors(self, state["tensors"], type(self).__name__)
            for part, saved in state["parts"].items():
                load_tensors(getattr(self, part), saved, f"{type(self).__name__}.{part}")
            self.scene.set_physics_state(state["physics"])
        for k, v in state["scalars"].items():
            setattr(self, k, v)
