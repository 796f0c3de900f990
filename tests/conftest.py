"""Shared fixtures: a small, deterministic Go2 flat env on the CPU, built once per test session.

Building a ``LeggedRobot`` costs about 10 s on 2 CPU cores even with a warm Warp kernel cache, so the env
tests share one 3-world env. Tests that step it start from ``env`` (a full reset); tests that hand-fill its
buffers or edit its config do so through ``monkeypatch``, which puts everything back afterwards.
"""

from __future__ import annotations

import pytest
import torch


def make_small_env_cfg(num_envs: int = 3):
    """Return a Go2FlatCfg for CPU tests: few worlds, no observation noise, pushes, randomisation or init noise."""
    from legged_gym_style_configs.go2.go2_config import Go2FlatCfg

    cfg = Go2FlatCfg()
    cfg.env.num_envs = num_envs
    cfg.sim.device = "cpu"
    cfg.noise.add_noise = False
    cfg.domain_rand.push_robots = False
    cfg.domain_rand.randomize_friction = False
    cfg.domain_rand.randomize_base_mass = False
    cfg.init_state.joint_pos_noise = 0.0
    cfg.init_state.root_vel_noise = 0.0
    return cfg


@pytest.fixture
def small_env_cfg():
    """Return the factory ``make_small_env_cfg(num_envs=3)``."""
    return make_small_env_cfg


@pytest.fixture(scope="session")
def go2_env():
    """One 3-world Go2 flat env on the CPU for the whole session (built lazily by the first test that needs it)."""
    from squid.envs.base.legged_robot import LeggedRobot

    return LeggedRobot(make_small_env_cfg(3))


@pytest.fixture
def env(go2_env):
    """The shared env, every world reset to its spawn pose with zero actions and fresh derived state."""
    e = go2_env
    # inference mode: after an rsl-rl rollout (run under torch.inference_mode) some env buffers are inference
    # tensors that cannot be updated in place outside it (test_reset_outside_inference_mode_after_a_rollout)
    with torch.inference_mode():
        e.reset_idx(torch.ones(e.num_envs, dtype=torch.bool, device=e.device))
        e._refresh_state()
        e.obs_buf = e.compute_observations()
    return e
