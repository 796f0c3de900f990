"""Reward terms of ``LeggedRobot`` as ``_reward_<name>`` methods, switched on by non-zero scales.

Each method returns a non-negative magnitude (or a tracking kernel in [0, 1]) per env, read from named env
buffers only; the sign and weight live in ``cfg.rewards.scales``, legged_gym's convention. Scales are
multiplied by the policy step dt, so a weight means "per second". Paper Table III symbols in brackets.
"""

from __future__ import annotations

import torch

from squid.utils.config import class_to_dict


class LeggedRewards:
    """Reward bookkeeping and the reward terms; mixed into ``LeggedRobot``, which owns the buffers."""

    def _prepare_rewards(self) -> None:
        """Keep the non-zero scales (times dt) and check that each has a ``_reward_<name>`` method."""
        self.reward_scales = {}
        for name, scale in class_to_dict(self.cfg.rewards.scales).items():
            if scale == 0.0:
                continue
            if not hasattr(self, f"_reward_{name}"):
                known = sorted(k[len("_reward_"):] for k in dir(self) if k.startswith("_reward_"))
                raise ValueError(f"reward scale '{name}' has no _reward_{name} method (known terms: {known})")
            self.reward_scales[name] = float(scale) * self.step_dt
        # one (N, K) matrix with per-term column views: resets and means are one op each, not one per term
        # (on the GPU every small op is a kernel launch, and they dominated the step time)
        self._episode_sums = torch.zeros(self.num_envs, len(self.reward_scales), device=self.device)
        self.episode_sums = {name: self._episode_sums[:, k] for k, name in enumerate(self.reward_scales)}
        self.reward_terms: dict[str, torch.Tensor] = {}
        keys = list(self.episode_sums) + [f"termination_{r}" for r in self.termination_reasons] + ["energy_per_s"]
        self._last_episode = torch.zeros(self.num_envs, len(keys), device=self.device)
        self.last_episode = {k: self._last_episode[:, i] for i, k in enumerate(keys)}
        self.finished_once = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        self.overflow_seen = torch.zeros((), dtype=torch.bool, device=self.device)

    def compute_reward(self) -> None:
        """Sum the scaled terms into ``rew_buf`` and the per-episode sums; clip at zero if configured."""
        self.rew_buf.zero_()
        for name, scale in self.reward_scales.items():
            if name == "termination":
                continue
            term = getattr(self, f"_reward_{name}")() * scale
            self.reward_terms[name] = term  # this step's scaled terms, for play and debugging
            self.rew_buf += term
            self.episode_sums[name] += term
        if self.cfg.rewards.only_positive_rewards:
            self.rew_buf.clamp_(min=0.0)
        if "termination" in self.reward_scales:
            term = self._reward_termination() * self.reward_scales["termination"]
            self.reward_terms["termination"] = term
            self.rew_buf += term
            self.episode_sums["termination"] += term

    def _reward_tracking_lin_vel(self) -> torch.Tensor:
        """[r_lv] exp(-||v*_xy - v_xy||^2 / sigma): planar velocity tracking in the base frame."""
        err = torch.sum(torch.square(self.commands[:, :2] - self.base_lin_vel[:, :2]), dim=-1)
        return torch.exp(-err / self.cfg.rewards.tracking_sigma)

    def _reward_tracking_ang_vel(self) -> torch.Tensor:
        """[r_av] exp(-(w*_z - w_z)^2 / sigma): yaw-rate tracking."""
        err = torch.square(self.commands[:, 2] - self.base_ang_vel[:, 2])
        return torch.exp(-err / self.cfg.rewards.tracking_sigma)

    def _reward_lin_vel_z(self) -> torch.Tensor:
        """[r_vp] v_z^2 [m^2/s^2], vertical base velocity (negative scale)."""
        return torch.square(self.base_lin_vel[:, 2])

    def _reward_ang_vel_xy(self) -> torch.Tensor:
        """[r_ap] ||w_xy||^2 [rad^2/s^2], roll and pitch rates (negative scale)."""
        return torch.sum(torch.square(self.base_ang_vel[:, :2]), dim=-1)

    def _reward_dof_vel(self) -> torch.Tensor:
        """[r_jm, velocity part] ||qd||^2 [rad^2/s^2]."""
        return torch.sum(torch.square(self.dof_vel), dim=-1)

    def _reward_dof_acc(self) -> torch.Tensor:
        """[r_jm, acceleration part] ||qdd||^2 [rad^2/s^4], finite difference over the policy step."""
        return torch.sum(torch.square((self.last_dof_vel - self.dof_vel) / self.step_dt), dim=-1)

    def _reward_torques(self) -> torch.Tensor:
        """[r_tau] ||tau||^2 [N^2 m^2] of the last substep's exact PD torques."""
        return torch.sum(torch.square(self.torques), dim=-1)

    def _reward_collision(self) -> torch.Tensor:
        """[r_coll] number of non-foot robot shapes in contact (with the ground or a tunnel wall).

        Counts ``rewarded_collision_shapes``: TunnelRobot leaves out the bodies of ``rewards.collision_ignore_by_class``
        for each env's tunnel class (they still count in the collision metric).
        """
        return torch.sum((self.shape_in_contact & self.rewarded_collision_shapes).float(), dim=-1)

    def _reward_feet_air_time(self) -> torch.Tensor:
        """[r_step] sum over feet of (t_air - 0.5 s) at touchdown, only while a planar command is given."""
        target = self.cfg.rewards.feet_air_time_target
        rew = torch.sum((self.feet_air_time_at_contact - target) * self.first_contact, dim=-1)
        moving = torch.linalg.vector_norm(self.commands[:, :2], dim=-1) > self.cfg.commands.small_command_threshold
        return rew * moving

    def _reward_orientation(self) -> torch.Tensor:
        """||g_xy||^2 of the projected gravity: base tilt (negative scale)."""
        return torch.sum(torch.square(self.projected_gravity[:, :2]), dim=-1)

    def _reward_base_height(self) -> torch.Tensor:
        """(h - h*)^2 [m^2], base height above the env's floor reference."""
        return torch.square(self.base_height - self.cfg.rewards.base_height_target)

    def _reward_action_rate(self) -> torch.Tensor:
        """||a_t - a_{t-1}||^2: action smoothness (negative scale)."""
        return torch.sum(torch.square(self.last_actions - self.actions), dim=-1)

    def _reward_dof_pos_limits(self) -> torch.Tensor:
        """Sum of joint excursions [rad] beyond the soft position limits."""
        low = torch.clamp(self.soft_dof_lower - self.dof_pos, min=0.0)
        high = torch.clamp(self.dof_pos - self.soft_dof_upper, min=0.0)
        return torch.sum(low + high, dim=-1)

    def _reward_termination(self) -> torch.Tensor:
        """1 for an episode ended by a failure (not by the time limit)."""
        return (self.reset_buf & ~self.time_out_buf).float()
