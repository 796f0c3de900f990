"""Profile env.step and print the top costs (torch profiler table, CPU and CUDA time, kernel launch counts).

    python benchmarks/profile_step.py --task squid_circle --num_envs 4096 --device cuda:0 [env overrides ...]
"""

from __future__ import annotations

import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main() -> None:
    """Build the env, warm it up, profile ``--steps`` steps and print the table sorted by total time."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="go2_flat")
    p.add_argument("--num_envs", type=int, default=16)
    p.add_argument("--device", default="cuda:0" if torch.cuda.is_available() else "cpu")
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--rows", type=int, default=25)
    p.add_argument("overrides", nargs="*", help="env config overrides, e.g. depth.enable=True")
    a = p.parse_args()
    from squid.envs import task_registry
    from squid.utils.config import apply_overrides
    from squid.rl.training import make_env

    env_cfg, train_cfg = task_registry.get_cfgs(a.task)
    env_cfg.env.num_envs, env_cfg.sim.device = a.num_envs, a.device
    apply_overrides(env_cfg, a.overrides, "env")
    env, _, _ = make_env(a.task, env_cfg=env_cfg, train_cfg=train_cfg)
    actions = torch.zeros(a.num_envs, env.num_actions, device=env.device)
    acts = [torch.profiler.ProfilerActivity.CPU] + ([torch.profiler.ProfilerActivity.CUDA] if a.device.startswith("cuda") else [])
    with torch.inference_mode():
        for _ in range(10):
            env.step(actions)
        with torch.profiler.profile(activities=acts) as prof:
            for _ in range(a.steps):
                with torch.profiler.record_function("env.step"):
                    env.step(0.3 * torch.randn_like(actions))
            if a.device.startswith("cuda"):
                torch.cuda.synchronize()
    key = "cuda_time_total" if a.device.startswith("cuda") else "cpu_time_total"
    print(f"{a.task}, {a.num_envs} envs on {a.device}, {a.steps} steps")
    print(prof.key_averages().table(sort_by=key, row_limit=a.rows))


if __name__ == "__main__":
    main()
