"""The PPO train config (``LeggedRobotCfgPPO``, legged_gym style) as the dict rsl-rl's runner takes."""

from __future__ import annotations

from squid.utils.config import class_to_dict


def ppo_runner_dict(train_cfg) -> dict:
    """Map a ``LeggedRobotCfgPPO`` instance (or namespaces with its policy/runner/algorithm sections) onto
    rsl-rl 5.5.1's OnPolicyRunner dict."""
    p, r = train_cfg.policy, train_cfg.runner
    distribution = {"class_name": "GaussianDistribution", "init_std": p.init_noise_std, "std_type": "scalar"}
    return {
        "num_steps_per_env": int(r.num_steps_per_env),
        "save_interval": int(r.save_interval),
        "obs_groups": {k: list(v) for k, v in r.obs_groups.items()},
        "run_name": r.run_name,
        "logger": r.logger,
        "exact_resume": bool(getattr(r, "exact_resume", False)),  # configs saved before 2026-12-17 have none
        "update_graph": bool(getattr(r, "update_graph", False)),  # squid.rl.ppo_update; configs before 2026-12-24 have none
        "read_free_draw": bool(getattr(r, "read_free_draw", True)),  # squid.rl.action_draw (bit for bit rsl-rl's)
        "algorithm": {"class_name": "PPO", **class_to_dict(train_cfg.algorithm)},
        "actor": {"class_name": "MLPModel", "hidden_dims": list(p.actor_hidden_dims), "activation": p.activation,
                  "obs_normalization": bool(p.obs_normalization), "distribution_cfg": distribution},
        "critic": {"class_name": "MLPModel", "hidden_dims": list(p.critic_hidden_dims), "activation": p.activation,
                   "obs_normalization": bool(p.obs_normalization)},
    }
