"""Tasks: every env class and config pair is registered here, one line per task."""

from legged_gym_style_configs.go2.go2_config import Go2FlatCfg, Go2FlatCfgPPO
from squid.utils.task_registry import task_registry


def _lazy_env(module: str, cls: str):
    """Return a factory that imports the env class on first use (keeps `import squid.envs` light)."""

    def make(*args, **kwargs):
        import importlib

        return getattr(importlib.import_module(module), cls)(*args, **kwargs)

    make.__name__ = cls
    return make


task_registry.register("go2_flat", _lazy_env("squid.envs.base.legged_robot", "LeggedRobot"), Go2FlatCfg, Go2FlatCfgPPO)

from legged_gym_style_configs.squid import tunnel_config as _tc  # noqa: E402

_TUNNEL_ENV = _lazy_env("squid.envs.squid.tunnel_robot", "TunnelRobot")
task_registry.register("squid_triangle", _TUNNEL_ENV, _tc.TriangleCfg, _tc.ppo_cfg("squid_triangle"))
task_registry.register("squid_circle", _TUNNEL_ENV, _tc.CircleCfg, _tc.ppo_cfg("squid_circle"))
task_registry.register("squid_half_circle", _TUNNEL_ENV, _tc.HalfCircleCfg, _tc.ppo_cfg("squid_half_circle"))
task_registry.register("squid_gap", _TUNNEL_ENV, _tc.GapCfg, _tc.ppo_cfg("squid_gap"))
task_registry.register("squid_mixed", _TUNNEL_ENV, _tc.MixedCfg, _tc.ppo_cfg("squid_mixed"))
# every expert in one process (squid/rl/multi_expert.py): writes squid_<class> runs, one per class
task_registry.register("squid_experts", _TUNNEL_ENV, _tc.ExpertsCfg, _tc.ppo_cfg("squid_experts"))
# Table IV's expert ablations: squid_<class>_<ablation> and squid_experts_<ablation> (one registry line per task,
# in a loop: each is the class's task with one switch, tunnel_config.EXPERT_ABLATIONS)
for _ablation, _switch in _tc.EXPERT_ABLATIONS.items():
    for _name, _cfg in (("triangle", _tc.TriangleCfg), ("circle", _tc.CircleCfg), ("half_circle", _tc.HalfCircleCfg),
                        ("gap", _tc.GapCfg), ("experts", _tc.ExpertsCfg)):
        _task = f"squid_{_name}_{_ablation}"
        task_registry.register(_task, _TUNNEL_ENV, _switch(_cfg), _tc.ppo_cfg(_task, budget_of=f"squid_{_name}"))
# V-RL baseline: one PPO agent on all four classes with the teacher observation space
task_registry.register("squid_vrl", _TUNNEL_ENV, _tc.MixedCfg, _tc.ppo_cfg("squid_vrl"))
task_registry.register("go2_posture", _lazy_env("squid.envs.posture.posture_robot", "PostureRobot"), *__import__("legged_gym_style_configs.go2.go2_posture_config", fromlist=["TASK"]).TASK)
