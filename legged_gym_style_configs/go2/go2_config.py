"""Unitree Go2: robot figures (resources/robots/go2, shared go2-facts) and the flat velocity task ``go2_flat``."""

from legged_gym_style_configs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO


class Go2FlatCfg(LeggedRobotCfg):
    """Go2 tracking planar velocity and yaw-rate commands on flat ground."""

    class env(LeggedRobotCfg.env):
        num_envs = 4096

    class init_state(LeggedRobotCfg.init_state):
        pos = [0.0, 0.0, 0.42]  # [m] spawn a little above the standing height, as unitree_rl_gym does
        default_joint_angles = {  # [rad] unitree_rl_gym / legged_gym Go2 standing pose
            "FL_hip_joint": 0.1, "RL_hip_joint": 0.1, "FR_hip_joint": -0.1, "RR_hip_joint": -0.1,
            "FL_thigh_joint": 0.8, "FR_thigh_joint": 0.8, "RL_thigh_joint": 1.0, "RR_thigh_joint": 1.0,
            "FL_calf_joint": -1.5, "FR_calf_joint": -1.5, "RL_calf_joint": -1.5, "RR_calf_joint": -1.5,
        }

    class control(LeggedRobotCfg.control):
        stiffness = {"joint": 20.0}  # [N m/rad] unitree_rl_gym Go2
        damping = {"joint": 0.5}  # [N m s/rad]
        action_scale = 0.25  # [rad]
        decimation = 4  # 200 Hz physics, 50 Hz policy

    class asset(LeggedRobotCfg.asset):
        file = "{SQUID_ROOT_DIR}/resources/robots/go2/urdf/go2.urdf"
        name = "go2"
        foot_name = "foot"
        penalize_contacts_on = ["thigh", "calf", "hip", "Head", "base"]
        terminate_after_contacts_on = ["base"]  # as unitree_rl_gym; head contacts are penalised, not terminal
        # reflected rotor inertia: rotor 1.11842e-4 kg m^2 x gear^2, gear 6 (hip, thigh) and 9 (knee), as mjlab
        armature = {"hip": 0.004026, "thigh": 0.004026, "calf": 0.009059}
        torque_limits = {}  # URDF: 23.7 N m (hip, thigh), 45.43 N m (calf)

    class rewards(LeggedRobotCfg.rewards):
        class scales(LeggedRobotCfg.rewards.scales):
            torques = -0.0002
            dof_pos_limits = -10.0

        base_height_target = 0.25  # [m]

    class sim(LeggedRobotCfg.sim):
        ground_friction = 0.5  # [-] = friction_range low end; MuJoCo takes the max of the pair, so the robot's draw decides


class Go2FlatCfgPPO(LeggedRobotCfgPPO):
    """PPO for ``go2_flat``."""

    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "go2_flat"
        max_iterations = 1000
        save_interval = 50
