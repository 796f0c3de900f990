"""The paper's real-world testbed as named simulation scenarios (issue 8, item 5): specs only, not runnable yet.

Each is one course of 1 m modular segments at fixed parameters, evaluated with the real-world protocol (10 trials,
success = at least 80 % of the length covered before a reset) and a LiDAR-like depth model for students.
Running them needs a tunnel-side hook that ``squid/tunnels`` does not have yet: ``make_course`` samples block
parameters from a band or a difficulty; a scenario needs fixed profile parameters per block (e.g.
``make_course(..., block_params=[{"radius": 0.20}] * n)``) and the env a way to take such courses
(``tunnel.scenario`` or ``tunnel.block_params``). Then ``protocol.run_class`` runs them unchanged with
``Protocol(trials=10, bands=[<one row>])`` and ``metrics.realworld_success`` is the headline column.
"""

from __future__ import annotations

from squid.envs.sensors import DepthAugmentationCfg

REALWORLD_TRIALS = 10
SEGMENT_LENGTH = 1.0  # [m] the testbed's modular segments (CourseOptions.block_length)

# parameters in the tunnels' own terms: the testbed's triangle "side length 0.60 m" is taken as the edge
# (l = 0.60 / sqrt(3) = 0.35 m in the project's centroid-to-vertex l, docs/TUNNELS.md deviation 6)
SCENARIOS = {
    "rw_circle_r020": {"tunnel_class": "circle", "params": {"radius": 0.20}, "paper_success": 0.70},
    "rw_triangle_l060_incl40": {"tunnel_class": "triangle", "params": {"edge": 0.60, "rotation_deg": 40.0},
                                "paper_success": 0.60},  # the base inclined 40 deg (the text also says 30 deg)
    "rw_gap_w050": {"tunnel_class": "gap", "params": {"gap_width": 0.50, "shelf_angle_deg": 0.0},
                    "paper_success": 0.80},
}


def lidar_depth_cfg(max_range: float = 3.0) -> DepthAugmentationCfg:
    """Return a depth model closer to a LiDAR-derived image: missing returns and range-dependent noise."""
    return DepthAugmentationCfg(
        max_range=max_range, noise=True, noise_std=0.01, noise_std_quadratic=0.005,  # 3 cm at 2 m, 5.5 cm at 3 m
        pixel_dropout=True, pixel_dropout_prob=0.05,  # sparse missing returns
        patch_dropout=True, patch_dropout_prob=0.3, dropout_fill="zero",  # occluded / absorbent regions
    )
