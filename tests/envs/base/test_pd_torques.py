"""The explicit PD law of ``NewtonScene``: tau = clip(kp (q* - q) - kd qd, +-limit), written into joint_f.

The kernel is launched on hand-made Warp arrays and compared with numpy; in the env, the last substep's
torques are rebuilt from the state that substep started from and compared bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
import warp as wp

from squid.envs.base.newton_scene import pd_torque_kernel

# Go2 figures typed in here (go2_config.py / go2-facts): gains, URDF effort limits, default pose, in DOF order
KP, KD = 20.0, 0.5
LIMITS = np.array([23.7, 23.7, 45.43] * 4, dtype=np.float32)  # hip, thigh, calf per leg FL, FR, RL, RR
DEFAULT = np.array([0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 1.0, -1.5, -0.1, 1.0, -1.5], dtype=np.float32)
ACTION_SCALE = 0.25
SUBSTEP_DT, DECIMATION = 0.005, 4


def _launch(joint_q, joint_qd, target, kp, kd, limit, cpw, dpw, dt, joint_f, torque, acc):
    wp.launch(
        pd_torque_kernel,
        dim=target.shape,
        inputs=[joint_q, joint_qd, target, kp, kd, limit, cpw, dpw, dt],
        outputs=[joint_f, torque, acc],
        device="cpu",
    )


def test_kernel_matches_numpy_with_saturation_layout_and_accumulator():
    wp.init()
    W, J = 3, 4
    cpw, dpw = 7 + J, 6 + J  # free joint: 7 coordinates (pos + xyzw quaternion), 6 DoFs, then the hinges
    rng = np.random.default_rng(0)
    q_all = rng.uniform(-5.0, 5.0, size=(W, cpw)).astype(np.float32)  # free-joint entries are junk on purpose
    qd_all = rng.uniform(-5.0, 5.0, size=(W, dpw)).astype(np.float32)
    target = rng.uniform(-1.0, 1.0, size=(W, J)).astype(np.float32)
    kp = np.array([[20.0, 30.0, 40.0, 10.0]] * W, dtype=np.float32)
    kd = np.array([[0.5, 1.0, 0.25, 2.0]] * W, dtype=np.float32)
    limit = np.array([[23.7, 23.7, 45.43, 5.0]] * W, dtype=np.float32)
    # hand-chosen cases: world 0 joint 0 saturates high, joint 1 low, joint 2 stays inside, joint 3 exactly at rest
    q_all[0, 7:] = [-2.0, 2.0, 0.1, 0.3]
    qd_all[0, 6:] = [0.0, 0.0, -2.0, 0.0]
    target[0] = [1.0, -1.0, 0.3, 0.3]
    # 20*(1-(-2)) = 60 -> +23.7 ; 30*(-1-2) = -90 -> -23.7 ; 40*0.2 - 0.25*(-2) = 8.5 ; 0
    sentinel = 99.0
    joint_f_np = np.full(W * dpw, sentinel, dtype=np.float32)
    acc0 = np.full((W, J), 0.25, dtype=np.float32)
    dt = 0.005

    arrays = dict(
        joint_q=wp.array(q_all.ravel(), dtype=wp.float32, device="cpu"),
        joint_qd=wp.array(qd_all.ravel(), dtype=wp.float32, device="cpu"),
        target=wp.array(target, dtype=wp.float32, device="cpu"),
        kp=wp.array(kp, dtype=wp.float32, device="cpu"),
        kd=wp.array(kd, dtype=wp.float32, device="cpu"),
        limit=wp.array(limit, dtype=wp.float32, device="cpu"),
    )
    joint_f = wp.array(joint_f_np, dtype=wp.float32, device="cpu")
    torque = wp.zeros((W, J), dtype=wp.float32, device="cpu")
    acc = wp.array(acc0, dtype=wp.float32, device="cpu")
    args = (*arrays.values(), cpw, dpw, dt, joint_f, torque, acc)
    _launch(*args)

    expected = np.clip(kp * (target - q_all[:, 7:]) - kd * qd_all[:, 6:], -limit, limit)
    np.testing.assert_allclose(expected[0], [23.7, -23.7, 8.5, 0.0], rtol=0, atol=1e-5)  # the hand numbers
    np.testing.assert_allclose(torque.numpy(), expected, rtol=1e-6, atol=1e-5)
    assert np.all(np.abs(torque.numpy()) <= limit)
    f = joint_f.numpy().reshape(W, dpw)
    np.testing.assert_allclose(f[:, 6:], expected, rtol=1e-6, atol=1e-5)
    assert np.all(f[:, :6] == sentinel), "the floating base's 6 DoFs of joint_f must not be written"
    np.testing.assert_allclose(acc.numpy(), acc0 + np.abs(expected) * dt, rtol=1e-6, atol=1e-7)

    # a second launch accumulates again (abs_torque_dt is a running sum over the substeps of a policy step)
    _launch(*args)
    np.testing.assert_allclose(acc.numpy(), acc0 + 2.0 * np.abs(expected) * dt, rtol=1e-6, atol=1e-7)


def _pre_last_substep_state(env):
    """Return (q, qd) of the actuated joints as the last substep of the last policy step saw them.

    Each substep steps state_0 -> state_1 and swaps; after an even number of substeps ``scene.state_1``
    holds the input of the final substep, which is what its PD torques were computed from.
    """
    s, n = env.scene, env.num_envs
    q = wp.to_torch(s.state_1.joint_q).view(n, s.coords_per_world)[:, 7:]
    qd = wp.to_torch(s.state_1.joint_qd).view(n, s.dofs_per_world)[:, 6:]
    return q.clone(), qd.clone()


def test_env_torques_equal_pd_law_of_the_last_substep(env):
    torch.manual_seed(3)
    lim = torch.tensor(LIMITS)
    default = torch.tensor(DEFAULT)
    actions = 0.8 * torch.randn(env.num_envs, 12)
    for k in range(6):
        energy_before = env.energy_buf.clone()
        env.step(actions)
        target = default + ACTION_SCALE * actions
        torch.testing.assert_close(env.dof_target, target, rtol=0, atol=1e-6)
        q, qd = _pre_last_substep_state(env)
        tau = torch.clamp(KP * (target - q) - KD * qd, -lim, lim)
        torch.testing.assert_close(env.torques, tau, rtol=1e-5, atol=1e-4)
        assert torch.all(env.torques.abs() <= lim + 1e-6)
        # energy: the episode sum grows by exactly this step's sum over joints of sum_substeps |tau| dt
        torch.testing.assert_close(env.energy_buf - energy_before, env.abs_torque_dt.sum(-1), rtol=1e-5, atol=1e-5)
        # ... which includes the last substep's |tau| dt and is at most decimation * dt * limit per joint
        assert torch.all(env.abs_torque_dt >= env.torques.abs() * SUBSTEP_DT - 1e-6)
        assert torch.all(env.abs_torque_dt <= DECIMATION * SUBSTEP_DT * lim + 1e-5)
    assert not bool(env.reset_buf.any()), "the random actions should not have ended an episode in 6 steps"


def test_energy_matches_torques_when_standing_still(env):
    zeros = torch.zeros(env.num_envs, 12)
    for _ in range(100):  # settle
        env.step(zeros)
    env.step(zeros)
    # torques barely change over a policy step when standing, so sum_substeps |tau| dt ~ decimation dt |tau|
    torch.testing.assert_close(env.abs_torque_dt, DECIMATION * SUBSTEP_DT * env.torques.abs(), rtol=0.02, atol=1e-4)
    # standing under gravity needs real torques: the calves carry the most load
    assert torch.all(env.torques[:, 2::3].abs() > 1.0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_saturated_actions_give_the_limits_in_every_substep(env, sign):
    energy_before = env.energy_buf.clone()
    # 1000 is clipped to clip_actions = 100: target = default +- 25 rad, so kp |q* - q| ~ 500 N m >> limits
    env.step(torch.full((env.num_envs, 12), sign * 1000.0))
    torch.testing.assert_close(env.dof_target, (torch.tensor(DEFAULT) + sign * 25.0).expand(env.num_envs, 12), rtol=0, atol=1e-5)
    expected = sign * torch.tensor(LIMITS).expand(env.num_envs, 12)
    torch.testing.assert_close(env.torques, expected, rtol=0, atol=0)
    # every one of the 4 substeps saturated: 0.02 s * (8 * 23.7 + 4 * 45.43) N m = 7.4264 N m s per env
    torch.testing.assert_close(env.abs_torque_dt, torch.tensor(LIMITS).expand(env.num_envs, 12) * 0.02,
                               rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(env.energy_buf - energy_before, torch.full((env.num_envs,), 7.4264),
                               rtol=1e-5, atol=1e-4)
