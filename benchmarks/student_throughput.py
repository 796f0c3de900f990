"""Measure the student's env (depth images, augmentation every step) and the DAgger runner end to end; print a table.

Issue 14's student rows: env-steps/s of ``squid_mixed`` with the depth camera on (the env alone, the student's
actions), then DAgger iterations (collection with the beta-mixed student and all four teachers, the update) as
env-steps/s, and the GPU memory the process holds, one row per env count:

    python benchmarks/student_throughput.py --num_envs 1024 4096 --device cuda:0 \
        --teachers logs/squid_triangle logs/squid_circle logs/squid_half_circle logs/squid_gap

Teachers default to the newest committed run of each expert. Each row builds its own env; for memory figures
that do not carry over from an earlier row, run one env count per process (tools/device/scale_bench.sh does).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.env_throughput import (  # noqa: E402
    gpu_memory_gib, memory_cell, seconds_cell, time_env_steps, time_iterations)

DEFAULT_TEACHERS = ["logs/squid_triangle", "logs/squid_circle", "logs/squid_half_circle", "logs/squid_gap"]


def bench(num_envs: int, device: str, steps: int, iterations: int, teachers: list[str], overrides=()) -> dict:
    """Return the student env's and the DAgger runner's throughput for one env count."""
    from legged_gym_style_configs.squid.student_config import SquidStudentCfg
    from squid.distill.runner import DAggerRunner
    from squid.distill.teacher_runs import resolve_teachers
    from squid.envs import task_registry
    from squid.runs.config import enable_student_inputs
    from squid.utils.config import apply_overrides

    env_cfg, _ = task_registry.get_cfgs("squid_mixed")
    enable_student_inputs(env_cfg)
    env_cfg.env.num_envs = num_envs
    env_cfg.sim.device = device
    apply_overrides(env_cfg, list(overrides), "env")
    cfg = SquidStudentCfg()
    t0 = time.perf_counter()
    env = task_registry.get("squid_mixed").env_class(env_cfg)
    build_s = time.perf_counter() - t0
    step_s = time_env_steps(env, steps)
    specs = resolve_teachers(teachers, list(cfg.runner.tunnel_classes), verbose=False)
    runner = DAggerRunner(env, cfg, specs, log_dir=None, device=str(env.device))
    it_s, update_s = time_iterations(runner, iterations, runner.alg)
    n_steps = int(cfg.runner.num_steps_per_env)
    return {"num_envs": num_envs, "env_steps_per_s": num_envs / step_s, "dagger_iteration_s": it_s, "dagger_update_s": update_s,
            "dagger_env_steps_per_s": num_envs * n_steps / it_s, "build_s": build_s,
            "memory_gib": gpu_memory_gib(env.device)}


def main() -> None:
    """Parse arguments, run each env count, print a markdown table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num_envs", type=int, nargs="+", default=[16])
    p.add_argument("--device", default="cuda:0" if torch.cuda.is_available() else "cpu")
    p.add_argument("--steps", type=int, default=50, help="timed env steps")
    p.add_argument("--iterations", type=int, default=3, help="timed DAgger iterations")
    p.add_argument("--teachers", nargs="+", default=DEFAULT_TEACHERS, help="expert runs or experiment folders")
    p.add_argument("overrides", nargs="*", help="env config overrides, e.g. depth.augment=False")
    a = p.parse_args()
    card = torch.cuda.get_device_name(0) if a.device.startswith("cuda") else f"CPU ({os.cpu_count()} cores)"
    print(f"\nstudent env (squid_mixed + depth{' ' + ' '.join(a.overrides) if a.overrides else ''}) and DAgger on "
          f"{card}, torch {torch.__version__}\n\n"
          "| envs | env-steps/s | DAgger iteration [s] | of it the update [s] | DAgger env-steps/s (collect+update) "
          "| GPU memory [GiB] | build [s] |\n|---:|---:|---:|---:|---:|---:|---:|", flush=True)
    for n in a.num_envs:  # each row as soon as it is measured: a cut-off run keeps its rows
        r = bench(n, a.device, a.steps, a.iterations, a.teachers, a.overrides)
        print(f"| {n} | {r['env_steps_per_s']:,.0f} | {r['dagger_iteration_s']:.3f} | {seconds_cell(r['dagger_update_s'])} | "
              f"{r['dagger_env_steps_per_s']:,.0f} | {memory_cell(r['memory_gib'])} | {r['build_s']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
