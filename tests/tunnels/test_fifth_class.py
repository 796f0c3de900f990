"""A toy fifth tunnel class, defined and registered here: a course, a report row and an env build with it.

What a new class needs is what this file writes: one Profile dataclass (geometry, Table I and II rows; the hooks'
defaults suffice), one ``register`` call (registry.py's line), one config (a TunnelRobotCfg with its class).
References are independent of the generator: trimesh ray casts and the rectangle's closed-form largest box.
"""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from squid.tunnels import TUNNEL_CLASSES, Profile, make_course, make_grid, register, unregister
from squid.tunnels.passability import DEFAULT_MARGIN, GO2_CROUCH_HEIGHT, GO2_CROUCH_WIDTH


@dataclass(frozen=True)
class RectangleProfile(Profile):
    """A rectangular tunnel ``width`` x ``height`` (m) standing on the floor at v = 0."""

    width: float
    height: float
    tunnel_class = "rectangle"
    table_i = {"height": (0.45, -0.10), "width": (0.60, -0.075)}  # both shrink; d_max 2.0 at height 0.25 m
    table_ii = {
        "low": {"height": (0.40, 0.45), "width": (0.55, 0.60)},
        "medium": {"height": (0.32, 0.40), "width": (0.48, 0.55)},
        "high": {"height": (0.25, 0.32), "width": (0.45, 0.48)},
    }

    def polygon(self) -> np.ndarray:
        w2 = self.width / 2
        return np.array([[w2, 0.0], [w2, self.height], [-w2, self.height], [-w2, 0.0]])

    def center(self) -> np.ndarray:
        return np.array([0.0, self.height / 2])

    def params(self) -> dict:
        return {"width": float(self.width), "height": float(self.height)}


@pytest.fixture
def rectangle():
    """Register the toy class for one test; the registry is the paper's four again afterwards."""
    register(RectangleProfile)
    try:
        yield RectangleProfile
    finally:
        unregister("rectangle")


def _section(course, k, cast):
    """Return the (width, height) of block k measured by ray casts from its mid-block axis point (m)."""
    block = course.params[k]
    s_mid = 0.5 * (block["s_start"] + block["s_end"])
    point, _ = course.centerline.sample(s_mid)
    j = int(np.argmin(np.abs(course.centerline.s - block["s_start"])))
    lat, up = course.centerline.lateral[j], course.centerline.up[j]
    origin = point[0] + 0.5 * block["height"] * up
    hits, _ = cast(course.mesh, np.repeat(origin[None], 4, 0), np.stack([lat, -lat, up, -up]))
    d = np.linalg.norm(hits - origin, axis=1)
    return d[0] + d[1], d[2] + d[3]


def test_course_of_the_fifth_class(rectangle, rays):
    cast, _ = rays
    assert TUNNEL_CLASSES[-1] == "rectangle" and len(TUNNEL_CLASSES) == 5
    train = make_course("rectangle", difficulty=2.0, seed=1, num_blocks=3)
    assert train.class_index == 4 and np.all(train.labels.class_index == 4)
    ds = [b["difficulty"] for b in train.params]
    assert ds == sorted(ds) and 0.0 <= ds[0] and ds[-1] <= 2.0
    for k, b in enumerate(train.params):  # Table I: both parameters follow the block's difficulty
        assert b["height"] == pytest.approx(0.45 - 0.10 * b["difficulty"], abs=1e-12)
        assert b["width"] == pytest.approx(0.60 - 0.075 * b["difficulty"], abs=1e-12)
        width, height = _section(train, k, cast)
        assert width == pytest.approx(b["width"], abs=1e-6) and height == pytest.approx(b["height"], abs=1e-6)
    for band, ranges in RectangleProfile.table_ii.items():
        course = make_course("rectangle", band=band, seed=2, num_blocks=4)
        assert [b["band"] for b in course.params] == [band] * 4  # labels: the main parameter inverted by Table I
        for b in course.params:
            for name, (lo, hi) in ranges.items():
                assert lo <= b[name] <= hi
        heights = [b["height"] for b in course.params]
        assert heights == sorted(heights, reverse=True)  # rising difficulty: the ceiling comes down
    again = make_course("rectangle", band="high", seed=2, num_blocks=4)
    np.testing.assert_array_equal(again.mesh.vertices, course.mesh.vertices)  # seeded
    grid = make_grid(("circle", "rectangle"), num_rows=2, num_cols=2, num_blocks=1, seed=0)
    assert grid.class_index.tolist() == [[1, 4], [1, 4]]


def test_report_row_of_the_fifth_class(rectangle):
    from squid.tunnels import report
    from squid.tunnels.articulated import course_passable

    need_w, need_h = GO2_CROUCH_WIDTH + 2 * DEFAULT_MARGIN, GO2_CROUCH_HEIGHT + DEFAULT_MARGIN
    for band, ranges in RectangleProfile.table_ii.items():
        row = report.band_passability("rectangle", band)
        # closed form: the box fits iff the rectangle is wider and taller; the spare height is height - need_h
        (h_lo, h_hi), (w_lo, _) = ranges["height"], ranges["width"]
        assert w_lo > need_w and h_lo > need_h  # every corner of every band admits the box
        assert row["class"] == "rectangle" and row["passable"] == "yes"
        assert row["clearance_min"] == pytest.approx(h_lo - need_h, abs=0.004)
        assert row["clearance_max"] == pytest.approx(h_hi - need_h, abs=0.004)
    assert [r["class"] for r in report.report_rows()][-3:] == ["rectangle"] * 3
    middle = report.representative_profile("rectangle", "medium").params()
    assert middle == pytest.approx({"width": 0.515, "height": 0.36})
    assert course_passable(make_course("rectangle", band="low", seed=0, num_blocks=2))


def test_env_build_with_the_fifth_class(rectangle):
    import torch

    from legged_gym_style_configs.squid.tunnel_config import TunnelRobotCfg
    from squid.envs.squid.tunnel_robot import TunnelRobot

    class RectangleCfg(TunnelRobotCfg):  # the class's config: its expert task would register this
        class tunnel(TunnelRobotCfg.tunnel):
            tunnel_classes = ["rectangle"]

    cfg = RectangleCfg()
    cfg.env.num_envs = 2
    cfg.sim.device = "cpu"
    cfg.tunnel.num_rows, cfg.tunnel.num_cols, cfg.tunnel.num_blocks, cfg.tunnel.max_init_level = 2, 1, 2, 0
    cfg.noise.add_noise = False
    cfg.domain_rand.randomize_friction = cfg.domain_rand.randomize_base_mass = False
    cfg.init_state.joint_pos_noise = cfg.init_state.root_vel_noise = 0.0
    env = TunnelRobot(cfg)
    assert env.terrain.class_names[4] == "rectangle"
    assert torch.all(env.get_observations()["tunnel_class"] == 4)
    assert env.terrain.grid.courses[1][0].params[-1]["height"] < 0.35  # the top row narrows towards d_max
    for _ in range(25):
        obs, rew, dones, _ = env.step(torch.zeros(env.num_envs, env.num_actions))
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(rew).all()
    for i in range(env.num_envs):  # the base stays inside its rectangle: under the ceiling, between the walls
        course = env.terrain.grid.courses[int(env.levels[i])][int(env.cols[i])]
        base = env.base_pos[i].cpu().numpy() - (env.terrain.grid.origins[int(env.levels[i]), int(env.cols[i])]
                                                 - course.entry)
        k = int(np.argmin(np.linalg.norm(course.centerline.points - base, axis=1)))
        rel = base - course.centerline.points[k]
        width = max(b["width"] for b in course.params)
        assert abs(float(rel @ course.centerline.lateral[k])) < width / 2
        assert 0.0 < float(rel @ course.centerline.up[k]) < max(b["height"] for b in course.params)
    assert math.isfinite(float(env.progress.max()))
