"""All four experts in one process against four processes side by side: PPO env-steps/s end to end on one card.

Issue 14 asks for ``train.py --task=squid_experts`` (one env whose columns hold the four classes, one PPO learner
per class) measured against four ``train.py --task=squid_<class>`` processes on the same card. Both rows here
build the same envs and learners the trainings do (no run folders written), warm up, and time whole PPO
iterations (collection plus every learner's update):

- ``one``: ``squid_experts`` with ``--num_envs`` envs in all (``--num_envs / 4`` per class);
- ``four``: four worker processes, one per class with ``--num_envs / 4`` envs each; every worker builds and warms
  up, then all start timing at once (a file barrier), so that the timed windows overlap; the row sums their rates.

    python benchmarks/experts_throughput.py --num_envs 16384 --iterations 5 --device cuda:0 [--rows one four]
    python benchmarks/experts_throughput.py --num_envs 64 --iterations 1 --device cpu [train.runner.update_graph=True]

The table gives, per row, the process count, envs, seconds per iteration (the slowest worker's for ``four``), the
summed env-steps/s and the window in which the timed iterations ran.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.env_throughput import gpu_memory_gib, memory_cell, split_overrides, sync, task_cfgs  # noqa: E402

CLASSES = ("circle", "triangle", "half_circle", "gap")


def build_one(num_envs: int, device: str, overrides: list[str]):
    """Return the MultiExpertRunner of ``squid_experts`` (no run folders) and its steps per iteration."""
    from squid.envs import task_registry
    from squid.envs.squid.tunnel_robot import TunnelRobot
    from squid.rl.config import ppo_runner_dict
    from squid.rl.multi_expert import MultiExpertRunner, class_configs
    from squid.utils.config import apply_overrides

    env_cfg, _ = task_cfgs("squid_experts", num_envs, device, overrides)
    classes = list(env_cfg.tunnel.tunnel_classes)
    runner_cfgs = {}
    for c in classes:  # each class's own PPO config, as train_experts gives it
        _, t_cfg = task_registry.get_cfgs(f"squid_{c}")
        apply_overrides(t_cfg, split_overrides(overrides)[1], "train")
        runner_cfgs[c] = ppo_runner_dict(t_cfg)
    env = TunnelRobot(env_cfg)
    runner = MultiExpertRunner(env, classes, runner_cfgs, {c: class_configs(env_cfg, c) for c in classes}, {},
                               device=str(env.device))
    return runner, env.num_envs * runner.num_steps


def build_single(task: str, num_envs: int, device: str, overrides: list[str]):
    """Return one class's SquidOnPolicyRunner (no run folder) and its steps per iteration."""
    from squid.rl.config import ppo_runner_dict
    from squid.rl.runner import SquidOnPolicyRunner
    from squid.rl.training import make_env

    env_cfg, train_cfg = task_cfgs(task, num_envs, device, overrides)
    env, _, _ = make_env(task, env_cfg=env_cfg, train_cfg=train_cfg)
    runner = SquidOnPolicyRunner(env, ppo_runner_dict(train_cfg), log_dir=None, device=str(env.device))
    return runner, env.num_envs * int(train_cfg.runner.num_steps_per_env)


def timed(runner, iterations: int, barrier: str | None = None) -> dict:
    """Warm up one iteration, wait at ``barrier`` (a folder: write ready.<pid>, wait for go), time ``iterations``."""
    runner.learn(1)  # warm-up: graph captures, allocator, cuDNN
    sync(runner.env.device)
    if barrier:
        open(os.path.join(barrier, f"ready.{os.getpid()}"), "w").close()
        while not os.path.exists(os.path.join(barrier, "go")):
            time.sleep(0.01)
    t0 = time.time()
    runner.learn(iterations)
    sync(runner.env.device)
    return {"start": t0, "end": time.time(), "iterations": iterations}


def row_one(a) -> dict:
    t0 = time.perf_counter()
    runner, steps = build_one(a.num_envs, a.device, a.overrides)
    build = time.perf_counter() - t0
    r = timed(runner, a.iterations)
    s = (r["end"] - r["start"]) / a.iterations
    return {"row": "one process (squid_experts)", "processes": 1, "envs": a.num_envs, "iteration_s": s,
            "env_steps_per_s": steps / s, "window_s": r["end"] - r["start"], "build_s": build,
            "memory": gpu_memory_gib(runner.env.device)}


def row_four(a) -> dict:
    """Launch one worker per class, release them together, sum their rates over the overlapping window."""
    with tempfile.TemporaryDirectory() as barrier:
        procs = [subprocess.Popen([sys.executable, os.path.abspath(__file__), "--worker", f"squid_{c}",
                                   "--num_envs", str(a.num_envs // len(CLASSES)), "--iterations", str(a.iterations),
                                   "--device", a.device, "--barrier", barrier, *a.overrides],
                                  stdout=subprocess.PIPE, text=True) for c in CLASSES]
        t0 = time.perf_counter()
        while sum(f.startswith("ready.") for f in os.listdir(barrier)) < len(procs):
            if any(p.poll() not in (None, 0) for p in procs):
                raise RuntimeError("a worker of the four-process row failed (its traceback is above)")
            time.sleep(0.05)
        build = time.perf_counter() - t0
        open(os.path.join(barrier, "go"), "w").close()
        results = []
        for p in procs:
            out, _ = p.communicate()
            if p.returncode:
                raise RuntimeError(f"a worker of the four-process row exited with {p.returncode}")
            results.append(json.loads(out.strip().splitlines()[-1]))
    start, end = min(r["start"] for r in results), max(r["end"] for r in results)
    rate = sum(r["steps"] * r["iterations"] / (r["end"] - r["start"]) for r in results)
    return {"row": "four processes (squid_<class>)", "processes": 4, "envs": a.num_envs,
            "iteration_s": max((r["end"] - r["start"]) / r["iterations"] for r in results),
            "env_steps_per_s": rate, "window_s": end - start, "build_s": build,
            # the driver's reading is the card's, all four workers together: the largest of the four, not a sum
            "memory": max(r["memory"] or 0.0 for r in results) if a.device.startswith("cuda") else None}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num_envs", type=int, default=16384, help="envs in all (a quarter per class)")
    p.add_argument("--iterations", type=int, default=5, help="timed PPO iterations per row")
    p.add_argument("--device", default="cuda:0" if torch.cuda.is_available() else "cpu")
    p.add_argument("--rows", nargs="+", default=["one", "four"], choices=["one", "four"])
    p.add_argument("--worker", default=None, help=argparse.SUPPRESS)  # a four-process row's worker: its task
    p.add_argument("--barrier", default=None, help=argparse.SUPPRESS)
    p.add_argument("overrides", nargs="*", help="config overrides: env ones bare, train ones with 'train.'")
    a = p.parse_args()
    if a.num_envs % len(CLASSES):
        raise SystemExit(f"--num_envs {a.num_envs} must be a multiple of the {len(CLASSES)} tunnel classes")
    if a.worker:
        runner, steps = build_single(a.worker, a.num_envs, a.device, a.overrides)
        r = timed(runner, a.iterations, a.barrier)
        print(json.dumps({**r, "steps": steps, "memory": gpu_memory_gib(runner.env.device)}), flush=True)
        return
    card = torch.cuda.get_device_name(0) if a.device.startswith("cuda") else f"CPU ({os.cpu_count()} cores)"
    print(f"\nall four experts, {a.num_envs} envs in all, on {card}, torch {torch.__version__}"
          + (f", overrides {' '.join(a.overrides)}" if a.overrides else "")
          + "\n\n| row | processes | envs | PPO iteration [s] | PPO env-steps/s (collect + every update) | timed window [s] "
          "| GPU memory [GiB] | build [s] |\n|---|---:|---:|---:|---:|---:|---:|---:|", flush=True)
    for name in a.rows:  # each row as soon as it is measured
        r = row_one(a) if name == "one" else row_four(a)
        print(f"| {r['row']} | {r['processes']} | {r['envs']} | {r['iteration_s']:.3f} | {r['env_steps_per_s']:,.0f} | "
              f"{r['window_s']:.1f} | {memory_cell(r['memory'])} | {r['build_s']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
