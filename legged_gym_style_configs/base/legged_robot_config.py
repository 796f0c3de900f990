"""Base configs of a legged robot task (``LeggedRobotCfg``) and its PPO training (``LeggedRobotCfgPPO``).

Plain nested classes as in legged_gym. Instances deep-copy their nested classes on construction, so a task's
instance can be edited (CLI overrides) without touching the class. Units sit next to each physical value.
"""

from __future__ import annotations

import copy
import inspect


class BaseConfig:
    """Instantiate every nested config class recursively, so edits stay on this instance."""

    def __init__(self) -> None:
        self._init_member_classes(self)

    @staticmethod
    def _init_member_classes(obj) -> None:
        for key in dir(obj):
            if key.startswith("_"):
                continue
            var = getattr(obj, key)
            if inspect.isclass(var):
                inst = var()
                setattr(obj, key, inst)
                BaseConfig._init_member_classes(inst)
            elif isinstance(var, (dict, list)):
                # class-level dicts and lists would be shared by every instance: edits must stay local
                setattr(obj, key, copy.deepcopy(var))


class LeggedRobotCfg(BaseConfig):
    """Everything a ``LeggedRobot`` env needs: sizes, robot asset, control, rewards, noise, simulation."""

    seed = 1

    class env:
        num_envs = 4096
        num_actions = 12
        episode_length_s = 20.0  # [s]
        env_spacing = 1.5  # [m] distance between robots on flat ground (worlds never collide; this is for viewing)

    class commands:
        resampling_time = 10.0  # [s]
        heading_command = False  # if True the yaw rate is computed from a heading error
        heading_gain = 0.5  # [1/s] yaw rate per rad of heading error
        small_command_threshold = 0.1  # [m/s] planar commands below this are set to zero (learn to stand)

        class ranges:
            lin_vel_x = [-1.0, 1.0]  # [m/s]
            lin_vel_y = [-1.0, 1.0]  # [m/s]
            ang_vel_yaw = [-1.0, 1.0]  # [rad/s]
            heading = [-3.14159, 3.14159]  # [rad]

    class init_state:
        pos = [0.0, 0.0, 0.42]  # [m] base spawn position
        rot = [0.0, 0.0, 0.0, 1.0]  # base quaternion, xyzw
        lin_vel = [0.0, 0.0, 0.0]  # [m/s]
        ang_vel = [0.0, 0.0, 0.0]  # [rad/s]
        default_joint_angles = {}  # [rad] joint name -> angle at action 0
        joint_pos_noise = 0.1  # [rad] uniform half-range around the default pose at reset
        root_vel_noise = 0.5  # [m/s, rad/s] uniform half-range of base velocity at reset

    class control:
        stiffness = {}  # [N m/rad] kp per joint-name substring
        damping = {}  # [N m s/rad] kd per joint-name substring
        action_scale = 0.25  # [rad] target = default + action_scale * action
        decimation = 4  # physics steps per policy step

    class asset:
        file = ""  # URDF path; '{SQUID_ROOT_DIR}' is expanded
        name = "robot"
        foot_name = "foot"  # substring of the foot body labels
        penalize_contacts_on = []  # body-label substrings whose contacts count as collisions (r_coll)
        terminate_after_contacts_on = []  # body-label substrings whose contact ends an episode
        armature = {}  # [kg m^2] reflected rotor inertia per joint-name substring
        torque_limits = {}  # [N m] per joint-name substring; the URDF effort limit if absent
        self_collisions = False
        collapse_fixed_joints = False  # keep foot links as bodies so foot contacts are told apart from shins

    class domain_rand:
        randomize_friction = True
        friction_range = [0.5, 1.25]  # [-] Coulomb friction of every robot shape
        randomize_base_mass = True
        added_mass_range = [-1.0, 2.0]  # [kg] added to the base
        push_robots = True
        push_interval_s = 15.0  # [s]
        max_push_vel_xy = 1.0  # [m/s]

    class rewards:
        class scales:
            termination = 0.0
            tracking_lin_vel = 1.0
            tracking_ang_vel = 0.5
            lin_vel_z = -2.0
            ang_vel_xy = -0.05
            orientation = 0.0
            torques = -1.0e-5
            dof_vel = 0.0
            dof_acc = -2.5e-7
            base_height = 0.0
            feet_air_time = 1.0
            collision = -1.0
            action_rate = -0.01
            dof_pos_limits = 0.0

        only_positive_rewards = True  # clip the summed reward at zero (legged_gym: avoids early terminations)
        tracking_sigma = 0.25  # [m^2/s^2] the paper's exp(-err^2 / 0.25)
        soft_dof_pos_limit = 0.9  # fraction of the URDF range beyond which dof_pos_limits penalises
        base_height_target = 0.3  # [m]
        feet_air_time_target = 0.5  # [s] the paper's r_step offset
        contact_force_threshold = 1.0  # [N] a body is in contact above this force

    class normalization:
        class obs_scales:
            lin_vel = 2.0
            ang_vel = 0.25
            dof_pos = 1.0
            dof_vel = 0.05
            height_measurements = 5.0

        clip_observations = 100.0
        clip_actions = 100.0

    class noise:
        add_noise = True
        noise_level = 1.0  # scales every noise_scales entry

        class noise_scales:  # uniform half-ranges, in the units of the unscaled quantity
            dof_pos = 0.01  # [rad]
            dof_vel = 1.5  # [rad/s]
            lin_vel = 0.1  # [m/s]
            ang_vel = 0.2  # [rad/s]
            gravity = 0.05  # [-]
            height_measurements = 0.1  # [m]

    class sim:
        dt = 0.005  # [s] physics step
        gravity = [0.0, 0.0, -9.81]  # [m/s^2]
        device = "cuda:0"  # 'cpu' for smoke runs; Warp and torch share it
        use_cuda_graph = True  # capture one policy step (decimation physics steps) as a Warp graph
        # on CUDA, also replay the task logic after the physics (rewards, resets, observations: several hundred small
        # torch ops) as one CUDA graph; it is checked against the eager step over step_graph_check_steps steps first
        step_graph = True
        step_graph_check_steps = 4
        solver_iterations = 10
        solver_ls_iterations = 20
        nconmax = 64  # contacts per world; sized for the worst case (a lying robot), checked every step
        njmax = 256  # constraint rows per world
        rigid_contacts_per_world = 256  # Newton collision-pipeline contact slots per world
        shape_pairs_per_world = 2048  # broad-phase candidate pairs per world (robot shapes x nearby statics)
        # Newton broad phase: "explicit" (AABB test of the pairs the collision filters allow, listed once at build
        # time: no sort), "sap" (sort and sweep per world), "nxn", or "auto": explicit while the filters leave at
        # most explicit_pairs_per_world_max pairs per world (the collision window: ~7k), else sap (a shared grid)
        broad_phase = "auto"
        explicit_pairs_per_world_max = 16384
        overflow_check_interval = 50  # [policy steps] how often the overflow flag is read on the host
        contact_gap = 0.01  # [m] robot shapes generate contacts within this distance (Newton default 0.1)
        ground_plane = True  # an infinite plane at z = 0 (tunnel tasks bring their own floors)
        ground_friction = 1.0  # [-]


class LeggedRobotCfgPPO(BaseConfig):
    """rsl-rl 5.5.1 OnPolicyRunner settings; ``to_rsl_rl_dict`` turns them into the runner's dict."""

    seed = 1

    class policy:
        init_noise_std = 1.0
        actor_hidden_dims = [512, 256, 128]
        critic_hidden_dims = [512, 256, 128]
        activation = "tanh"  # the paper's teachers are tanh MLPs
        obs_normalization = True

    class algorithm:
        value_loss_coef = 1.0
        use_clipped_value_loss = True
        clip_param = 0.2
        entropy_coef = 0.01
        num_learning_epochs = 5
        num_mini_batches = 4
        learning_rate = 1.0e-3
        schedule = "adaptive"
        gamma = 0.99
        lam = 0.95
        desired_kl = 0.01
        max_grad_norm = 1.0

    class runner:
        num_steps_per_env = 24
        max_iterations = 1500
        save_interval = 50
        experiment_name = "test"
        run_name = ""
        resume = False
        load_run = -1  # -1 = latest run folder
        checkpoint = -1  # -1 = latest model_<it>.pt
        resumed_from = ""  # set by --resume: the checkpoint this run continued (recorded in its config.json)
        obs_groups = {"actor": ["policy"], "critic": ["critic"]}
        logger = "tensorboard"
        # True: the last checkpoint of each train.py call also holds the envs' exact state, so that --resume from it
        # continues bit for bit on the CPU (docs/TRAINING.md). 7-9 kB per env: ~30 MB at 4096 envs, more than a
        # device call brings back per file (16 MiB), hence off by default; interval checkpoints never hold it
        exact_resume = False
        # True: PPO's update keeps its learning rate and loss sums on the device (one host read per update instead
        # of four per mini-batch) and, on CUDA, replays each mini-batch step as one captured graph
        # (squid.rl.ppo_update; the same update as rsl-rl's to float rounding). False: rsl-rl's PPO.update.
        # Off until a card has run the graph: its first capture failed on the H200 (2026-12-24, fixed since, not
        # yet re-run there) and the read-free eager update gave nothing there (0.147 s against rsl-rl's 0.145 s at
        # 4096 envs, docs/PERFORMANCE.md)
        update_graph = False
        # True: the rollout draws its actions without torch.normal's host read per env step, bit for bit rsl-rl's
        # draw (squid.rl.action_draw); False: rsl-rl's own draw (for the A/B row of tools/device/scale_bench.sh)
        read_free_draw = True
