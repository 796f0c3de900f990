"""Helpers shared by the TunnelRobot tests: a tiny CPU tunnel config (importable by the test modules here)."""

from __future__ import annotations

NUM_ENVS = 2


def small_tunnel_cfg(task: str, num_envs: int = NUM_ENVS, **tunnel):
    """Return a task config for CPU tests: tiny grid, no noise, no randomisation, depth on."""
    from squid.envs import task_registry

    cfg, _ = task_registry.get_cfgs(task)
    cfg.env.num_envs = num_envs
    cfg.sim.device = "cpu"
    cfg.tunnel.num_rows, cfg.tunnel.num_cols, cfg.tunnel.num_blocks = 2, 1, 2
    cfg.tunnel.max_init_level = 0
    for k, v in tunnel.items():
        setattr(cfg.tunnel, k, v)
    cfg.noise.add_noise = False
    cfg.domain_rand.randomize_friction = cfg.domain_rand.randomize_base_mass = False
    cfg.init_state.joint_pos_noise = cfg.init_state.root_vel_noise = 0.0
    cfg.depth.enable = True
    cfg.depth.augment = False
    return cfg
