"""``TunnelRobot``: the Go2 inside procedural tunnel courses, the paper's training task for every class.

Adds to ``LeggedRobot``: the tunnel walls as collision geometry (by default each world's collision window of nearby
panels, refilled every step), spawning at each course's entry, commands along
the centreline (forward speed, yaw rate from the heading error), the Warp height scan and depth camera,
the tunnel terminations, the progress curriculum, and per-class, per-band episode metrics.
"""

from __future__ import annotations

import math

import torch
import warp as wp

from squid.envs.base.legged_robot import LeggedRobot
from squid.envs.base.observations import ObsGroup, ObsTerm
from squid.envs.sensors import DepthAugmentation, DepthCamera, HeightScanner
from squid.envs.sensors.depth_augment import noise_model_cfg
from squid.envs.squid.collision_window import CollisionWindow
from squid.envs.squid.curriculum import update_levels
from squid.envs.squid.tunnel_metrics import TunnelMetrics, collision_onsets
from squid.envs.squid.tunnel_terrain import TunnelTerrain
from squid.utils.checkpoint import generator_state, set_generator_state
from squid.utils.math import quat_from_yaw, quat_mul, wrap_to_pi, yaw_from_quat


class TunnelRobot(LeggedRobot):
    """Legged robot traversing tunnel courses; one course cell (row = difficulty, col = variant) per env."""

    def __init__(self, cfg, device: str | None = None):
        self.device = torch.device(device or cfg.sim.device)
        self.num_envs = int(cfg.env.num_envs)
        tc = cfg.tunnel
        self.terrain = TunnelTerrain(tc, self.device)
        # the spawn of each course cell is fixed: look it up once, not in every reset (resets run every step)
        self.spawn_cells = self.terrain.spawn_cells(float(tc.spawn_s), float(tc.spawn_height))
        n = self.num_envs
        gen = torch.Generator().manual_seed(int(cfg.seed))
        top = min(int(tc.max_init_level), self.terrain.num_rows - 1)
        self.levels = torch.randint(0, top + 1, (n,), generator=gen).to(self.device)
        self.cols = (torch.arange(n) % self.terrain.num_cols).to(self.device)  # classes cycle over columns
        self.progress = torch.zeros(n, device=self.device)  # [m] along the centreline, best of the episode
        self.curriculum_active = False  # the first resets place robots, they are not episodes
        self._window_offset = None
        world_geometry = self._add_window if self.terrain.collision == "window" else None
        super().__init__(cfg, device=str(self.device), scene_geometry=self.terrain.add_to_builder,
                         world_geometry=world_geometry)
        self.curriculum_active = True

    def _add_window(self, robot_builder) -> None:
        """Add the per-world collision window boxes to the template world, remembering where they start."""
        self._window_offset = self.terrain.add_window_shapes(robot_builder)

    # ------------------------------------------------------------------------------------------ set-up
    def _bind_views(self) -> None:
        """Bind the state views, then the sensors (they read the same body poses)."""
        super()._bind_views()
        s, c = self.scene, self.cfg
        mesh = self.terrain.warp_mesh(s.device)
        self.height_scanner = None
        if c.height_scan.enable:
            layers = ("floor", "ceiling") if c.height_scan.ceiling_layer else ("floor",)
            self.height_scanner = HeightScanner(
                mesh, self.num_envs, c.height_scan.points_x, c.height_scan.points_y, device=s.device,
                max_dist=c.height_scan.max_dist, layers=layers, bodies_per_world=s.bodies_per_world,
            )
        self.depth_camera = None
        if c.depth.enable:
            d = c.depth
            self.depth_camera = DepthCamera(
                mesh, self.num_envs, width=d.width, height=d.height, hfov_deg=d.hfov_deg, max_range=d.max_range,
                pitch_down_deg=d.pitch_down_deg, device=s.device, bodies_per_world=s.bodies_per_world,
            )
            aug = noise_model_cfg(getattr(d, "noise_model", "default"), d.max_range)  # "lidar": real-world scenarios
            if not d.augment:
                aug.noise = aug.pixel_dropout = aug.patch_dropout = False
            self.depth_augmentation = DepthAugmentation(aug, device=self.device, seed=int(c.seed))
        self._sensor_mesh = mesh  # the sensors hold only its id: keep the mesh alive
        self.collision_window = None
        if self._window_offset is not None:
            t = self.terrain
            self.collision_window = CollisionWindow(t.window_panels(), s, self._window_offset, t.window_size, t.window_radius)
            if t.window_most is not None:
                print(f"[tunnel] collision window: {t.window_size} boxes per world (tunnel.window_size=0: at most "
                      f"{t.window_most} panels lie within {t.window_radius} m of a probe base position)")
            s.pre_physics.append(self.collision_window.update)

    def _init_buffers(self) -> None:
        """Add the tunnel buffers: episode collision count, metrics and per-env course geometry."""
        super()._init_buffers()
        n = self.num_envs
        self.collision_count = torch.zeros(n, device=self.device)  # collision events this episode (metric)
        self.wall_touching = torch.zeros(n, len(self.penalised_shapes), dtype=torch.bool, device=self.device)
        self.success_buf = torch.zeros(n, dtype=torch.bool, device=self.device)
        self.termination_reasons["left_tunnel"] = torch.zeros_like(self.reset_buf)
        # per-class collision-reward exemptions (rewards.collision_ignore_by_class): an env's class is fixed by its
        # column, so the (N, S) mask is built once; mixed grids (student, V-RL, squid_experts) get each class's
        by_class = dict(getattr(self.cfg.rewards, "collision_ignore_by_class", {}) or {})
        if by_class:
            from squid.envs.base.newton_scene import shape_mask

            labels = self.scene.shape_body_labels
            ignored = torch.stack([torch.tensor(shape_mask(labels, list(by_class.get(c, [])))) for c in
                                   self.terrain.class_names]).to(self.device)  # (classes, S)
            self.rewarded_collision_shapes = self.rewarded_collision_shapes & ~ignored[self.tunnel_class]
        self.metrics = TunnelMetrics(self.terrain.class_names, n, self.device)
        self.metrics.restrict_to(torch.unique(self.terrain.class_index).tolist())
        self.body_term_shapes = self.terminal_shapes

    def _make_observation_groups(self) -> dict[str, ObsGroup]:
        """Return ``policy`` (teacher s_t + xi), ``critic``, and ``student`` (no base linear velocity)."""
        groups = super()._make_observation_groups()
        sc, ns, noise = self.obs_scales, self.cfg.noise.noise_scales, self.cfg.noise
        clip = self.cfg.normalization.clip_observations
        proprio = groups["policy"].terms
        scan = [ObsTerm("height_scan", lambda: self.height_obs, sc.height_measurements, ns.height_measurements)]
        privileged = [
            ObsTerm("friction", lambda: self.friction_coeffs),
            ObsTerm("added_mass", lambda: self.added_mass),
            ObsTerm("foot_contact", lambda: self.foot_contact.float()),
            ObsTerm("clearance", lambda: torch.stack([self.floor_clearance, self.ceiling_clearance], dim=-1)),
        ]
        policy = proprio + (scan if self.height_scanner is not None else []) + privileged
        clean = [ObsTerm(t.name, t.fn, t.scale) for t in policy]
        extra = [ObsTerm("progress", lambda: (self.progress / self.course_length).unsqueeze(-1))]
        student = [t for t in proprio if t.name != "base_lin_vel"]
        return {
            "policy": ObsGroup(policy, clip, noise.add_noise, noise.noise_level),
            "critic": ObsGroup(clean + extra, clip, False),
            "student": ObsGroup(student, clip, noise.add_noise, noise.noise_level),
        }

    # ------------------------------------------------------------------------------------------ state
    def _refresh_state(self) -> None:
        """Add centreline tracking (nearest point, progress, heading) and the ray-cast sensors."""
        super()._refresh_state()
        t, rows, cols = self.terrain, self.levels, self.cols
        pts = t.cl_points[rows, cols]  # (N, M, 3)
        d2 = torch.sum(torch.square(pts - self.base_pos.unsqueeze(1)), dim=-1)
        idx = torch.argmin(d2, dim=-1, keepdim=True)
        self.cl_index = idx.squeeze(-1)
        self.cl_point = torch.gather(pts, 1, idx.unsqueeze(-1).expand(-1, 1, 3)).squeeze(1)
        self.cl_tangent = torch.gather(t.cl_tangents[rows, cols], 1, idx.unsqueeze(-1).expand(-1, 1, 3)).squeeze(1)
        s_here = torch.gather(t.cl_s[rows, cols], 1, idx).squeeze(-1)
        self.course_length = t.length[rows, cols]
        best = torch.maximum(self.progress, s_here)
        # new ground this refresh; the reward reads the post-physics refresh (the post-reset one is overwritten
        # by the next step's before any reward reads it)
        self.progress_gain = best - self.progress
        self.progress.copy_(best)  # in place: the step graph carries it to the next step
        floor = torch.gather(t.cl_floor[rows, cols], 1, idx).squeeze(-1)
        ceiling = torch.gather(t.cl_ceiling[rows, cols], 1, idx).squeeze(-1)
        self.floor_clearance = self.base_pos[:, 2] - floor
        self.ceiling_clearance = ceiling - self.base_pos[:, 2]
        self.base_height = self.floor_clearance
        offset = self.base_pos - self.cl_point
        self.lateral_error = torch.linalg.vector_norm(offset[:, :2], dim=-1)

    def _update_sensors(self) -> None:
        """Ray-cast the height scan and the depth image for the current (post-reset) poses, once per step.

        Only observations read them, so they are cast right before the observations are built rather than in
        every state refresh (a step refreshes the state twice: after physics and after the resets).
        """
        if self.height_scanner is not None:
            self.height_scanner.update(self.scene.state_0.body_q)
            self.height_obs = torch.clamp(self.height_scanner.heights_torch + self.cfg.height_scan.offset, -1.0, 1.0)
        if self.depth_camera is not None:
            self.depth_camera.update(self.scene.state_0.body_q)

    def _post_physics(self) -> None:
        """Steer along the centreline: yaw rate from the heading error, corrected by the lateral offset."""
        super()._post_physics()
        c = self.cfg.commands
        tangent_yaw = torch.atan2(self.cl_tangent[:, 1], self.cl_tangent[:, 0])
        left = torch.stack([-torch.sin(tangent_yaw), torch.cos(tangent_yaw)], dim=-1)
        lateral = torch.sum((self.base_pos[:, :2] - self.cl_point[:, :2]) * left, dim=-1)
        target = tangent_yaw - torch.atan(c.lateral_gain * lateral)
        err = wrap_to_pi(target - yaw_from_quat(self.base_quat))
        lo, hi = c.ranges.ang_vel_yaw
        self.commands[:, 2] = torch.clamp(c.heading_gain * err, lo, hi)
        touching = self.shape_in_contact & self.penalised_shapes
        self.collision_count += collision_onsets(touching, self.wall_touching)
        self.wall_touching.copy_(touching)

    def check_overflow(self) -> None:
        """Also raise if a collision window was too small for the panels near its robot."""
        super().check_overflow()
        if self.collision_window is not None:
            self.collision_window.check()

    def check_termination(self) -> None:
        """End episodes on success (exit reached), hard base/head contact, tilt, leaving the course, time."""
        tm = self.cfg.termination
        force = torch.linalg.vector_norm(self.contact_forces, dim=-1)
        contact = ((force > tm.body_force) & self.body_term_shapes).any(dim=-1)
        tilt = self.projected_gravity[:, 2] > -math.cos(tm.max_tilt)
        left = self.lateral_error > self.cfg.tunnel.max_lateral_error
        self.success_buf.copy_(self.progress >= self.course_length - self.cfg.tunnel.exit_margin)
        self.termination_reasons["contact"] = contact
        self.termination_reasons["orientation"] = tilt
        self.termination_reasons["left_tunnel"] = left
        # success ends the episode as a truncation: PPO bootstraps it, so finishing early is never punished
        self.time_out_buf.copy_((self.episode_length_buf >= self.max_episode_length) | self.success_buf)
        self.reset_buf.copy_(contact | tilt | left | self.time_out_buf)

    def _reward_progress(self) -> torch.Tensor:
        """Rate [m/s] of new ground along the centreline this step (the episode's best progress), at most 2 m/s.

        Not in Table III (docs/DESIGN.md): velocity tracking alone pays exp(-v*^2/0.25), up to 0.7 of its
        maximum, for standing still, and the triangle expert learned to stay where it was (2026-12-13). Only new
        ground counts, so walking back and forth earns nothing.
        """
        return torch.clamp(self.progress_gain / self.step_dt, 0.0, 2.0)

    def _reward_termination(self) -> torch.Tensor:
        """1 for an episode ended by a failure (neither the time limit nor success)."""
        return (self.reset_buf & ~self.time_out_buf).float()

    # ------------------------------------------------------------------------------------------ resets
    def reset_idx(self, mask: torch.Tensor) -> None:
        """Move finished envs along the curriculum, then respawn them at their course entries."""
        if self.curriculum_active and self.cfg.tunnel.curriculum:
            frac = self.progress / torch.clamp(self.course_length, min=1e-3)
            new = update_levels(self.levels, self.success_buf, frac, self.terrain.num_rows,
                                wrap_min=int(self.cfg.tunnel.curriculum_wrap_min))
            self.levels.copy_(torch.where(mask, new, self.levels))
        self.progress.masked_fill_(mask, 0.0)
        self.collision_count *= ~mask
        self.wall_touching &= ~mask.unsqueeze(-1)
        if self.collision_window is not None:
            self.collision_window.set_cells(self.levels * self.terrain.num_cols + self.cols)
        cell = (self.levels, self.cols)
        spawn = self.spawn_cells
        self.env_origins.copy_(spawn["point"][cell])
        self.spawn_tangent = spawn["tangent"][cell]
        self.spawn_roll = spawn["roll"][cell]
        self.spawn_floor = spawn["floor"][cell]  # mid-stance floor: feet on both sides of a tilted floor
        self.spawn_height = spawn["height"][cell]
        super().reset_idx(mask)

    def _spawn_position(self) -> torch.Tensor:
        """Return spawn positions ``spawn_height`` above the mid-stance floor along the (rolled) floor normal."""
        pos = self.env_origins.clone()
        yaw = torch.atan2(self.spawn_tangent[:, 1], self.spawn_tangent[:, 0])
        side = -torch.sin(self.spawn_roll) * self.spawn_height  # a floor rising to the left puts the base right
        pos[:, 0] += -torch.sin(yaw) * side
        pos[:, 1] += torch.cos(yaw) * side
        pos[:, 2] = self.spawn_floor + self.spawn_height * torch.cos(self.spawn_roll)
        return pos

    def _spawn_rotation(self) -> torch.Tensor:
        """Return spawn quaternions facing along the course tangent, rolled to a floor tilted across it."""
        yaw = quat_from_yaw(torch.atan2(self.spawn_tangent[:, 1], self.spawn_tangent[:, 0]))
        half = 0.5 * self.spawn_roll
        zeros = torch.zeros_like(half)
        roll = torch.stack([torch.sin(half), zeros, zeros, torch.cos(half)], dim=-1)
        return quat_mul(yaw, roll)

    # ------------------------------------------------------------------------------------------ outputs
    def _observation_groups(self) -> dict[str, torch.Tensor]:
        """Cast the sensors, then add the per-env tunnel class to the groups (inside the step graph)."""
        self._update_sensors()
        obs = super()._observation_groups()
        obs["tunnel_class"] = self.tunnel_class.unsqueeze(-1)
        return obs

    def _finish_observations(self, obs):
        """Add the augmented depth image: outside the step graph, since the augmentation draws from its own
        generator (the camera's buffer is the same memory in and out of the graph)."""
        if self.depth_camera is not None:
            self.depth_raw = self.depth_camera.depth_torch.unsqueeze(1)
            obs["depth"] = self.depth_augmentation(self.depth_raw)
        return obs

    @property
    def tunnel_mesh(self):
        """Return the merged inner surface of every course (trimesh, world coordinates) for viewers."""
        return self.terrain.mesh_trimesh

    @property
    def tunnel_class(self) -> torch.Tensor:
        """Return each env's tunnel class index (N,) into ``squid.tunnels.TUNNEL_CLASSES``."""
        return self.terrain.class_index[self.levels, self.cols]

    def _episode_extras(self, done: torch.Tensor) -> dict:
        """Add per-class, per-band success, time, collisions/m, energy/m and distance to the episode log."""
        extras = super()._episode_extras(done)
        extras["episode"].update(self.metrics.record(
            done, success=self.success_buf, time=self.episode_length_buf * self.step_dt, distance=self.progress,
            collisions=self.collision_count, energy=self.energy_buf, tunnel_class=self.tunnel_class,
            band=self.terrain.band_index[self.levels, self.cols], level=self.levels.float(),
        ))
        return extras

    def assign_courses(self, rows: torch.Tensor, cols: torch.Tensor) -> None:
        """Put env i on course cell (rows[i], cols[i]) and respawn every env there (evaluation trials)."""
        if rows.shape != (self.num_envs,) or cols.shape != (self.num_envs,):
            raise ValueError(f"rows and cols must have shape ({self.num_envs},), got {tuple(rows.shape)}, {tuple(cols.shape)}")
        if int(rows.max()) >= self.terrain.num_rows or int(cols.max()) >= self.terrain.num_cols:
            raise ValueError(f"course cell out of range: grid is {self.terrain.num_rows} x {self.terrain.num_cols}")
        self.levels.copy_(rows.to(self.device).long())  # in place: a captured step graph reads these buffers
        self.cols.copy_(cols.to(self.device).long())
        active, self.curriculum_active = self.curriculum_active, False
        self.reset_idx(torch.ones(self.num_envs, dtype=torch.bool, device=self.device))
        self.curriculum_active = active
        self._refresh_state()
        self.obs_buf = self.compute_observations()

    # the per-env episode figures and each world's course cell in the collision window are env state too
    EXACT_STATE_PARTS = ("metrics", "collision_window")

    def _graph_key(self) -> tuple:
        """The curriculum step of ``reset_idx`` is a host branch (off while ``assign_courses`` respawns)."""
        return (self.curriculum_active,)

    def get_rng_state(self) -> dict:
        """Add the depth augmentation's generator to the base env's."""
        state = super().get_rng_state()
        if getattr(self, "depth_augmentation", None) is not None:
            state["depth_augmentation"] = generator_state(self.depth_augmentation.generator)
        return state

    def set_rng_state(self, state: dict) -> None:
        """Restore ``get_rng_state``."""
        super().set_rng_state(state)
        if getattr(self, "depth_augmentation", None) is not None and "depth_augmentation" in state:
            set_generator_state(self.depth_augmentation.generator, state["depth_augmentation"],
                                "the env's depth augmentation")

    def get_state(self) -> dict:
        """Return the curriculum state saved in checkpoints (rows and columns of every env)."""
        return {"levels": self.levels.cpu(), "cols": self.cols.cpu()}

    def set_state(self, state: dict) -> None:
        """Restore the curriculum rows from a checkpoint (remapped to another env count), respawning every robot.

        Only the rows are restored. The columns (course variants, and in a several-class grid the tunnel class)
        stay this env's own layout, env i on column i mod ``tunnel.num_cols``: restoring the saved columns kept a
        run on the columns of the grid it first trained on, and every resume after ``num_cols`` grew trained on
        those alone (2026-12-22: the student on 8 of its 32 columns, the experts on 4 of 16, for thousands of
        iterations). The respawn matters: progress is measured along the course of (level, col), so changing
        the cell under a standing robot would read its position on another course (instant successes).
        """
        if not state:
            return
        levels, cols = state["levels"], state["cols"]
        if len(levels) != self.num_envs:  # another --num_envs: env i takes the row of saved env i mod saved count
            print(f"[squid] curriculum state of {len(levels)} envs remapped onto {self.num_envs} envs")
            pick = torch.arange(self.num_envs) % len(levels)
            levels, cols = levels[pick], cols[pick]
        own = self.cols.cpu()
        if not torch.equal(cols.cpu().long(), own):
            print(f"[squid] the checkpoint's envs held {len(torch.unique(cols))} of the grid's {self.terrain.num_cols} "
                  f"columns: each env keeps its own column (env i on column i mod {self.terrain.num_cols}), "
                  f"only the curriculum rows are restored")
        self.assign_courses(levels.clamp(0, self.terrain.num_rows - 1), own)
