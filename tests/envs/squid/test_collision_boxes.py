"""The collision boxes of the tunnel walls stay out of the pathway that the ray-cast mesh shows.

Reference: the course's trimesh surface (``squid.tunnels.pathway``: a point is in the pathway when a vertical ray
from it crosses the surface an odd number of times; its depth is trimesh's distance to the surface). Before
2026-12-17 the boxes of twisted passage panels, fitted to all eight panel corners, reached up to 7.7 cm into the
pathway of triangle passages, where the triangle experts stalled.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from squid.tunnels.pathway import box_points, depth_in_pathway


def test_a_panel_box_lies_behind_its_twisted_quad():
    """Every inner corner of a twisted panel lies on or in front of the box's inner face, and the box has the
    wall's thickness behind it."""
    from squid.envs.squid.wall_boxes import panel_boxes

    quad = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.02], [0.3, 0.2, -0.01], [0.0, 0.2, 0.03]])  # 4 cm twist
    panel = np.concatenate([quad, quad + [0.0, 0.0, -0.1]])[None]  # the wall, 0.1 m thick, lies below (-z)
    c, q, h = panel_boxes(panel)
    rot = Rotation.from_quat(q[0])
    outward = rot.apply([0.0, 0.0, 1.0])
    assert outward[2] < -0.99  # the box's third axis points into the wall
    assert h[0, 2] == pytest.approx(0.05)
    along = (quad - c[0]) @ outward  # the inner face is at -h_z along the outward axis
    assert np.all(along <= -h[0, 2] + 1e-9), "a corner lies behind the inner face: the box stands in the pathway"
    assert along.max() == pytest.approx(-h[0, 2])  # ...at the outermost corner, so the dent is no deeper


@pytest.mark.parametrize("walls", ["today", "before"])
@pytest.mark.parametrize("tunnel_class", ["triangle", "gap"])
def test_wall_boxes_stay_out_of_the_pathway(tunnel_class, walls):
    """Twisting and tapering passages (unlike rotations, gap widths and angles next to each other): no box
    point lies more than 1.5 cm inside the pathway. The walls before 2026-12-17 (2-segment passages, boxes
    fitted to all eight corners: ``tunnel.passage_max_skew=1.0``, ``tunnel.wall_boxes="all_corners"``) reach
    more than 3 cm in, which the reference must see."""
    from squid.envs.squid.wall_boxes import course_boxes
    from squid.tunnels import CourseOptions, make_course

    params = {"triangle": [{"edge": 0.83, "rotation_deg": 68.0}, {"edge": 0.83, "rotation_deg": 12.0},
                           {"edge": 0.75, "rotation_deg": 56.0}],
              "gap": None}[tunnel_class]
    kw = {"block_params": params} if params else {"band": "medium", "seed": 0}
    skew, fit = (0.06, "panel") if walls == "today" else (1.0, "all_corners")
    course = make_course(tunnel_class, options=CourseOptions(wall_thickness=0.1, passage_max_skew=skew), **kw)
    c, q, h = course_boxes(course, course.entry, fit)
    depth = depth_in_pathway(course.mesh, box_points(c, q, h, 300, np.random.default_rng(0)))
    if walls == "today":
        assert depth.max() < 0.015, f"a wall box reaches {depth.max() * 100:.1f} cm into the pathway"
    else:
        assert depth.max() > 0.03, f"the old walls reach only {depth.max() * 100:.1f} cm into the pathway"


def test_the_task_config_chooses_the_walls():
    """``tunnel.passage_max_skew`` and ``tunnel.wall_boxes`` reach the grid and its boxes (a resolved config
    records which walls a run trained on); bad values are refused with the allowed ones."""
    from squid.envs.squid.tunnel_terrain import TunnelTerrain
    from squid.envs.squid.wall_boxes import course_boxes
    from tests.envs.squid.tunnel_helpers import small_tunnel_cfg

    cfg = small_tunnel_cfg("squid_triangle", num_blocks=3).tunnel
    today = TunnelTerrain(cfg, "cpu")
    cfg.passage_max_skew, cfg.wall_boxes = 1.0, "all_corners"
    before = TunnelTerrain(cfg, "cpu")
    assert before.wall_boxes == "all_corners"
    pieces = [sum(len(course.pieces) for _, _, course, _ in t.grid.placed()) for t in (today, before)]
    assert pieces[0] > pieces[1], f"finer passages should have more panels: {pieces}"
    i, j, course, origin = next(iter(before.grid.placed()))  # the window boxes are the chosen fit's
    panels, cell = before.window_panels(), i * before.num_cols + j
    for fit, same in (("all_corners", True), ("panel", False)):
        half = course_boxes(course, origin, fit)[2]
        got = panels["half"][panels["start"][cell]:panels["end"][cell]]
        assert (got.shape == half.shape and np.allclose(got, half)) == same, fit
    cfg.wall_boxes = "corners"
    with pytest.raises(ValueError, match=r"tunnel.wall_boxes='corners'; allowed: 'panel', 'all_corners'"):
        TunnelTerrain(cfg, "cpu")
    cfg.wall_boxes, cfg.passage_max_skew = "panel", 0.0
    with pytest.raises(ValueError, match=r"passage_max_skew=0.0 is outside the allowed range"):
        TunnelTerrain(cfg, "cpu")


def test_the_task_config_chooses_the_training_courses():
    """``tunnel.training_approach`` and ``tunnel.block_floor`` reach the training grid: the entry of every course
    is the class's easiest section, and the blocks of the top row rise from block_floor x its difficulty."""
    from squid.envs.squid.tunnel_terrain import TunnelTerrain
    from squid.tunnels.difficulty import DIFFICULTY_MAX
    from tests.envs.squid.tunnel_helpers import small_tunnel_cfg

    cfg = small_tunnel_cfg("squid_circle", num_blocks=3).tunnel
    assert (cfg.training_approach, cfg.block_floor) == (True, 0.5)  # the task's default (DESIGN.md, deviation 14)
    cfg.training_approach, cfg.block_floor = False, 0.0
    plain = TunnelTerrain(cfg, "cpu")
    cfg.training_approach, cfg.block_floor = True, 0.6
    tapered = TunnelTerrain(cfg, "cpu")
    top = min(DIFFICULTY_MAX["circle"], float(cfg.max_difficulty.get("circle", DIFFICULTY_MAX["circle"])))
    last = tapered.num_rows - 1
    for j in range(tapered.num_cols):
        first = tapered.grid.courses[last][j].params[0]["difficulty"]
        assert first >= 0.6 * top - 1e-9, (first, top)
        # the entry ring is the difficulty-0 circle (r 0.24 m): its highest point is 0.48 m above its lowest
        for t, height in ((tapered, 0.48), (plain, None)):
            course = t.grid.courses[last][j]
            entry = course.ceiling_height[0] - course.floor_height[0]
            if height is not None:
                assert entry == pytest.approx(height, abs=2e-3)
            else:
                assert entry < 0.48 - 1e-3  # without the approach the course begins in its first block
    cfg.block_floor = 1.0
    with pytest.raises(ValueError, match=r"block_floor=1.0 is outside the allowed range \[0.0, 0.9\]"):
        TunnelTerrain(cfg, "cpu")


def test_the_triangle_trains_on_whole_high_band_courses():
    """The triangle task's top curriculum row holds courses whose every block is in Table II's high band (l 0.30-
    0.35 m), as every high-band evaluation course is; with the other tasks' block_floor (0.5) none is."""
    from legged_gym_style_configs.squid.tunnel_config import TriangleCfg, TunnelRobotCfg
    from squid.envs.squid.tunnel_terrain import TunnelTerrain
    from squid.tunnels.classes.triangle import TriangleProfile

    tcfg = TriangleCfg().tunnel
    lo, hi = TriangleProfile.table_ii["high"]["l"]
    shares = {}
    for floor in (tcfg.block_floor, TunnelRobotCfg().tunnel.block_floor):
        tcfg.block_floor = floor
        terrain = TunnelTerrain(tcfg, "cpu")  # the training grid the task builds
        top = terrain.grid.courses[terrain.num_rows - 1]
        shares[floor] = sum(all(lo <= b["l"] <= hi for b in c.params) for c in top) / len(top)
    assert shares == {0.85: 1.0, 0.5: 0.0}


def test_the_mixed_grid_gives_its_triangle_columns_the_triangle_task_floor():
    """The student's, V-RL's and squid_experts' grid (MixedCfg): its triangle columns' top row lies wholly in the high
    band as the triangle expert's does, and its other classes keep the common floor (their courses are those of a
    grid without the per-class floor)."""
    from legged_gym_style_configs.squid.tunnel_config import MixedCfg, TriangleCfg
    from squid.envs.squid.tunnel_terrain import TunnelTerrain
    from squid.tunnels.classes.triangle import TriangleProfile

    tcfg = MixedCfg().tunnel
    assert tcfg.block_floor_by_class == {"triangle": TriangleCfg().tunnel.block_floor}
    lo, hi = TriangleProfile.table_ii["high"]["l"]
    terrain = TunnelTerrain(tcfg, "cpu")
    tcfg.block_floor_by_class = {}
    plain = TunnelTerrain(tcfg, "cpu")
    top, plain_top = terrain.grid.courses[terrain.num_rows - 1], plain.grid.courses[terrain.num_rows - 1]
    triangle = [j for j, c in enumerate(top) if c.tunnel_class == "triangle"]
    assert len(triangle) == len(top) // 4
    assert all(all(lo <= b["l"] <= hi for b in top[j].params) for j in triangle)
    assert not any(all(lo <= b["l"] <= hi for b in plain_top[j].params) for j in triangle)
    assert all(top[j].params == plain_top[j].params for j in range(len(top)) if j not in triangle)
