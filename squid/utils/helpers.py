"""Command-line arguments of the scripts (legged_gym flags and config overrides) and torchrun's ranks.

Run folders, ``config.json`` and checkpoint lookup live in ``squid.runs``."""

from __future__ import annotations

import argparse
import os
import time

from squid.utils.config import apply_overrides


def get_args(description: str, extra: list[tuple] | None = None, argv: list[str] | None = None) -> argparse.Namespace:
    """Parse legged_gym's flags plus config overrides (``env.env.num_envs=16``, ``train.runner.save_interval=10``)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--task", default="go2_flat", help="registered task name")
    p.add_argument("--num_envs", type=int, default=None, help="number of parallel envs (worlds)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--max_iterations", type=int, default=None)
    p.add_argument("--max_time", type=float, default=None,
                   help="[s] stop after the iteration that passes this wall time, counted from the command's start "
                        "(the env build included), saving a resumable checkpoint")
    p.add_argument("--resume", action="store_true", help="resume from --load_run/--checkpoint")
    p.add_argument("--load_run", default=None, help="run folder name under the experiment (default: latest)")
    p.add_argument("--checkpoint", type=int, default=None, help="iteration of model_<it>.pt (default: latest)")
    p.add_argument("--experiment_name", default=None)
    p.add_argument("--run_name", default=None)
    p.add_argument("--headless", action="store_true", help="accepted for legged_gym compatibility (always headless)")
    p.add_argument("--device", default=None, help="'cpu' or 'cuda:0' (env, sim and learner)")
    p.add_argument("--distributed", action="store_true",
                   help="one process per GPU under torchrun: device cuda:<LOCAL_RANK>, seed + rank, rank-0 logging")
    for args, kwargs in extra or []:
        p.add_argument(*args, **kwargs)
    p.add_argument("overrides", nargs="*", help="config overrides: env.<path>=value or train.<path>=value")
    # intermixed: overrides may stand before and after flags (plain parse_args took only the first run of them
    # and refused the rest as "unrecognized arguments", e.g. tools/device/distill_eval.sh's DISTILL_FLAGS after
    # --resume --load_run)
    args = p.parse_intermixed_args(argv)
    # --max_time counts from here, not from the first iteration: on a lease the env build (minutes on a cold
    # machine) came on top of the budget and a call's hard limit killed the run before its last checkpoint
    # (2026-12-24: 173 s of build, both distillations interrupted 15-24 iterations past their last save)
    args.started = time.time()
    return args


def distributed_rank() -> tuple[int, int, int]:
    """Return (global rank, local rank, world size) from torchrun's environment (0, 0, 1 when absent)."""
    return int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0")), int(os.getenv("WORLD_SIZE", "1"))


def finish_distributed() -> None:
    """Wait for every rank, then tear the process group down before the interpreter exits.

    A gloo group left to the interpreter's shutdown let a rank abort ("terminate called without an active
    exception": its worker threads were destroyed while still joinable) when one rank left before the other
    (issue 20). No-op when torch.distributed is not initialised.
    """
    import torch.distributed as dist

    if dist.is_available() and dist.is_initialized():
        dist.barrier()
        dist.destroy_process_group()


def apply_args(env_cfg, train_cfg, args: argparse.Namespace) -> None:
    """Write CLI flags and ``env.``/``train.`` overrides into the config instances (before anything is built)."""
    if getattr(args, "distributed", False):
        rank, local_rank, _ = distributed_rank()
        if args.device is None or str(args.device).startswith("cuda"):
            args.device = f"cuda:{local_rank}"  # one GPU per process, as rsl-rl's runner expects
        base_seed = args.seed if args.seed is not None else env_cfg.seed
        args.seed = int(base_seed) + rank  # decorrelate the ranks' envs and exploration
    if args.num_envs is not None:
        env_cfg.env.num_envs = args.num_envs
    if args.seed is not None:
        env_cfg.seed = train_cfg.seed = args.seed
    if args.device is not None:
        env_cfg.sim.device = args.device
    r = train_cfg.runner
    for name in ("max_iterations", "experiment_name", "run_name", "load_run", "checkpoint"):
        if getattr(args, name) is not None:
            setattr(r, name, getattr(args, name))
    if args.resume:
        r.resume = True
    env_over = [o[len("env."):] for o in args.overrides if o.startswith("env.")]
    train_over = [o[len("train."):] for o in args.overrides if o.startswith("train.")]
    bad = [o for o in args.overrides if not o.startswith(("env.", "train."))]
    if bad:
        raise ValueError(f"overrides must start with 'env.' or 'train.': {bad}")
    apply_overrides(env_cfg, env_over, "env")
    apply_overrides(train_cfg, train_over, "train")
    check_counts(env_cfg, train_cfg)


# counts that must be at least 1, checked after the CLI is applied (0 or -3 envs failed 25 s later inside Newton,
# save_interval=0 after a full iteration inside rsl-rl)
COUNT_FIELDS = {"env": ["env.num_envs", "tunnel.num_rows", "tunnel.num_cols", "tunnel.num_blocks"],
                "train": ["runner.max_iterations", "runner.save_interval", "runner.num_steps_per_env"]}


def check_counts(env_cfg, train_cfg) -> None:
    """Raise ``ValueError`` naming the first count field (``COUNT_FIELDS``) that is not an integer >= 1."""
    for root, cfg in (("env", env_cfg), ("train", train_cfg)):
        for path in COUNT_FIELDS[root]:
            node = cfg
            for key in path.split("."):
                node = getattr(node, key, None)
            if node is None:
                continue  # the task has no such section (e.g. no tunnel on go2_flat)
            if isinstance(node, bool) or not isinstance(node, int) or node < 1:
                flag = {"env.num_envs": " (--num_envs)", "runner.max_iterations": " (--max_iterations)"}.get(path, "")
                raise ValueError(f"{root}.{path}{flag} must be an integer >= 1, got {node!r}")


def cli_summary(args: argparse.Namespace) -> str:
    """Return the flags and overrides given on the command line that change configs, as one line."""
    flags = [f"--{k} {getattr(args, k)}" for k in ("num_envs", "seed", "device", "max_iterations")
             if getattr(args, k, None) is not None]
    return ", ".join(flags + list(args.overrides))
