"""Curriculum promotion/demotion on synthetic progress, and episode metrics (paper Eq. 2) on hand-made traces."""

import pytest
import torch

from squid.envs.squid.curriculum import update_levels
from squid.envs.squid.tunnel_metrics import TunnelMetrics, collision_onsets, episode_figures


def test_levels_move_up_on_pass_down_on_short_progress():
    """Passed -> +1; covered < half -> -1; otherwise unchanged; never below 0."""
    levels = torch.tensor([0, 2, 2, 2, 0])
    passed = torch.tensor([True, True, False, False, False])
    progress = torch.tensor([1.0, 1.0, 0.7, 0.2, 0.1])
    new = update_levels(levels, passed, progress, num_levels=5)
    assert new.tolist() == [1, 3, 2, 1, 0]


def test_passing_the_top_row_sends_envs_to_a_random_row():
    """Envs that pass the hardest row land on any row of the grid, about uniformly; the others still move by one."""
    torch.manual_seed(0)
    levels = torch.cat([torch.full((400,), 3), torch.tensor([1, 2])])
    passed = torch.ones(402, dtype=torch.bool)
    new = update_levels(levels, passed, torch.ones(402), num_levels=4)
    counts = torch.bincount(new[:400], minlength=4)
    assert counts.sum() == 400 and counts.min() > 60, f"rows after passing the top: {counts.tolist()}"
    assert new[400:].tolist() == [2, 3]


def test_wrap_min_keeps_top_row_passers_near_the_top():
    """With wrap_min = 2 of 4 rows, envs passing the top row land on rows 2 and 3 only, about evenly; a wrap_min
    outside the rows is refused, naming it."""
    torch.manual_seed(0)
    new = update_levels(torch.full((400,), 3), torch.ones(400, dtype=torch.bool), torch.ones(400), num_levels=4,
                        wrap_min=2)
    counts = torch.bincount(new, minlength=4)
    assert counts[:2].tolist() == [0, 0] and counts[2:].min() > 160, f"rows after passing the top: {counts.tolist()}"
    with pytest.raises(ValueError, match=r"wrap_min=4 is outside the allowed range \[0, 3\]"):
        update_levels(torch.zeros(2, dtype=torch.long), torch.ones(2, dtype=torch.bool), torch.ones(2), 4, wrap_min=4)


def test_episode_figures_are_per_metre_of_the_distance_covered():
    """Energy and collisions are divided by the distance along the centreline (paper Eq. 2): twice the distance
    for the same totals halves them; a robot that did not move gets finite figures, not inf."""
    distance = torch.tensor([0.5, 1.0, 0.0])
    f = episode_figures(torch.tensor([True, False, False]), torch.tensor([4.0, 9.0, 9.0]), distance,
                        torch.full((3,), 3.0), torch.full((3,), 2.0))
    for key in ("energy_per_m", "collisions_per_m"):
        torch.testing.assert_close(f[key][0], 2 * f[key][1])
        assert torch.isfinite(f[key][2]) and f[key][2] > f[key][0]
    assert f["success"].tolist() == [1.0, 0.0, 0.0] and f["distance"] is distance
    torch.testing.assert_close(f["energy_per_m"][:2] * distance[:2], torch.full((2,), 2.0))  # back to the total


def test_a_held_contact_is_one_collision_and_a_new_touch_another():
    """Collision events count contact onsets per shape: touch, hold, hold, release, touch again = 2 events."""
    trace = [[1, 0], [1, 0], [1, 1], [0, 1], [1, 0]]  # two shapes of one env over five steps
    prev, total = torch.zeros(1, 2, dtype=torch.bool), 0.0
    for row in trace:
        now = torch.tensor([row], dtype=torch.bool)
        total += float(collision_onsets(now, prev)[0])
        prev = now
    assert total == 3.0  # shape 0 at steps 0 and 4, shape 1 at step 2


def test_grouped_means_follow_the_last_finished_episode():
    """Means are over envs that finished, by class and band; completion time averages successes only."""
    m = TunnelMetrics(("triangle", "circle", "half_circle", "gap"), 4, torch.device("cpu"))
    m.restrict_to([1])
    done = torch.tensor([True, True, False, True])
    out = m.record(done, success=torch.tensor([True, False, True, True]), time=torch.tensor([10.0, 20.0, 5.0, 14.0]),
                   distance=torch.tensor([5.0, 2.0, 1.0, 5.0]), collisions=torch.tensor([5.0, 0.0, 0.0, 10.0]),
                   energy=torch.tensor([50.0, 10.0, 0.0, 100.0]), tunnel_class=torch.ones(4, dtype=torch.long),
                   band=torch.tensor([0, 0, 0, 2]), level=torch.zeros(4))
    assert abs(float(out["tunnel/circle/success"]) - 2 / 3) < 1e-6
    assert abs(float(out["tunnel/circle/completion_time"]) - 12.0) < 1e-6  # (10 + 14) / 2 successes
    assert abs(float(out["tunnel/circle/collisions_per_m"]) - (1.0 + 0.0 + 2.0) / 3) < 1e-6
    assert abs(float(out["tunnel/circle/low/success"]) - 0.5) < 1e-6
    assert abs(float(out["tunnel/circle/high/success"]) - 1.0) < 1e-6
    assert "tunnel/gap/success" not in out


def test_oriented_boxes_cover_a_tilted_panel_and_match_scipy_quaternions():
    """A fitted box has the panel's extents and frame; our matrix->quaternion equals scipy's up to sign."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    from squid.envs.squid.wall_boxes import _quat_xyzw, oriented_boxes

    rng = np.random.default_rng(0)
    rots = Rotation.random(64, random_state=1)
    q = _quat_xyzw(rots.as_matrix())
    ref = rots.as_quat()
    assert np.allclose(np.abs(np.sum(q * ref, axis=1)), 1.0, atol=1e-9)
    corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.2, 0.2) for sz in (-0.025, 0.025)])
    rot = Rotation.from_euler("xyz", [0.3, -0.5, 1.1])
    panel = rot.apply(corners) + [1.0, 2.0, 0.5]
    c, quat, half = oriented_boxes(panel[None] + 1e-4 * rng.standard_normal((1, 8, 3)))
    assert np.allclose(c[0], [1.0, 2.0, 0.5], atol=1e-3)
    assert np.allclose(np.sort(half[0]), [0.025, 0.2, 0.5], atol=1e-3)
    local = Rotation.from_quat(quat[0]).inv().apply(panel - c[0])
    assert np.all(np.abs(local) <= half[0] + 1e-3), "every panel corner lies inside the fitted box"


def test_quat_mul_composes_yaw_after_roll():
    """quat_mul(yaw, roll) maps body +y to the rolled-then-yawed direction (hand-checked)."""
    import math

    from squid.utils.math import quat_from_yaw, quat_mul, quat_rotate

    roll = torch.tensor([[math.sin(0.25), 0.0, 0.0, math.cos(0.25)]])  # 0.5 rad about x
    q = quat_mul(quat_from_yaw(torch.tensor([math.pi / 2])), roll)
    y_body = quat_rotate(q, torch.tensor([[0.0, 1.0, 0.0]]))
    # roll lifts +y to (0, cos .5, sin .5); yaw 90 deg turns it to (-cos .5, 0, sin .5)
    torch.testing.assert_close(y_body, torch.tensor([[-math.cos(0.5), 0.0, math.sin(0.5)]]), atol=1e-6, rtol=0)
