"""Measure env-steps/s (physics + observations + rewards + resets) and PPO iteration time; print a table.

    python benchmarks/env_throughput.py --task go2_flat --num_envs 1024 4096 --device cuda:0
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sync(device: torch.device) -> None:
    """Wait for queued GPU work so that wall-clock timings are honest."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def gpu_memory_gib(device: torch.device) -> float | None:
    """Return the GPU memory in use on ``device`` [GiB] (None on the CPU).

    Read from the driver (total - free), not torch's allocator: Warp's arrays and Newton's model live outside
    torch's caching allocator. It counts every process on the card, so measure one run per call alone on it.
    """
    if device.type != "cuda":
        return None
    free, total = torch.cuda.mem_get_info(device)
    return (total - free) / 2**30


def memory_cell(gib: float | None) -> str:
    """Return a table cell for ``gpu_memory_gib``'s value ("-" on the CPU)."""
    return "-" if gib is None else f"{gib:.1f}"


def time_env_steps(env, steps: int) -> float:
    """Return the seconds per ``env.step`` over ``steps`` random-action steps, after 10 warm-up steps."""
    actions = torch.zeros(env.num_envs, env.num_actions, device=env.device)
    with torch.inference_mode():
        for _ in range(10):  # warm-up: graph replays, allocator
            env.step(actions)
        sync(env.device)
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(0.3 * torch.randn_like(actions))
        sync(env.device)
    return (time.perf_counter() - t0) / steps


def time_iterations(runner, iterations: int, updater=None) -> tuple[float, float | None]:
    """Return (seconds per ``runner.learn`` iteration, seconds per update of ``updater``) over ``iterations``,
    after one warm-up iteration.

    ``updater`` is the object whose ``update()`` the runner calls (PPO's ``fast_update`` or ``alg``, DAgger's
    ``alg``); its update is timed between two synchronisations, which the runners' own reads around the update
    (the rollout's NaN check, the weights' finiteness check) already imply, so the iteration time is the same.
    """
    runner.learn(1)  # warm-up: graph capture, the first buffer fill, cuDNN's algorithm search
    sync(runner.env.device)
    spent = []
    if updater is not None:
        inner = updater.update

        def timed(*args, **kwargs):
            sync(runner.env.device)
            t = time.perf_counter()
            out = inner(*args, **kwargs)
            sync(runner.env.device)
            spent.append(time.perf_counter() - t)
            return out

        updater.update = timed
    try:
        t0 = time.perf_counter()
        runner.learn(iterations)
        sync(runner.env.device)
        total = time.perf_counter() - t0
    finally:
        if updater is not None:
            del updater.update  # the instance attribute: the method shows through again
    return total / iterations, (sum(spent) / len(spent) if spent else None)


def seconds_cell(s: float | None) -> str:
    """Return a table cell for a time in seconds ("-" when not measured)."""
    return "-" if s is None else f"{s:.3f}"


def split_overrides(overrides) -> tuple[list[str], list[str]]:
    """Return (env overrides, train overrides without their ``train.`` prefix) of a benchmark's command line."""
    return ([o for o in overrides if not o.startswith("train.")],
            [o[len("train."):] for o in overrides if o.startswith("train.")])


def task_cfgs(task: str, num_envs: int, device: str, overrides=()):
    """Return the task's (env, train) configs for ``num_envs`` envs on ``device``, the overrides applied."""
    from squid.envs import task_registry
    from squid.utils.config import apply_overrides

    env_cfg, train_cfg = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = num_envs
    env_cfg.sim.device = device
    env_over, train_over = split_overrides(overrides)
    apply_overrides(env_cfg, env_over, "env")
    apply_overrides(train_cfg, train_over, "train")
    return env_cfg, train_cfg


def bench(task: str, num_envs: int, device: str, steps: int, ppo_iterations: int, overrides=()) -> dict:
    """Return throughput figures for one task and env count."""
    from squid.rl.config import ppo_runner_dict
    from squid.rl.runner import SquidOnPolicyRunner
    from squid.rl.training import make_env

    env_cfg, train_cfg = task_cfgs(task, num_envs, device, overrides)
    t0 = time.perf_counter()
    env, _, _ = make_env(task, env_cfg=env_cfg, train_cfg=train_cfg)
    build_s = time.perf_counter() - t0
    step_s = time_env_steps(env, steps)
    runner = SquidOnPolicyRunner(env, ppo_runner_dict(train_cfg), log_dir=None, device=str(env.device))
    it_s, update_s = time_iterations(runner, ppo_iterations, runner.fast_update or runner.alg)
    n_steps = train_cfg.runner.num_steps_per_env
    return {
        "task": task + (" " + " ".join(overrides) if overrides else ""), "num_envs": num_envs, "device": device, "build_s": build_s,
        "env_steps_per_s": num_envs / step_s, "physics_steps_per_s": num_envs * env.cfg.control.decimation / step_s,
        "ppo_iteration_s": it_s, "ppo_update_s": update_s, "ppo_env_steps_per_s": num_envs * n_steps / it_s,
        "broad_phase": env.scene.broad_phase, "memory_gib": gpu_memory_gib(env.device),
    }


def main() -> None:
    """Parse arguments, run each configuration, print a markdown table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="go2_flat")
    p.add_argument("--num_envs", type=int, nargs="+", default=[16])
    p.add_argument("--device", default="cuda:0" if torch.cuda.is_available() else "cpu")
    p.add_argument("--steps", type=int, default=200, help="timed env steps")
    p.add_argument("--ppo_iterations", type=int, default=3, help="timed PPO iterations")
    p.add_argument("overrides", nargs="*", help="config overrides: env ones as depth.enable=True tunnel.collision=mesh, "
                   "train ones with their prefix, e.g. train.runner.update_graph=False")
    a = p.parse_args()
    card = torch.cuda.get_device_name(0) if a.device.startswith("cuda") else f"CPU ({os.cpu_count()} cores)"
    label = a.task + (" " + " ".join(a.overrides) if a.overrides else "")
    header = (f"\n{label} on {card}, torch {torch.__version__}, broad phase {{broad_phase}}\n\n"
              "| envs | env-steps/s | physics steps/s | PPO iteration [s] | of it the update [s] "
              "| PPO env-steps/s (collect+learn) | GPU memory [GiB] | build [s] |\n|---:|---:|---:|---:|---:|---:|---:|---:|")
    for i, n in enumerate(a.num_envs):  # each row as soon as it is measured: a cut-off run keeps its rows
        r = bench(a.task, n, a.device, a.steps, a.ppo_iterations, a.overrides)
        if i == 0:
            print(header.format(broad_phase=r["broad_phase"]), flush=True)
        print(f"| {r['num_envs']} | {r['env_steps_per_s']:,.0f} | {r['physics_steps_per_s']:,.0f} | "
              f"{r['ppo_iteration_s']:.3f} | {seconds_cell(r['ppo_update_s'])} | {r['ppo_env_steps_per_s']:,.0f} | {memory_cell(r['memory_gib'])} | "
              f"{r['build_s']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
