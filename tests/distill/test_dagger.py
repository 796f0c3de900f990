"""The DAgger algorithm: GRU state reset on done, beta mixing, per-class labels in the buffer, loss decrease."""

import os

import pytest
import torch
from distill_helpers import NUM_ACTIONS, NUM_ENVS, DummyTunnelEnv, small_cfg, teacher_bias

from squid.distill import DAgger, build_multi_teacher, make_student, resolve_teachers


def make_alg(logs, cfg=None, env=None):
    """Return (DAgger, env) on the dummy env with the dummy teachers."""
    cfg = cfg or small_cfg()
    env = env or DummyTunnelEnv()
    obs = env.get_observations()
    teacher = build_multi_teacher(resolve_teachers([os.path.join(logs, "*")], verbose=False), obs, NUM_ACTIONS, "cpu")
    student = make_student(cfg.student, obs["student"].shape[-1], tuple(obs["depth"].shape[1:]), NUM_ACTIONS)
    return DAgger(student, teacher, NUM_ENVS, cfg, "cpu", seed=0), env


def rollout(alg, env, steps=None):
    """Collect ``steps`` (default: one full rollout) steps and return the executed actions per step."""
    obs, executed = env.get_observations(), []
    with torch.inference_mode():
        for _ in range(steps or alg.num_steps):
            actions = alg.act(obs)
            executed.append(actions)
            obs, rew, dones, extras = env.step(actions)
            alg.process_env_step(obs, rew, dones, extras)
    return executed


def test_hidden_state_resets_on_done(logs):
    alg, env = make_alg(logs)
    obs = env.get_observations()
    alg.act(obs)
    dones = torch.zeros(NUM_ENVS, dtype=torch.long)
    dones[[1, 4]] = 1
    alg.process_env_step(obs, None, dones, {})
    assert (alg.hidden[:, [1, 4]] == 0).all()
    assert (alg.hidden[:, [0, 2, 3]].abs().sum(-1) > 0).all()
    # a reset env acts exactly as a fresh student from the zero state
    proprio, depth = obs["student"], obs["depth"]
    a_next, _ = alg.student(proprio, depth, alg.hidden)
    a_fresh, _ = alg.student(proprio, depth, alg.student.initial_hidden(NUM_ENVS))
    torch.testing.assert_close(a_next[[1, 4]], a_fresh[[1, 4]])
    assert not torch.allclose(a_next[0], a_fresh[0])


def test_sequence_replay_matches_stepping_with_resets(logs):
    alg, _ = make_alg(logs)
    s = alg.student
    T, B = 6, 3
    proprio, depth = torch.randn(T, B, s.proprio_dim), torch.rand(T, B, *s.depth_shape)
    dones = torch.zeros(T, B, dtype=torch.bool)
    dones[2, 0] = dones[4, 2] = True
    h0 = torch.randn(s.rnn_num_layers, B, s.rnn_hidden_dim)
    seq, _ = s.forward_sequence(proprio, depth, h0, dones)
    h = h0
    for t in range(T):
        a, h = s(proprio[t], depth[t], h)
        torch.testing.assert_close(seq[t], a, rtol=1e-5, atol=1e-5)
        h = h * (~dones[t]).float().view(1, B, 1)


@pytest.mark.parametrize("beta, teacher_drives", [(1.0, True), (0.0, False)])
def test_beta_decides_who_drives(logs, beta, teacher_drives):
    cfg = small_cfg()
    cfg.beta.schedule, cfg.beta.initial = "constant", beta
    alg, env = make_alg(logs, cfg)
    executed = torch.stack(rollout(alg, env))
    r = alg.rollout
    torch.testing.assert_close(executed, r["label"] if teacher_drives else r["student_action"])


def test_buffer_holds_class_teacher_labels(logs):
    alg, env = make_alg(logs)
    rollout(alg, env)
    alg.update()
    b = alg.buffer
    assert len(b) == NUM_ENVS * alg.num_steps // alg.chunk_length
    for k in range(4):
        rows = slice(b.class_start[k], b.class_start[k] + b.class_size[k])  # class k's filled slots
        assert b.class_size[k] > 0 and (b.data["tunnel_class"][rows, 0] == k).all()
        assert ((b.data["label"][rows] - teacher_bias(k)).abs() < 5.0).all()
    assert b.data["depth"].dtype == torch.float16


def test_update_reduces_loss_on_a_fixed_batch(logs):
    alg, env = make_alg(logs)
    rollout(alg, env)
    stats = alg.update()
    assert {"behavior", "behavior/gap", "action_error/triangle"} <= set(stats)
    batch = alg.buffer.sample(16, torch.Generator().manual_seed(3))
    before = alg.evaluate_batch(batch)
    alg.update_batch(batch)
    assert alg.evaluate_batch(batch) < before


def test_huber_loss_and_bad_loss_type(logs):
    cfg = small_cfg()
    cfg.algorithm.loss_type = "huber"
    alg, _ = make_alg(logs, cfg)
    a, b = torch.zeros(1, 1, 2), torch.tensor([[[0.5, 3.0]]])
    torch.testing.assert_close(alg.action_loss(a, b), torch.tensor([[(0.125 + 2.5) / 2]]))
    cfg.algorithm.loss_type = "l1"
    with pytest.raises(ValueError, match="loss_type"):
        make_alg(logs, cfg)


def test_depth_augmentation_switch_noises_the_student_depth_only(logs):
    cfg = small_cfg()
    cfg.depth_augmentation.enabled = True
    alg, env = make_alg(logs, cfg)
    obs = env.get_observations()
    proprio, depth = alg.student_inputs(obs)
    torch.testing.assert_close(proprio, obs["student"])
    assert depth.shape == obs["depth"].shape and not torch.equal(depth, obs["depth"])
    assert make_alg(logs)[0].depth_augmentation is None  # off by default: TunnelRobot augments itself


def test_error_beta_decays_on_the_rollout_error_and_survives_save_load(logs):
    """Under the "error" schedule update() feeds the rollout's action error to beta, and save/load keeps beta."""
    cfg = small_cfg()
    cfg.beta.schedule, cfg.beta.initial, cfg.beta.final = "error", 1.0, 0.0
    cfg.beta.decay_rate, cfg.beta.slow_decay_rate = 0.5, 0.9
    cfg.beta.error_threshold = 1.0e6  # every error is small: the fast rate
    alg, env = make_alg(logs, cfg)
    alg.set_iteration(0)
    rollout(alg, env)
    alg.update()
    alg.set_iteration(1)
    assert alg.beta == pytest.approx(0.5)
    cfg.beta.error_threshold = 1.0e-9  # every error is large: the slow rate
    fresh, _ = make_alg(logs, cfg)
    assert fresh.beta == 1.0
    fresh.load(alg.save())
    fresh.set_iteration(2)
    assert fresh.beta == pytest.approx(0.5)
    rollout(fresh, env)
    fresh.update()
    fresh.set_iteration(3)
    assert fresh.beta == pytest.approx(0.45)


def test_a_nonfinite_loss_restores_the_student_and_raises(logs):
    """NaN teacher labels make the loss NaN: update() raises and the student keeps its weights from before."""
    from squid.rl.base import NonFiniteLoss

    alg, env = make_alg(logs)
    rollout(alg, env)
    before = {k: v.clone() for k, v in alg.student.state_dict().items()}
    alg.rollout["label"].fill_(float("nan"))
    with pytest.raises(NonFiniteLoss, match="non-finite loss"):
        alg.update()
    for k, v in alg.student.state_dict().items():
        assert torch.equal(v, before[k]), k
