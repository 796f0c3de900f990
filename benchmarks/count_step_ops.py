"""Count the torch operations one env step launches (each is a GPU kernel launch); print the busiest ops.

    python benchmarks/count_step_ops.py --task go2_flat --num_envs 8
    python benchmarks/count_step_ops.py --task squid_circle --by_line   # top-level ops per file and source line
    python benchmarks/count_step_ops.py --task squid_circle --ppo_loop  # the PPO rollout's ops around env.step

The profiler count includes the ops that composite ops call inside themselves; ``--by_line`` counts the ops as
the dispatcher sees them (what a fused rewrite would remove) and names the squid source line that issued each.
"""

import argparse
import collections
import os
import sys
import traceback

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# metadata-only ops: no kernel is launched for them
VIEW_OPS = {"aten::slice", "aten::select", "aten::view", "aten::as_strided", "aten::unsqueeze", "aten::expand",
            "aten::alias", "aten::t", "aten::transpose", "aten::reshape", "aten::squeeze", "aten::empty",
            "aten::empty_strided", "aten::lift_fresh", "aten::detach", "aten::_unsafe_view", "aten::resolve_conj",
            "aten::resolve_neg", "aten::item", "aten::_local_scalar_dense", "aten::is_nonzero", "aten::result_type",
            "aten::unbind"}


def main() -> None:
    """Build a small CPU env, profile ``--steps`` steps, print compute ops per step and the top ops."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="go2_flat")
    p.add_argument("--num_envs", type=int, default=8)
    p.add_argument("--steps", type=int, default=10)
    p.add_argument("--by_line", action="store_true", help="count top-level ops per squid file and source line")
    p.add_argument("--ppo_loop", action="store_true",
                   help="count the top-level ops the PPO runner launches per rollout step around env.step")
    a = p.parse_args()
    from squid.envs import task_registry
    from squid.rl.training import make_env

    cfg, tc = task_registry.get_cfgs(a.task)
    cfg.env.num_envs, cfg.sim.device = a.num_envs, "cpu"
    if a.task.startswith("squid_"):
        cfg.tunnel.num_rows, cfg.tunnel.num_cols, cfg.tunnel.num_blocks = 2, 1, 2
    env, _, _ = make_env(a.task, env_cfg=cfg, train_cfg=tc)
    actions = torch.zeros(a.num_envs, env.num_actions)
    with torch.inference_mode():
        for _ in range(5):
            env.step(actions)
        if a.by_line:
            return print_by_line(env, actions, a.steps, a.task)
        if a.ppo_loop:
            return print_ppo_loop(env, tc, a.steps, a.task)
        with torch.profiler.profile() as prof:
            for _ in range(a.steps):
                env.step(actions)
    events = [e for e in prof.key_averages() if e.key.startswith("aten::") and e.key not in VIEW_OPS]
    print(f"{a.task}: {sum(e.count for e in events) / a.steps:.0f} compute aten ops per step (nested calls included)")
    for e in sorted(events, key=lambda e: -e.count)[:15]:
        print(f"  {e.key:<28} {e.count / a.steps:6.1f}")


class OpCount:
    """Count the compute ops dispatched inside ``with counter():`` (views and metadata ops excluded), keyed by
    ``key(op name)``: the op's name by default; ``--by_line`` charges each op to the squid line that issued it."""

    def __init__(self, key=lambda name: name):
        from torch.utils._python_dispatch import TorchDispatchMode

        views, ops = {k.removeprefix("aten::") for k in VIEW_OPS}, collections.Counter()

        class Count(TorchDispatchMode):
            def __torch_dispatch__(self, func, types, args=(), kwargs=None):
                name = func.__name__.split(".")[0]
                if name not in views:
                    ops[key(name)] += 1
                return func(*args, **(kwargs or {}))

        self.mode, self.ops = Count, ops

    def __call__(self):
        return self.mode()


def print_ppo_loop(env, train_cfg, steps: int, task: str) -> None:
    """Count what ``SquidOnPolicyRunner.learning_iteration`` launches per rollout step besides ``env.step``: the
    actor's and critic's forwards and the draw (``alg.act``), the NaN watch, rsl-rl's storage
    (``alg.process_env_step``) and the episode log, each on its own line."""
    from squid.rl.config import ppo_runner_dict
    from squid.rl.runner import SquidOnPolicyRunner

    runner = SquidOnPolicyRunner(env, ppo_runner_dict(train_cfg), log_dir=None, device="cpu")
    runner.logger.writer = object()  # a run with a log dir keeps episode figures; nothing is written here
    counts = {k: OpCount() for k in ("alg.act", "NaN watch", "alg.process_env_step", "episode log")}
    obs = env.get_observations()
    for _ in range(steps):
        with counts["alg.act"]():
            actions = runner.alg.act(obs)
        obs, rewards, dones, extras = env.step(actions)
        with counts["NaN watch"]():
            runner._nan_watch.add(obs, rewards, dones)
        with counts["alg.process_env_step"]():
            runner.alg.process_env_step(obs, rewards, dones, extras)
        with counts["episode log"]():
            runner.logger.process_env_step(rewards, dones, extras)
    total = sum(sum(c.ops.values()) for c in counts.values()) / steps
    print(f"{task}: {total:.0f} top-level compute ops per rollout step around env.step (PPO runner, CPU)")
    for name, c in counts.items():
        busiest = ", ".join(f"{op} {n / steps:.0f}" for op, n in c.ops.most_common(4))
        print(f"  {name:<22} {sum(c.ops.values()) / steps:6.1f}   ({busiest})")


def print_by_line(env, actions, steps: int, task: str) -> None:
    """Step under a dispatch mode that charges every compute op to the innermost squid frame that issued it."""

    def issuing_line(_name: str) -> str:
        frames = [f for f in traceback.extract_stack() if "/squid/" in f.filename]
        return f"{frames[-1].filename.split('/squid/')[-1]}:{frames[-1].lineno}" if frames else "?"

    counter = OpCount(issuing_line)
    lines = counter.ops
    with counter():
        for _ in range(steps):
            env.step(actions)
    files: collections.Counter = collections.Counter()
    for where, n in lines.items():
        files[where.split(":")[0]] += n
    print(f"{task}: {sum(lines.values()) / steps:.0f} top-level compute ops per step")
    for name, n in files.most_common(12):
        print(f"  {name:<40} {n / steps:6.1f}")
    print("busiest lines:")
    for where, n in lines.most_common(15):
        print(f"  {where:<40} {n / steps:6.1f}")


if __name__ == "__main__":
    main()
