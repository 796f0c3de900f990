"""Each ``_reward_<name>`` on hand-filled buffers of the shared 3-world env equals its formula, worked by hand.

Every buffer a term reads is replaced through ``monkeypatch`` (restored after each test). The expected
numbers are written out below from the config figures: tracking_sigma 0.25 m^2/s^2, policy step 0.02 s,
base_height_target 0.25 m (Go2), feet_air_time_target 0.5 s, small_command_threshold 0.1 m/s, soft limits
at 90 % of the Go2 URDF ranges.
"""

from __future__ import annotations

import copy
import math

import pytest
import torch

from squid.envs.base.legged_robot import LeggedRobot

N_SHAPES = 27  # Go2 template: base, Head_upper, Head_lower, and per leg hip, thigh, 3 calf shapes, foot


def _t(rows):
    return torch.tensor(rows, dtype=torch.float32)


@pytest.fixture
def hand(go2_env, monkeypatch):
    """Fill the env's buffers with hand-chosen states for its 3 envs and return the env."""
    env = go2_env
    assert env.num_envs == 3 and env.scene.shapes_per_world == N_SHAPES
    z12 = [0.0] * 12
    dof_pos = torch.tensor([[0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 1.0, -1.5, -0.1, 1.0, -1.5]] * 3)
    dof_pos[0, 2] = -0.83776  # FL calf at its hard upper limit
    dof_pos[1, 3] = -1.2  # FR hip beyond its lower limit
    dof_pos[1, 7] = 4.5379  # RL thigh at its hard upper limit
    contact = torch.zeros(3, N_SHAPES, dtype=torch.bool)
    contact[0, :] = True  # env 0: every robot shape touches
    contact[1, env.foot_rows] = True  # env 1: feet only
    contact[2, 0] = True  # env 2: the base ...
    contact[2, 3] = True  # ... and one FL calf shape
    values = {
        "commands": _t([[1.0, 0.0, 0.5], [0.3, -0.4, -1.0], [0.0, 0.0, 0.7]]),
        "base_lin_vel": _t([[0.5, 0.2, 0.3], [0.3, -0.4, -2.0], [0.5, -0.5, 0.0]]),
        "base_ang_vel": _t([[0.1, 0.2, 0.0], [3.0, 4.0, 1.0], [0.0, 0.0, 0.7]]),
        "dof_vel": _t([[0.5] * 12, [1.0, 2.0] + z12[:10], z12]),
        "last_dof_vel": _t([z12, [1.0, 2.0] + z12[:10], z12]),
        "torques": _t([[23.7] * 12, [float(k) for k in range(1, 13)], z12]),
        "shape_in_contact": contact,
        "first_contact": torch.tensor([[True, False, True, False], [True] * 4, [True] * 4]),
        "feet_air_time_at_contact": _t([[0.8, 0.0, 0.3, 0.0], [0.6] * 4, [1.0] * 4]),
        "projected_gravity": _t([[0.1, -0.2, -0.97], [0.6, 0.0, -0.8], [0.0, 0.0, -1.0]]),
        "base_height": _t([0.3, 0.15, 0.25]),
        "actions": _t([[0.5] * 12, [1.0] + z12[:11], [0.3] * 12]),
        "last_actions": _t([z12, [0.0, 1.0] + z12[:10], [0.3] * 12]),
        "dof_pos": dof_pos,
        "reset_buf": torch.tensor([True, True, False]),
        "time_out_buf": torch.tensor([False, True, False]),
        "rew_buf": torch.zeros(3),
        "episode_sums": {k: torch.zeros(3) for k in env.episode_sums},
    }
    for name, value in values.items():
        monkeypatch.setattr(env, name, value, raising=False)  # first_contact etc. exist after a first step
    return env


EXPECTED = {
    # exp(-||v*_xy - v_xy||^2 / 0.25): (0.5^2 + 0.2^2) = 0.29 ; 0 ; (0.5^2 + 0.5^2) = 0.5
    "tracking_lin_vel": [math.exp(-0.29 / 0.25), 1.0, math.exp(-0.5 / 0.25)],
    # exp(-(w*_z - w_z)^2 / 0.25): 0.5^2 ; (-1 - 1)^2 = 4 ; 0
    "tracking_ang_vel": [math.exp(-0.25 / 0.25), math.exp(-4.0 / 0.25), 1.0],
    "lin_vel_z": [0.3**2, 2.0**2, 0.0],
    "ang_vel_xy": [0.1**2 + 0.2**2, 3.0**2 + 4.0**2, 0.0],
    "dof_vel": [12 * 0.25, 1.0 + 4.0, 0.0],
    # ((last - now) / 0.02 s)^2 summed: 12 * (0.5 / 0.02)^2 = 12 * 625 ; 0 ; 0
    "dof_acc": [7500.0, 0.0, 0.0],
    # 12 * 23.7^2 = 6740.28 ; 1^2 + ... + 12^2 = 650 ; 0
    "torques": [6740.28, 650.0, 0.0],
    # non-foot shapes in contact: all 27 minus the 4 feet ; feet only ; base + one calf shape
    "collision": [23.0, 0.0, 2.0],
    # sum over touchdowns of (t_air - 0.5): (0.8 - 0.5) + (0.3 - 0.5) ; 4 * 0.1 ; env 2 has no planar command
    "feet_air_time": [0.1, 0.4, 0.0],
    "orientation": [0.1**2 + 0.2**2, 0.6**2, 0.0],
    "base_height": [(0.3 - 0.25) ** 2, (0.15 - 0.25) ** 2, 0.0],
    "action_rate": [12 * 0.25, 2.0, 0.0],
    # soft limits at 90 %: calf upper -1.78023 + 0.9 * 0.94247 = -0.93201 -> 0.094247 beyond ;
    # hip lower -0.94248 -> 1.2 - 0.94248 = 0.25752, RL thigh upper 2.00715 + 0.9 * 2.53075 -> 0.253075 beyond
    "dof_pos_limits": [0.094247, 0.25752 + 0.253075, 0.0],
    "termination": [1.0, 0.0, 0.0],  # env 0 failed; env 1 timed out (not a failure); env 2 runs on
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_reward_term_equals_its_formula(hand, name):
    value = getattr(hand, f"_reward_{name}")()
    assert value.shape == (3,)
    torch.testing.assert_close(value, torch.tensor(EXPECTED[name]), rtol=1e-4, atol=1e-4)


def test_every_reward_method_has_a_hand_check(go2_env):
    methods = {k[len("_reward_"):] for k in dir(go2_env) if k.startswith("_reward_")}
    assert methods == set(EXPECTED)


def test_only_nonzero_scales_become_terms_weighted_per_second(go2_env, monkeypatch):
    """A scale is a weight per second: the kept scale is it times the policy step; a zero scale drops the term."""
    from squid.utils.config import class_to_dict

    probe = copy.copy(go2_env)  # _prepare_rewards writes attributes: keep them off the shared env
    chosen = {"tracking_lin_vel": 2.0, "collision": -3.0}
    for name in class_to_dict(go2_env.cfg.rewards.scales):
        monkeypatch.setattr(go2_env.cfg.rewards.scales, name, chosen.get(name, 0.0))
    LeggedRobot._prepare_rewards(probe)
    assert probe.reward_scales == pytest.approx({k: v * go2_env.step_dt for k, v in chosen.items()})
    assert list(probe.episode_sums) == list(probe.reward_scales)  # one episode sum per kept term
    probe.step_dt = 2 * go2_env.step_dt  # a longer policy step weighs each step's term twice as much
    LeggedRobot._prepare_rewards(probe)
    assert probe.reward_scales["collision"] == pytest.approx(2 * chosen["collision"] * go2_env.step_dt)


SCALES = {"tracking_lin_vel": 0.02, "lin_vel_z": -0.04, "termination": -0.1}


def test_compute_reward_sums_scaled_terms_and_clips_before_the_termination_term(hand, monkeypatch):
    monkeypatch.setattr(hand, "reward_scales", dict(SCALES))
    monkeypatch.setattr(hand, "episode_sums", {k: torch.zeros(3) for k in SCALES})
    monkeypatch.setattr(hand.cfg.rewards, "only_positive_rewards", True)
    hand.compute_reward()
    # env 0: 0.02 exp(-1.16) - 0.04 * 0.09 = 0.0026697 > 0, then the failure adds -0.1
    # env 1: 0.02 * 1 - 0.04 * 4 = -0.14 -> clipped to 0; a time-out adds no termination penalty
    # env 2: 0.02 exp(-2) - 0 = 0.0027067
    e0 = 0.02 * math.exp(-1.16) - 0.0036
    torch.testing.assert_close(hand.rew_buf, torch.tensor([e0 - 0.1, 0.0, 0.02 * math.exp(-2.0)]), rtol=1e-5, atol=1e-7)
    # the episode sums keep every (unclipped) scaled term
    torch.testing.assert_close(hand.episode_sums["lin_vel_z"], torch.tensor([-0.0036, -0.16, 0.0]), rtol=1e-5, atol=1e-7)
    torch.testing.assert_close(hand.episode_sums["termination"], torch.tensor([-0.1, 0.0, 0.0]), rtol=1e-5, atol=1e-7)
    # a second call accumulates the sums and recomputes (not accumulates) the reward
    hand.compute_reward()
    torch.testing.assert_close(hand.episode_sums["lin_vel_z"], torch.tensor([-0.0072, -0.32, 0.0]), rtol=1e-5, atol=1e-7)
    torch.testing.assert_close(hand.rew_buf[1], torch.tensor(0.0))


def test_compute_reward_without_clipping_keeps_negative_sums(hand, monkeypatch):
    monkeypatch.setattr(hand, "reward_scales", dict(SCALES))
    monkeypatch.setattr(hand, "episode_sums", {k: torch.zeros(3) for k in SCALES})
    monkeypatch.setattr(hand.cfg.rewards, "only_positive_rewards", False)
    hand.compute_reward()
    e0 = 0.02 * math.exp(-1.16) - 0.0036
    torch.testing.assert_close(hand.rew_buf, torch.tensor([e0 - 0.1, -0.14, 0.02 * math.exp(-2.0)]), rtol=1e-5, atol=1e-7)


def test_a_scale_without_a_reward_method_raises_naming_it(go2_env, monkeypatch):
    probe = copy.copy(go2_env)  # _prepare_rewards writes attributes: keep them off the shared env
    monkeypatch.setattr(go2_env.cfg.rewards.scales, "moonwalk", 0.5, raising=False)
    with pytest.raises(ValueError, match="moonwalk"):
        LeggedRobot._prepare_rewards(probe)
    # a zero scale switches a term off, so an unknown name with scale 0 is ignored
    monkeypatch.setattr(go2_env.cfg.rewards.scales, "moonwalk", 0.0)
    LeggedRobot._prepare_rewards(probe)
    assert "moonwalk" not in probe.reward_scales
