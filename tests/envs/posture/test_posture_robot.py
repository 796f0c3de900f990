"""go2_posture: five commands in the policy observation, their sampling, and the posture reward terms by hand.

One 2-world PostureRobot on the CPU per module; buffers a test hand-fills go through ``monkeypatch``.
"""

from __future__ import annotations

import math

import pytest
import torch

from squid.envs.posture.posture_robot import pitch_from_quat, roll_from_quat


def _cfg(num_envs: int = 2):
    from squid.envs import task_registry

    cfg, _ = task_registry.get_cfgs("go2_posture")
    cfg.env.num_envs = num_envs
    cfg.sim.device = "cpu"
    cfg.noise.add_noise = False
    cfg.domain_rand.push_robots = False
    cfg.domain_rand.randomize_friction = cfg.domain_rand.randomize_base_mass = False
    cfg.init_state.joint_pos_noise = cfg.init_state.root_vel_noise = 0.0
    return cfg


@pytest.fixture(scope="module")
def env():
    from squid.envs.posture.posture_robot import PostureRobot

    return PostureRobot(_cfg())


def _quat_axis(axis, angle):
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    return torch.tensor([[axis[0] * s, axis[1] * s, axis[2] * s, c]])


def _mul(a, b):
    """Hamilton product of xyzw quaternions (1, 4)."""
    x1, y1, z1, w1 = a[0]
    x2, y2, z2, w2 = b[0]
    return torch.tensor([[w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                          w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2]])


def test_roll_and_pitch_from_quaternions():
    assert float(roll_from_quat(_quat_axis((1, 0, 0), 0.3))) == pytest.approx(0.3, abs=1e-6)
    assert float(pitch_from_quat(_quat_axis((0, 1, 0), -0.2))) == pytest.approx(-0.2, abs=1e-6)
    # ZYX order: yaw then pitch then roll; the yaw does not change roll or pitch
    q = _mul(_mul(_quat_axis((0, 0, 1), 1.1), _quat_axis((0, 1, 0), 0.15)), _quat_axis((1, 0, 0), -0.25))
    assert float(roll_from_quat(q)) == pytest.approx(-0.25, abs=1e-5)
    assert float(pitch_from_quat(q)) == pytest.approx(0.15, abs=1e-5)


def test_policy_observation_has_the_five_commands_in_layout(env):
    from squid.envs.base.legged_robot import LeggedRobot

    group = env.obs_groups["policy"]
    names = [t.name for t in group.terms]
    assert names == ["base_lin_vel", "base_ang_vel", "projected_gravity", "commands", "dof_pos", "dof_vel", "actions"]
    assert [t.name for t in group.terms] == [t.name for t in LeggedRobot._make_observation_groups(env)["policy"].terms]
    widths = {k: s.stop - s.start for k, s in group.slices.items()}
    assert widths == {"base_lin_vel": 3, "base_ang_vel": 3, "projected_gravity": 3, "commands": 5, "dof_pos": 12,
                      "dof_vel": 12, "actions": 12}
    assert group.slices["commands"] == slice(9, 14) and group.dim == 50
    cmd = torch.tensor([[0.5, -0.2, 0.3, 0.2, -0.1], [0.0, 0.0, 0.0, 0.3, 0.35]])
    env.commands.copy_(cmd)
    obs = env.compute_observations()["policy"]
    sc = env.cfg.normalization.obs_scales
    expected = cmd * torch.tensor([sc.lin_vel, sc.lin_vel, sc.ang_vel, sc.height_command, sc.roll_command])
    torch.testing.assert_close(obs[:, 9:14], expected)
    torch.testing.assert_close(env.compute_observations()["critic"][:, 9:14], expected)
    assert env.obs_buf["policy"].shape == (2, 50)


def test_commands_are_drawn_in_their_ranges(env, monkeypatch):
    r = env.cfg.commands.ranges
    big = torch.ones(env.num_envs, dtype=torch.bool)
    monkeypatch.setattr(env.cfg.commands, "nominal_prob", 0.0)
    for _ in range(20):
        env._resample_commands(big)
        for k, (lo, hi) in enumerate([r.lin_vel_x, r.lin_vel_y, r.ang_vel_yaw, r.base_height, r.roll]):
            assert bool(((env.commands[:, k] >= lo) & (env.commands[:, k] <= hi)).all()), k
    monkeypatch.setattr(env.cfg.commands, "nominal_prob", 1.0)
    env._resample_commands(big)
    assert torch.allclose(env.commands[:, 3], torch.full((2,), env.cfg.commands.stand_height))
    assert torch.all(env.commands[:, 4] == 0.0)
    keep = env.commands.clone()
    env._resample_commands(torch.zeros(2, dtype=torch.bool))
    assert torch.equal(env.commands, keep)


def test_posture_rewards_by_hand(env, monkeypatch):
    """sigma_h 0.002 m^2, sigma_r 0.02 rad^2 (go2_posture config)."""
    assert env.cfg.rewards.height_sigma == 0.002 and env.cfg.rewards.roll_sigma == 0.02
    monkeypatch.setattr(env, "base_height", torch.tensor([0.25, 0.18]))
    monkeypatch.setattr(env, "base_roll", torch.tensor([0.1, -0.3]))
    monkeypatch.setattr(env, "base_pitch", torch.tensor([0.2, -0.05]))
    monkeypatch.setattr(env, "commands", torch.tensor([[0.0, 0.0, 0.0, 0.20, 0.0], [0.0, 0.0, 0.0, 0.18, -0.4]]))
    # (0.25 - 0.20)^2 / 0.002 = 1.25; (0.18 - 0.18)^2 = 0
    torch.testing.assert_close(env._reward_tracking_height(), torch.tensor([math.exp(-1.25), 1.0]))
    # (0.1 - 0)^2 / 0.02 = 0.5; (-0.3 + 0.4)^2 / 0.02 = 0.5
    torch.testing.assert_close(env._reward_tracking_roll(), torch.tensor([math.exp(-0.5), math.exp(-0.5)]))
    torch.testing.assert_close(env._reward_pitch(), torch.tensor([0.04, 0.0025]))
    for name in ("tracking_height", "tracking_roll", "pitch"):
        assert name in env.reward_scales
    assert "base_height" not in env.reward_scales  # the fixed-target term is off


def test_state_roll_and_height_follow_the_base(env):
    """A rolled, raised base (written into the state) reads back as base_roll and base_height."""
    with torch.inference_mode():
        env.reset_idx(torch.ones(2, dtype=torch.bool))
        q = env.joint_q.clone()
        q[:, 2] = torch.tensor([0.22, 0.3])
        q[:, 3:7] = torch.cat([_quat_axis((1, 0, 0), 0.2), _quat_axis((1, 0, 0), -0.35)])
        env.joint_q.copy_(q)
        env._refresh_state()
        torch.testing.assert_close(env.base_roll, torch.tensor([0.2, -0.35]))
        torch.testing.assert_close(env.base_height, torch.tensor([0.22, 0.3]))
        env.reset_idx(torch.ones(2, dtype=torch.bool))
        env._refresh_state()
