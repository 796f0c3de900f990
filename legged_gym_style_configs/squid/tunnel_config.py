"""SQUID tunnel tasks: one expert config per tunnel class, ``squid_mixed`` (all four) and their PPO configs.

The four expert tasks differ only in ``tunnel.tunnel_classes`` and the experiment name (style: config values,
not copied files). Reward weights are those of ``go2_flat`` plus the tunnel terms; see docs/DESIGN.md.
A tunnel class added to ``squid/tunnels/registry.py`` gets its expert task from one more such config class here
and one ``task_registry.register`` line in ``squid/envs/__init__.py`` (docs/TUNNELS.md, "Adding a tunnel class").
"""

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO


class TunnelRobotCfg(Go2FlatCfg):
    """Go2 walking through a legged_gym-style grid of procedural tunnel courses."""

    class env(Go2FlatCfg.env):
        num_envs = 4096
        episode_length_s = 20.0  # [s] a 3-block course is about 5.6 m: 0.3 m/s is enough to finish

    class tunnel:
        tunnel_classes = ["circle"]  # columns cycle over these (squid.tunnels.TUNNEL_CLASSES)
        num_rows = 6  # difficulty levels (curriculum rows), d = d_max * row / (rows - 1)
        bands = []  # evaluation: rows are these Table II bands ("low", "medium", "high") instead of levels
        curriculum = True  # False keeps every env on the course cell it was assigned (evaluation)
        # course variants per level (docs/DESIGN.md, deviation 13): with 4 (before 2026-12-18) the triangle's
        # training grid held 24 first-block rotations, none between 90 and 120 deg (mod 120, the triangle's
        # symmetry); 16 cover the rotations, flips and sizes more evenly
        num_cols = 16
        num_blocks = 3  # blocks per course, rising difficulty
        spacing = 1.0  # [m] free space between courses in the grid
        seed = 0  # grid seed (the courses), separate from the env seed
        collision = "window"  # "window": per-world boxes refilled with the wall panels near each robot every step;
        # the whole grid shared by every world (exact, slower with grid size): "boxes" (panels as boxes, curved
        # ones fitted), "pieces" (boxes + exact hulls), "mesh" (the inner triangle mesh); docs/PERFORMANCE.md
        # window boxes per world ("window"); 0: sized from the courses at build, 1.3 x the most panels within
        # window_radius of any probe base position + 8 (default grids: triangle 192, gap 208, half-circle 192, circle
        # 240; a window that proves too small stops the run with the size it needed)
        window_size = 0
        window_radius = 0.65  # [m] panels whose box lies this close to the base are in the window: in the
        # committed experts' rollouts no collider point lay farther than 0.587 m from the base (0.622 m at the joint
        # limits), a policy step moves it ~0.04 m and contacts start 0.01 m out (docs/PERFORMANCE.md)
        wall_thickness = 0.1  # [m] wall panels this thick stop feet that spawn or land deep in a wall
        # the walls of 2026-12-17 (docs/DESIGN.md "Collision geometry"): passages cut into segments that stay
        # within passage_max_skew [m] of a parallelogram, and each panel's box in the panel's frame behind the
        # wall ("panel"). The walls before: passage_max_skew = 1.0 and wall_boxes = "all_corners" (a box fitted
        # around the panel's eight corners, which stood up to 7.7 cm into twisting passages)
        passage_max_skew = 0.06
        wall_boxes = "panel"
        # training courses (not the evaluation's band courses, which always have it): an approach at the class's
        # easiest cross-section tapering into the first block, as every band course begins, and blocks rising
        # from block_floor x the row's difficulty (docs/DESIGN.md, deviation 14; on since 2026-12-20: the half-circle's
        # high band 0 -> 10-22 %, low and medium within their intervals; a resumed run keeps the values it saved)
        training_approach = True
        block_floor = 0.5
        block_floor_by_class = {}  # a class's own block_floor in a mixed grid (MixedCfg: the triangle's 0.85)
        stance_half_width = 0.19  # [m] feet's lateral offset, for the floor height under them at spawn
        contact_gap = 0.01  # [m] contacts are generated within this distance of a wall panel
        panel_friction = 0.5  # [-] = domain_rand.friction_range low end: MuJoCo takes the larger friction of a
        # contact pair, so panels at 1.0 overrode every robot draw below 1.0 (the privileged friction was wrong)
        spawn_s = 0.4  # [m] spawn this far into the course, on the centerline
        spawn_height = 0.34  # [m] base above the floor, lowered where the ceiling is lower
        exit_margin = 0.3  # [m] the course counts as passed when progress reaches length - exit_margin
        max_init_level = 1  # envs start on rows 0..max_init_level
        curriculum_wrap_min = 0  # envs that pass the top row restart on a random row >= this (legged_gym: 0)
        # the curriculum's top row per class (Table I's d), below DIFFICULTY_MAX where the static articulated
        # passability study (docs/TUNNELS.md) finds no posture that fits: triangle l >= 0.315 m (edge 0.546 m;
        # 0.539 m passes at every rotation). The circle stops at r 0.16 m, the medium band's hard edge, below the
        # study's 0.169 m: V-RL passes the medium courses the study calls impassable, and an A/B of two CPU legs
        # (2026-12-24, docs/DESIGN.md deviation 11) took the expert's medium band from 48 / 45 to 49 / 48 of 50
        # and its high band from 0 / 0 to 5 / 0 (d 1.4, r 0.17 m, before). The gap goes past Table II instead, to
        # d 2.0 (g 0.50 m, the paper's real testbed; docs/DESIGN.md, deviation 19; since 2026-12-24: its expert
        # passed the real gap 8/10 on both seeds after a CPU leg with it, 3/10 and 1/10 before). Evaluation bands
        # keep Table II's ranges.
        max_difficulty = {"circle": 1.6, "triangle": 1.65, "gap": 2.0}
        centerline_points = 160  # resampled points per course for progress and heading
        max_lateral_error = 1.0  # [m] beyond this from the centerline an env has left its tunnel
        scenario = ""  # a real-world scenario of squid.tunnels.SCENARIOS ("real_circle", "real_triangle",
        # "real_gap"): one row of num_cols copies of its fixed course, num_blocks 1 m segments; "" = procedural
        # the scenario's segments begin after the band courses' approach (the entry at the class's easiest section,
        # tapering into the tunnel's mouth), as the real robot walks in from the lab floor; False spawns it inside
        # the first segment (before 2026-12-22, session 18: that spawn, not the tunnel, failed the circle and the
        # inclined triangle, docs/DESIGN.md decision 18)
        scenario_approach = True

    class commands(Go2FlatCfg.commands):
        resampling_time = 1.0e9  # [s] one forward speed per episode
        heading_gain = 1.0  # [1/s] yaw rate per rad of heading error to the centerline tangent
        lateral_gain = 1.0  # [rad/m] heading correction per metre of lateral offset

        class ranges(Go2FlatCfg.commands.ranges):
            lin_vel_x = [0.3, 0.8]  # [m/s] forward along the course
            lin_vel_y = [0.0, 0.0]
            ang_vel_yaw = [-1.0, 1.0]  # [rad/s] clip of the heading controller

    class height_scan:
        enable = True
        points_x = [-0.5 + 0.1 * i for i in range(12)]  # [m] base-yaw frame, forward
        points_y = [-0.4 + 0.1 * i for i in range(9)]  # [m] left
        max_dist = 1.0  # [m] ray length; misses read -1 m (floor) / +1 m (ceiling)
        ceiling_layer = False  # the paper's two-layer elevation-map ablation (216 values)
        offset = 0.3  # [m] added before scaling, legged_gym's measured_heights offset

    class depth:
        enable = False  # only the student (and play/evaluation of students) needs it
        width = 64
        height = 48
        hfov_deg = 87.0  # [deg] RealSense D435-like; the paper gives none
        max_range = 3.0  # [m]
        pitch_down_deg = 10.0  # [deg] tilt towards the floor ahead
        augment = True
        noise_model = "default"  # "default" (training augmentation) or "lidar" (missing returns, range noise)

    class termination:
        max_tilt = 1.2  # [rad] roll or pitch beyond this ends the episode
        body_force = 200.0  # [N] a base or head contact force above this ends the episode
        body_names = ["base", "Head"]

    class asset(Go2FlatCfg.asset):
        terminate_after_contacts_on = ["base", "Head"]  # checked against termination.body_force
        penalize_contacts_on = ["thigh", "calf", "hip", "Head", "base"]

    class domain_rand(Go2FlatCfg.domain_rand):
        push_robots = False  # walls already perturb; pushes into a wall are not informative

    class rewards(Go2FlatCfg.rewards):
        class scales(Go2FlatCfg.rewards.scales):
            collision = -0.5  # [r_coll] per non-foot shape touching a wall or the floor
            termination = -5.0
            feet_air_time = 0.5
            progress = 1.0  # [per m/s] new ground along the centreline (not in Table III; docs/DESIGN.md)

        only_positive_rewards = True
        # per tunnel class, body-name substrings whose contacts cost no collision reward (they still count as
        # collisions in the metrics): on a rotated triangle's inclined or V-shaped floor the feet-adjacent calves
        # touch the floor at every step of a gait, and the collision term paid for standing still (docs/DESIGN.md)
        collision_ignore_by_class = {"triangle": ["calf"]}

    class sim(Go2FlatCfg.sim):
        ground_plane = False  # the courses carry their own floors
        nconmax = 96
        njmax = 384


class TriangleCfg(TunnelRobotCfg):
    class tunnel(TunnelRobotCfg.tunnel):
        tunnel_classes = ["triangle"]
        # with 0.5 no training course lay wholly in Table II's high band (l 0.30-0.35 m; the top row's first
        # blocks are medium), which every high-band evaluation course does; 0.85 puts the top row's blocks at
        # l 0.315-0.35 m (docs/DESIGN.md, deviation 14; since 2026-12-22)
        block_floor = 0.85


class CircleCfg(TunnelRobotCfg):
    class tunnel(TunnelRobotCfg.tunnel):
        tunnel_classes = ["circle"]


class HalfCircleCfg(TunnelRobotCfg):
    class tunnel(TunnelRobotCfg.tunnel):
        tunnel_classes = ["half_circle"]


class GapCfg(TunnelRobotCfg):
    class tunnel(TunnelRobotCfg.tunnel):
        tunnel_classes = ["gap"]


class MixedCfg(TunnelRobotCfg):
    """All four classes at once, one class per grid column (class-balanced env assignment)."""

    class tunnel(TunnelRobotCfg.tunnel):
        tunnel_classes = ["triangle", "circle", "half_circle", "gap"]
        num_cols = 32  # 8 course variants per class
        # the triangle columns rise as the triangle expert's own grid (TriangleCfg): with 0.5 the student, V-RL and
        # squid_experts saw no training course wholly in the triangle's high band (since 2026-12-22; a resumed run
        # saved before the field existed takes this value)
        block_floor_by_class = {"triangle": TriangleCfg.tunnel.block_floor}


class ExpertsCfg(MixedCfg):
    """Every expert in one process (``train.py --task=squid_experts``): one PPO learner per class on one env."""

    class env(MixedCfg.env):
        num_envs = 16384  # all classes together: 4096 per class, as each expert's own task

    class tunnel(MixedCfg.tunnel):
        num_cols = 64  # 16 course variants per class, as each expert's own grid


# Table IV's ablations that change the experts (the third, a single teacher, changes only the distillation):
# each is a switch on an expert's (or squid_experts') config, registered as squid_<class>_<ablation> and
# squid_experts_<ablation>, with runs in logs/squid_<class>_<ablation>/
FIXED_COURSE_SEED = 7  # the one geometry per class and difficulty row of the no-procedural-generation ablation


def two_layer_map(base: type) -> type:
    """The teachers' height scan with a ceiling layer (floor + ceiling heights, 216 values; the paper's two-layer
    elevation-map ablation)."""

    class Cfg(base):
        class height_scan(base.height_scan):
            ceiling_layer = True

    Cfg.__name__ = f"{base.__name__}TwoLayerMap"
    return Cfg


def no_procedural_generation(base: type) -> type:
    """One fixed course per class and difficulty row (one grid column per class, a fixed grid seed) instead of
    procedurally generated variants (the paper: "one fixed geometry per class")."""

    class Cfg(base):
        class tunnel(base.tunnel):
            num_cols = len(base.tunnel.tunnel_classes)
            seed = FIXED_COURSE_SEED

    Cfg.__name__ = f"{base.__name__}NoProceduralGeneration"
    return Cfg


EXPERT_ABLATIONS = {"two_layer_map": two_layer_map, "no_procedural_generation": no_procedural_generation}


class TunnelRobotCfgPPO(Go2FlatCfgPPO):
    class runner(Go2FlatCfgPPO.runner):
        experiment_name = "squid_circle"
        max_iterations = 3000
        save_interval = 100


# Each task's default iterations: the committed policy's env-steps (`python -m squid.runs.lineage <run>`, summed over
# its committed legs) at the task's default 4096 envs x 24 steps, rounded up, so that the README's main job trains
# for the budget the committed chains had (docs/TRAINING.md, "Reproducing the committed policies"; checked against
# the committed runs by tests/runs/test_default_budgets.py). Table IV's ablation experts take their full expert's
# budget (ppo_cfg budget_of: the same budget, as Table IV compares); tasks without a committed policy keep 3000.
COMMITTED_ITERATIONS = {"squid_triangle": 1282, "squid_circle": 358, "squid_half_circle": 793, "squid_gap": 609,
                        "squid_vrl": 774}


def ppo_cfg(experiment: str, budget_of: str = "") -> type:
    """Return a PPO config class whose runner writes to ``logs/<experiment>``, with the default iterations of
    ``budget_of`` (default: the experiment itself; Table IV's ablation experts take their full expert's budget)."""

    class Cfg(TunnelRobotCfgPPO):
        class runner(TunnelRobotCfgPPO.runner):
            experiment_name = experiment
            max_iterations = COMMITTED_ITERATIONS.get(budget_of or experiment, TunnelRobotCfgPPO.runner.max_iterations)

    Cfg.__name__ = f"PPO_{experiment}"
    return Cfg
