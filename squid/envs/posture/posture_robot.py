"""``PostureRobot``: the Go2 tracking velocity, yaw-rate, base-height and body-roll commands (task ``go2_posture``).

The low-level controller of the HP baseline (after Xu et al. 2024; docs/HP_BASELINE.md). It is a ``LeggedRobot``
whose command vector has five entries instead of three::

    commands[:, 0:3] = lin_vel_x [m/s], lin_vel_y [m/s], yaw rate [rad/s]   (as go2_flat)
    commands[:, 3]   = base height above the floor [m]
    commands[:, 4]   = body roll [rad] (ZYX Euler roll, + lifts the left side)

The observation layout is ``LeggedRobot``'s, with the ``commands`` term five wide (scaled by lin_vel, lin_vel,
ang_vel, height_command, roll_command). ``policy_group`` rebuilds that exact ``policy`` group on any object that
has the same state buffers (e.g. a tunnel env plus the planner's commands), so the HP actor cannot drift from it.
"""

from __future__ import annotations

import torch

from squid.envs.base.legged_robot import LeggedRobot
from squid.envs.base.observations import ObsGroup

NUM_COMMANDS = 5
COMMAND_NAMES = ("lin_vel_x", "lin_vel_y", "ang_vel_yaw", "base_height", "roll")


def roll_from_quat(q: torch.Tensor) -> torch.Tensor:
    """Return the ZYX-Euler roll [rad] of xyzw quaternions (N, 4): rotation about the body x axis."""
    x, y, z, w = q.unbind(-1)
    return torch.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def pitch_from_quat(q: torch.Tensor) -> torch.Tensor:
    """Return the ZYX-Euler pitch [rad] of xyzw quaternions (N, 4) (+: nose down)."""
    x, y, z, w = q.unbind(-1)
    return torch.asin(torch.clamp(2.0 * (w * y - z * x), -1.0, 1.0))


def command_scale(cfg, device) -> torch.Tensor:
    """Return the (5,) observation scale of the five commands for a ``Go2PostureCfg``-like config."""
    sc = cfg.normalization.obs_scales
    return torch.tensor([sc.lin_vel, sc.lin_vel, sc.ang_vel, sc.height_command, sc.roll_command],
                        device=device, dtype=torch.float)


def policy_group(source) -> ObsGroup:
    """Return go2_posture's ``policy`` observation group reading its terms from ``source``.

    ``source`` needs ``cfg`` (noise, normalization), ``obs_scales``, ``commands`` (N, 5), ``command_scale`` (5,)
    and the proprioceptive buffers of ``LeggedRobot`` (base_lin_vel, base_ang_vel, projected_gravity, dof_pos,
    default_dof_pos, dof_vel, actions). The group is ``LeggedRobot``'s, so its layout is the trained one.
    """
    return LeggedRobot._make_observation_groups(source)["policy"]


class PostureRobot(LeggedRobot):
    """Legged robot tracking planar velocity, yaw rate, base height and body roll commands on flat ground."""

    def _init_buffers(self) -> None:
        """Widen the command buffer to five entries and add the roll/pitch buffers."""
        super()._init_buffers()
        n = self.num_envs
        self.commands = torch.zeros(n, NUM_COMMANDS, device=self.device)
        self.commands[:, 3] = float(self.cfg.commands.stand_height)
        self.command_scale = command_scale(self.cfg, self.device)
        self.base_roll = torch.zeros(n, device=self.device)
        self.base_pitch = torch.zeros(n, device=self.device)

    def _refresh_state(self) -> None:
        """Add the body roll and pitch to the derived state."""
        super()._refresh_state()
        self.base_roll = roll_from_quat(self.base_quat)
        self.base_pitch = pitch_from_quat(self.base_quat)

    def _resample_commands(self, mask: torch.Tensor) -> None:
        """Draw all five commands for the masked envs (velocity as ``LeggedRobot``, then height and roll)."""
        c, n = self.cfg.commands, self.num_envs
        r = c.ranges
        new = torch.empty(n, NUM_COMMANDS, device=self.device)
        for k, (lo, hi) in enumerate([r.lin_vel_x, r.lin_vel_y, r.ang_vel_yaw, r.base_height, r.roll]):
            new[:, k].uniform_(lo, hi)
        small = torch.linalg.vector_norm(new[:, :2], dim=-1) < c.small_command_threshold
        new[:, :2] *= (~small).unsqueeze(-1)
        nominal = torch.rand(n, device=self.device) < float(c.nominal_prob)
        new[:, 3] = torch.where(nominal, torch.full_like(new[:, 3], float(c.stand_height)), new[:, 3])
        new[:, 4] = torch.where(nominal, torch.zeros_like(new[:, 4]), new[:, 4])
        # in place: buffers made inside rsl-rl's inference_mode must not be replaced (later resets write them)
        self.commands.copy_(torch.where(mask.unsqueeze(-1), new, self.commands))
        heading = torch.empty(n, device=self.device).uniform_(*r.heading)
        self.heading_target.copy_(torch.where(mask, heading, self.heading_target))

    # ------------------------------------------------------------------------------------------ rewards
    def _reward_tracking_height(self) -> torch.Tensor:
        """exp(-(h - h*)^2 / sigma_h): base height above the floor against the height command."""
        err = torch.square(self.base_height - self.commands[:, 3])
        return torch.exp(-err / self.cfg.rewards.height_sigma)

    def _reward_tracking_roll(self) -> torch.Tensor:
        """exp(-(roll - roll*)^2 / sigma_r): body roll against the roll command."""
        err = torch.square(self.base_roll - self.commands[:, 4])
        return torch.exp(-err / self.cfg.rewards.roll_sigma)

    def _reward_pitch(self) -> torch.Tensor:
        """pitch^2 [rad^2] (negative scale): ``orientation`` would also punish the commanded roll."""
        return torch.square(self.base_pitch)
