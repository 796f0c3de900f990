"""Go2 posture controller ``go2_posture``: the HP baseline's low-level policy (after Xu et al. 2024).

Velocity commands as ``go2_flat`` plus two posture commands: base height above the floor [m] and body roll [rad].
Trained blind on flat ground; the HP planner (squid/eval/hp_planner.py) sets all five commands in the tunnels.
See docs/HP_BASELINE.md.
"""

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO


class Go2PostureCfg(Go2FlatCfg):
    """Go2 tracking (vx, vy, yaw rate, base height, roll) commands on flat ground."""

    class commands(Go2FlatCfg.commands):
        resampling_time = 5.0  # [s] posture changes are frequent in the tunnels
        stand_height = 0.30  # [m] nominal base height (the planner's standing height)
        nominal_prob = 0.25  # per draw, probability that height = stand_height and roll = 0 (the common case)

        class ranges(Go2FlatCfg.commands.ranges):
            lin_vel_x = [-0.5, 1.0]  # [m/s] tunnels need forward speeds up to 0.8 m/s
            lin_vel_y = [-0.5, 0.5]  # [m/s]
            ang_vel_yaw = [-1.0, 1.0]  # [rad/s]
            base_height = [0.15, 0.32]  # [m] base above the floor
            roll = [-0.4, 0.4]  # [rad] body roll (+: left side up)

    class rewards(Go2FlatCfg.rewards):
        class scales(Go2FlatCfg.rewards.scales):
            tracking_height = 1.0  # exp(-(h - h*)^2 / height_sigma)
            tracking_roll = 0.5  # exp(-(roll - roll*)^2 / roll_sigma)
            pitch = -1.0  # pitch^2 [rad^2]: keep the body level forward while it crouches and rolls
            base_height = 0.0  # the fixed-target term is replaced by tracking_height

        height_sigma = 0.002  # [m^2] error 4.5 cm -> exp(-1)
        roll_sigma = 0.02  # [rad^2] error 0.14 rad -> exp(-1)

    class normalization(Go2FlatCfg.normalization):
        class obs_scales(Go2FlatCfg.normalization.obs_scales):
            height_command = 2.0  # [1/m] base-height command in the policy observation
            roll_command = 1.0  # [1/rad]


class Go2PostureCfgPPO(Go2FlatCfgPPO):
    """PPO for ``go2_posture``."""

    class runner(Go2FlatCfgPPO.runner):
        experiment_name = "go2_posture"
        max_iterations = 1500
        save_interval = 100


TASK = (Go2PostureCfg, Go2PostureCfgPPO)  # what squid/envs/__init__.py registers as go2_posture
