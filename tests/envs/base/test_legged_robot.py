"""``LeggedRobot`` behaviour: standing, the VecEnv contract, observations, terminations and subset resets."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import warp as wp
from rsl_rl.env import VecEnv
from tensordict import TensorDict

DEFAULT = np.array([0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 1.0, -1.5, -0.1, 1.0, -1.5], dtype=np.float32)
DOF_NAMES = [f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf")]
SPAWN_POS = np.array([0.0, 0.0, 0.42], dtype=np.float32)


def _rotate_inverse_np(quat_xyzw: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate world vectors into the body frame with a rotation matrix built from xyzw quaternions."""
    out = np.empty_like(v, dtype=np.float64)
    for i, (x, y, z, w) in enumerate(np.asarray(quat_xyzw, dtype=np.float64)):
        R = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        out[i] = R.T @ v[i]
    return out


# ------------------------------------------------------------------------------------------------ standing
def test_go2_stands_for_5_s_under_the_default_pose(env):
    assert env.scene.dof_names == DOF_NAMES
    np.testing.assert_allclose(env.default_dof_pos.numpy(), DEFAULT)
    zeros = torch.zeros(env.num_envs, 12)
    n_steps = int(round(5.0 / 0.02))  # 250 policy steps of 4 x 5 ms
    assert n_steps == 250
    min_height = torch.full((env.num_envs,), np.inf)
    for _ in range(n_steps):
        _, rew, dones, extras = env.step(zeros)
        assert not bool(dones.any()), f"an env was reset at step {int(env.episode_length_buf.max())}"
        assert torch.isfinite(env.joint_q).all() and torch.isfinite(rew).all()
        min_height = torch.minimum(min_height, env.joint_q[:, 2])
    assert torch.all(env.episode_length_buf == n_steps)
    height = env.joint_q[:, 2].numpy()  # flat ground at z = 0, env origins at 0
    g = _rotate_inverse_np(env.joint_q[:, 3:7].numpy(), np.tile([0.0, 0.0, -1.0], (env.num_envs, 1)))
    assert np.all(height > 0.2), f"base height after 5 s: {height}"
    assert np.all(g[:, 2] < -0.95), f"projected gravity after 5 s: {g}"
    assert torch.all(min_height > 0.15), f"lowest base height during the run: {min_height}"
    drift = np.linalg.norm(env.joint_q[:, :2].numpy(), axis=-1)
    assert np.all(drift < 0.3), f"the standing robot slid {drift} m"
    assert np.all(np.abs(env.joint_qd[:, :3].numpy()) < 0.05), "the robot should be at rest after 5 s"
    assert not bool(env.overflow_seen)
    env.check_overflow()  # raises on a contact/constraint overflow
    # the (noise-free) feet carry the robot: all four foot shapes report contact, the base none
    assert bool(env.foot_contact.all())
    assert not bool(env.termination_reasons["contact"].any())


def test_overflow_flag_raises_at_the_next_check(env, monkeypatch):
    monkeypatch.setattr(env, "overflow_seen", torch.tensor(True))
    with pytest.raises(RuntimeError, match="nconmax"):
        env.check_overflow()


# ------------------------------------------------------------------------------------------------ VecEnv
def test_vecenv_contract(env):
    assert isinstance(env, VecEnv)
    n = env.num_envs
    assert env.num_actions == 12
    assert int(env.max_episode_length) == 1000  # ceil(20 s / 0.02 s)
    assert env.episode_length_buf.shape == (n,)
    obs = env.get_observations()
    assert isinstance(obs, TensorDict)
    assert tuple(obs.batch_size) == (n,)
    assert set(obs.keys()) == {"policy", "critic"}
    # policy: lin vel 3, ang vel 3, gravity 3, commands 3, dof pos 12, dof vel 12, actions 12
    assert obs["policy"].shape == (n, 48)
    # critic: the 48 clean terms, friction 1, added mass 1, foot contacts 4, base height 1
    assert obs["critic"].shape == (n, 55)
    obs2, rew, dones, extras = env.step(torch.zeros(n, 12))
    assert isinstance(obs2, TensorDict) and tuple(obs2.batch_size) == (n,)
    assert rew.shape == (n,) and rew.dtype == torch.float32
    assert dones.shape == (n,)
    assert extras["time_outs"].shape == (n,)
    assert isinstance(extras["episode"], dict) and extras["episode"]
    for key, value in extras["episode"].items():
        assert torch.as_tensor(value).numel() == 1, key
    assert {"termination_contact", "termination_orientation", "energy_per_s"} <= set(extras["episode"])
    assert obs2["policy"].dtype == torch.float32
    assert obs2 is env.get_observations()


def test_policy_and_critic_observations_match_a_hand_layout(env):
    torch.manual_seed(5)
    actions = 0.5 * torch.randn(env.num_envs, 12)
    for _ in range(3):
        obs, *_ = env.step(actions)
    q, qd = env.joint_q.numpy(), env.joint_qd.numpy()
    quat = q[:, 3:7]
    lin = _rotate_inverse_np(quat, qd[:, 0:3])
    ang = _rotate_inverse_np(quat, qd[:, 3:6])
    grav = _rotate_inverse_np(quat, np.tile([0.0, 0.0, -1.0], (env.num_envs, 1)))
    cmd = env.commands.numpy() * np.array([2.0, 2.0, 0.25])
    expected = np.concatenate(
        [2.0 * lin, 0.25 * ang, grav, cmd, q[:, 7:] - DEFAULT, 0.05 * qd[:, 6:], actions.numpy()], axis=-1
    )
    np.testing.assert_allclose(obs["policy"].numpy(), expected, rtol=1e-4, atol=1e-5)
    critic = obs["critic"].numpy()
    np.testing.assert_allclose(critic[:, :48], expected, rtol=1e-4, atol=1e-5)  # noise is off: the same terms
    np.testing.assert_allclose(critic[:, 48], 0.875)  # friction: mean of [0.5, 1.25] (randomisation off)
    np.testing.assert_allclose(critic[:, 49], 0.0)  # added base mass (randomisation off)
    assert set(np.unique(critic[:, 50:54])) <= {0.0, 1.0}
    np.testing.assert_allclose(critic[:, 54], q[:, 2], rtol=1e-6)


def test_policy_noise_is_uniform_within_the_scaled_half_ranges():
    from squid.envs.base.observations import ObsGroup, ObsTerm

    torch.manual_seed(0)
    value = torch.full((2000, 2), 1.0)
    group = ObsGroup([ObsTerm("a", lambda: value, scale=2.0, noise=0.1), ObsTerm("b", lambda: value)],
                     clip=100.0, add_noise=True, noise_level=0.5)
    obs = group.compute()
    assert group.dim == 4 and group.slices == {"a": slice(0, 2), "b": slice(2, 4)}
    dev = obs[:, :2] - 2.0
    assert dev.abs().max() <= 0.1 * 2.0 * 0.5 + 1e-6  # half-range: noise * scale * noise_level = 0.1
    assert dev.abs().max() > 0.09 and abs(float(dev.mean())) < 0.01
    assert torch.all(obs[:, 2:] == 1.0)  # a term without noise stays exact
    clipped = ObsGroup([ObsTerm("a", lambda: 1000.0 * value)], clip=5.0, add_noise=False).compute()
    assert torch.all(clipped == 5.0)


# ------------------------------------------------------------------------------------------------ terminations
def test_terminations_on_hand_made_states(env, monkeypatch):
    n = env.num_envs
    assert n == 3
    for name in ("reset_buf", "time_out_buf", "termination_reasons"):
        monkeypatch.setattr(env, name, getattr(env, name))
    contact = torch.zeros(n, env.scene.shapes_per_world, dtype=torch.bool)
    contact[0, 0] = True  # env 0: the base (shape 0) touches the ground -> terminal
    contact[1, env.foot_rows] = True  # env 1: only feet -> not terminal
    contact[2, 3] = True  # env 2: a calf shape -> penalised, not terminal
    gravity = torch.tensor([[0.0, 0.0, -1.0], [0.0, 0.6, 0.8], [0.0, 0.0, -1.0]])  # env 1: upside down
    monkeypatch.setattr(env, "shape_in_contact", contact)
    monkeypatch.setattr(env, "projected_gravity", gravity)
    monkeypatch.setattr(env, "episode_length_buf", torch.tensor([5, 6, 1000]))  # env 2 at the time limit
    env.check_termination()
    assert env.termination_reasons["contact"].tolist() == [True, False, False]
    assert env.termination_reasons["orientation"].tolist() == [False, True, False]
    assert env.time_out_buf.tolist() == [False, False, True]
    assert env.reset_buf.tolist() == [True, True, True]
    monkeypatch.setattr(env, "episode_length_buf", torch.tensor([5, 6, 999]))
    contact[0, 0] = False
    gravity[1] = torch.tensor([0.0, 0.6, -0.8])
    env.check_termination()
    assert env.reset_buf.tolist() == [False, False, False]


def test_timeout_auto_resets_inside_step(env):
    n = env.num_envs
    zeros = torch.zeros(n, 12)
    for _ in range(5):
        env.step(zeros)
    env.episode_length_buf[1] = env.max_episode_length - 1
    obs, rew, dones, extras = env.step(zeros)
    assert dones.tolist() == [False, True, False]
    assert extras["time_outs"].tolist() == [False, True, False]
    assert env.episode_length_buf.tolist() == [6, 0, 6]
    # the returned observation of env 1 is its fresh spawn state: base at the spawn point, default joints
    np.testing.assert_allclose(env.joint_q[1, :3].numpy(), SPAWN_POS, atol=1e-7)
    np.testing.assert_allclose(env.joint_q[1, 7:].numpy(), DEFAULT, atol=1e-7)
    np.testing.assert_allclose(obs["policy"][1, 12:24].numpy(), 0.0, atol=1e-6)  # dof_pos - default
    np.testing.assert_allclose(obs["critic"][1, 54].numpy(), 0.42, atol=1e-6)  # base height
    assert env.joint_q[0, 2] < 0.4 and env.joint_q[2, 2] < 0.4  # the others have kept falling/standing
    assert float(env.energy_buf[1]) == 0.0 and float(env.energy_buf[0]) > 0.0
    # a time-out is not a failure: the episode log counts no termination for it
    assert float(extras["episode"]["termination_contact"]) == 0.0
    assert float(extras["episode"]["termination_orientation"]) == 0.0
    assert float(extras["episode"]["energy_per_s"]) > 0.0


# ------------------------------------------------------------------------------------------------ commands
def test_command_resampling_respects_ranges_and_zeroes_small_planar_commands(env, monkeypatch):
    monkeypatch.setattr(env, "commands", env.commands.clone())
    monkeypatch.setattr(env, "heading_target", env.heading_target.clone())
    torch.manual_seed(2)
    mask = torch.tensor([True, False, True])
    kept = env.commands[1].clone()
    draws = []
    for _ in range(300):
        env._resample_commands(mask)
        draws.append(env.commands[[0, 2]].clone())
        assert torch.equal(env.commands[1], kept)
    c = torch.cat(draws)
    assert c.abs().max() <= 1.0  # ranges [-1, 1] m/s, m/s, rad/s
    planar = torch.linalg.vector_norm(c[:, :2], dim=-1)
    assert torch.all((planar == 0.0) | (planar >= 0.1))
    # P(|v_xy| < 0.1) for v uniform on [-1, 1]^2 is pi 0.01 / 4 ~ 0.8 %: some, not many, of 600 draws
    assert 0 < int((planar == 0.0).sum()) < 30
    assert float(c[:, 2].std()) > 0.4  # yaw rates spread over the range (uniform std 0.577)


# ------------------------------------------------------------------------------------------------ reset subset
def test_reset_of_a_subset_leaves_the_others_untouched(env, monkeypatch):
    n = env.num_envs
    torch.manual_seed(11)
    actions = 0.6 * torch.randn(n, 12)  # different actions per env so the worlds drift apart
    for _ in range(8):
        env.step(actions)
    assert not torch.equal(env.joint_q[0], env.joint_q[1])
    monkeypatch.setattr(env.cfg.init_state, "joint_pos_noise", 0.1)
    monkeypatch.setattr(env.cfg.init_state, "root_vel_noise", 0.5)
    mask = torch.tensor([True, False, True])
    keep = ~mask
    body_q = wp.to_torch(env.scene.state_0.body_q).view(n, env.scene.bodies_per_world, 7)
    before = {
        "joint_q": env.joint_q.clone(), "joint_qd": env.joint_qd.clone(), "body_q": body_q.clone(),
        "episode_length_buf": env.episode_length_buf.clone(), "commands": env.commands.clone(),
        "actions": env.actions.clone(), "last_actions": env.last_actions.clone(),
        "energy_buf": env.energy_buf.clone(), "feet_air_time": env.feet_air_time.clone(),
        "heading_target": env.heading_target.clone(), "last_dof_vel": env.last_dof_vel.clone(),
    }
    env.reset_idx(mask)
    after = {
        "joint_q": env.joint_q, "joint_qd": env.joint_qd, "body_q": body_q,
        "episode_length_buf": env.episode_length_buf, "commands": env.commands, "actions": env.actions,
        "last_actions": env.last_actions, "energy_buf": env.energy_buf, "feet_air_time": env.feet_air_time,
        "heading_target": env.heading_target, "last_dof_vel": env.last_dof_vel,
    }
    for name in before:
        assert torch.equal(after[name][keep], before[name][keep]), f"{name} of an unmasked env changed"

    q, qd = env.joint_q[mask].numpy(), env.joint_qd[mask].numpy()
    np.testing.assert_array_equal(q[:, :3], np.tile(SPAWN_POS, (2, 1)))  # env origins are all 0 on flat ground
    np.testing.assert_array_equal(q[:, 3:7], np.tile([0.0, 0.0, 0.0, 1.0], (2, 1)))
    dev = q[:, 7:] - DEFAULT
    assert np.all(np.abs(dev) <= 0.1 + 1e-6) and np.abs(dev).max() > 0.0  # noise drawn, within half-range
    assert np.all(np.abs(qd[:, :6]) <= 0.5 + 1e-6) and np.abs(qd[:, :6]).max() > 0.0
    np.testing.assert_array_equal(qd[:, 6:], 0.0)
    assert env.episode_length_buf[mask].tolist() == [0, 0]
    for name in ("actions", "last_actions", "energy_buf", "feet_air_time", "last_dof_vel"):
        assert torch.all(after[name][mask] == 0), name
    assert torch.all(env.commands[mask].abs() <= 1.0)
    # the masked worlds' body poses were recomputed from the new joint state (base body = free joint)
    np.testing.assert_allclose(body_q[mask, 0, :3].numpy(), np.tile(SPAWN_POS, (2, 1)), atol=1e-6)
    np.testing.assert_allclose(np.abs(body_q[mask, 0, 6].numpy()), 1.0, atol=1e-6)

    # and stepping goes on from there: reset worlds start counting again, the others keep counting
    obs, rew, dones, _ = env.step(torch.zeros(n, 12))
    assert env.episode_length_buf.tolist() == [1, 9, 1]
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(rew).all()


def test_reset_outside_inference_mode_after_a_rollout(env):
    """rsl-rl steps the env under torch.inference_mode; a later reset or step outside it must still work."""
    zeros = torch.zeros(env.num_envs, 12)
    with torch.inference_mode():
        for _ in range(2):
            env.step(zeros)
    env.reset_idx(torch.tensor([True, False, False]))  # e.g. an evaluation script after training
    assert env.episode_length_buf.tolist() == [0, 2, 2]
    env.step(zeros)
    assert env.episode_length_buf.tolist() == [1, 3, 3]
