"""The device-side episode log and NaN check give what rsl-rl's per-step host versions give."""

from __future__ import annotations

import contextlib
import io
from collections import deque

import pytest
import torch
from rsl_rl.utils.logger import Logger
from tensordict import TensorDict

from squid.rl.episode_log import EpisodeRing, NanWatch, SquidLogger


class _Writer:
    """Records add_scalar calls (the tensorboard writer's part that ``Logger.log`` uses)."""

    def __init__(self):
        self.scalars = {}

    def add_scalar(self, key, value, step):
        self.scalars[(key, step)] = float(value)


def _steps(n_envs: int, steps: int, seed: int):
    g = torch.Generator().manual_seed(seed)
    for t in range(steps):
        rewards = torch.randn(n_envs, generator=g)
        p = 0.9 if t == 3 else 0.15  # one step where more envs finish than the buffers hold
        dones = torch.rand(n_envs, generator=g) < p
        extras = {"episode": {"a": torch.rand((), generator=g), "tunnel/b": torch.rand((), generator=g)},
                  "time_outs": torch.zeros(n_envs, dtype=torch.bool)}
        yield rewards, dones, extras


def test_the_ring_holds_the_deques_last_episodes_in_order():
    ring, returns, lengths = EpisodeRing("cpu", maxlen=5), deque(maxlen=5), deque(maxlen=5)
    length = torch.zeros(12)
    for rewards, dones, _ in _steps(12, 20, seed=1):
        length += 1
        ring.add(dones, rewards, length)
        returns.extend(rewards[dones].tolist())
        lengths.extend(length[dones].tolist())
        length[dones] = 0
        got_r, got_l = ring.lists()
        assert got_r == pytest.approx(list(returns)) and got_l == pytest.approx(list(lengths))


def test_squid_logger_logs_what_rsl_rl_logs():
    cfg = {"num_steps_per_env": 24, "algorithm": {}, "logger": "tensorboard"}
    ours = SquidLogger.adopt(Logger(None, cfg, {}, 9, False, 1, 0, "cpu"))
    theirs = Logger(None, cfg, {}, 9, False, 1, 0, "cpu")
    for logger in (ours, theirs):
        logger.writer = _Writer()
    printed = []
    for it in range(3):
        for rewards, dones, extras in _steps(9, 24, seed=10 + it):
            ours.process_env_step(rewards, dones, extras)
            theirs.process_env_step(rewards, dones, extras)
        for logger in (ours, theirs):
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                logger.log(it=it, start_it=0, total_it=3, collect_time=0.5, learn_time=0.25, loss_dict={"value": 1.0},
                           learning_rate=1e-3, action_std=torch.ones(12), rnd_weight=None)
            printed.append(out.getvalue())
    assert ours.writer.scalars.keys() == theirs.writer.scalars.keys()
    for key, value in theirs.writer.scalars.items():
        assert ours.writer.scalars[key] == pytest.approx(value, rel=1e-5, abs=1e-6), key
    assert ("Train/mean_reward", 2) in ours.writer.scalars and ("tunnel/b", 2) in ours.writer.scalars
    assert printed[0::2] == printed[1::2]  # the console report too


def test_nan_watch_raises_once_per_rollout_naming_the_group():
    watch = NanWatch()
    obs = TensorDict({"policy": torch.zeros(4, 3), "critic": torch.zeros(4, 5)}, batch_size=[4])
    for _ in range(3):
        watch.add(obs, torch.zeros(4), torch.zeros(4, dtype=torch.bool))
    watch.check()  # nothing
    bad = obs.clone()
    bad["critic"][2, 1] = float("nan")
    watch.add(bad, torch.zeros(4), torch.zeros(4, dtype=torch.bool))
    watch.add(obs, torch.tensor([0.0, float("nan"), 0.0, 0.0]), torch.zeros(4, dtype=torch.bool))
    with pytest.raises(ValueError, match="observation group 'critic'.*also: rewards"):
        watch.check()
    watch.check()  # flags start over after a check
