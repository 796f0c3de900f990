"""Build a task's env and PPO runner from CLI arguments, and train: the logic behind ``scripts/train.py``."""

from __future__ import annotations

import os

from squid.rl.config import ppo_runner_dict
from squid.runs.config import restore_run_config, save_run_config
from squid.runs.folders import find_checkpoint, find_run, new_run_dir, removed_if_no_checkpoint
from squid.utils.helpers import apply_args, cli_summary, distributed_rank, finish_distributed


def make_env(task: str, args=None, env_cfg=None, train_cfg=None):
    """Return (env, env_cfg, train_cfg) for a registered task, with CLI arguments applied."""
    from squid.envs import task_registry

    spec = task_registry.get(task)
    if env_cfg is None or train_cfg is None:
        env_cfg, train_cfg = task_registry.get_cfgs(task)
    if args is not None:
        apply_args(env_cfg, train_cfg, args)
    env = spec.env_class(env_cfg)
    return env, env_cfg, train_cfg


def train(args) -> str:
    """Train a task with PPO as the arguments say; return the run folder."""
    from squid.envs import task_registry
    from squid.rl.runner import SquidOnPolicyRunner

    if args.task.startswith("squid_experts"):  # every expert in one process, one run folder per class
        from squid.rl.multi_expert import train_experts

        return ", ".join(train_experts(args))
    env_cfg, train_cfg = task_registry.get_cfgs(args.task)
    apply_args(env_cfg, train_cfg, args)
    r = train_cfg.runner
    resume_path = None
    if r.resume:
        # legged_gym semantics: load from an earlier run (default: the latest), write into a new run folder;
        # looked up before the env is built so that a missing run fails in seconds
        resume_run = find_run(r.experiment_name, r.load_run)
        resume_path = find_checkpoint(resume_run, r.checkpoint)
        env_cfg, train_cfg = task_registry.get_cfgs(args.task)  # the resumed run's configs, the CLI on top
        restore_run_config(env_cfg, train_cfg, resume_run, args.task)
        apply_args(env_cfg, train_cfg, args)
        r = train_cfg.runner  # the restored run's runner section (run name, iterations) from here on
        r.resumed_from = resume_path
        if distributed_rank()[0] == 0:
            print(f"[train] resuming with the configs of {resume_run}; on top: {cli_summary(args) or 'nothing'}")
    env, env_cfg, train_cfg = make_env(args.task, env_cfg=env_cfg, train_cfg=train_cfg)
    rank = distributed_rank()[0] if getattr(args, "distributed", False) else 0
    run_dir = None
    if rank == 0:  # only rank 0 writes the run folder, config, checkpoints and logs
        run_dir = new_run_dir(r.experiment_name, r.run_name)
        save_run_config(run_dir, args.task, env_cfg, train_cfg)
    with removed_if_no_checkpoint(run_dir):
        runner = SquidOnPolicyRunner(env, ppo_runner_dict(train_cfg), log_dir=run_dir, device=str(env.device))
        if resume_path is not None:
            runner.load(resume_path)
            how = "exactly: envs and generators as saved" if runner.resumed_exactly else "envs start fresh"
            print(f"[train] resumed from {resume_path} at iteration {runner.current_learning_iteration} ({how})")
        if rank == 0:
            print(f"[train] task {args.task}: {env.num_envs} envs on {env.device}, logging to {run_dir}")
        # a time budget (--max_time) ends learn early with that iteration's checkpoint: resume with --resume.
        # Episode lengths are spread at random at the start (exploration), not when the envs continue exactly
        runner.learn(int(r.max_iterations), init_at_random_ep_len=not runner.resumed_exactly,
                     max_time=getattr(args, "max_time", None), started=getattr(args, "started", None))
    finish_distributed()
    return os.path.abspath(run_dir) if run_dir else ""
