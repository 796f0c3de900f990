"""Build a task's env and PPO runner from CLI arguments, and train: the logic behind ``scripts/train.py``."""

from __future__ import annotations

import os

from squid.utils.config import class_to_dict
from squid.utils.helpers import (apply_args, cli_summary, distributed_rank, find_checkpoint, find_run, finish_distributed,
                                 new_run_dir, removed_if_no_checkpoint, restore_run_config,
                                 save_run_config)


def ppo_runner_dict(train_cfg) -> dict:
    """Map a ``LeggedRobotCfgPPO`` instance onto rsl-rl 5.5.1's OnPolicyRunner dict."""
    p, r = train_cfg.policy, train_cfg.runner
    distribution = {"class_name": "GaussianDistribution", "init_std": p.init_noise_std, "std_type": "scalar"}
    return {
        "num_steps_per_env": int(r.num_steps_per_env),
        "save_interval": int(r.save_interval),
        "obs_groups": {k: list(v) for k, v in r.obs_groups.items()},
        "run_name": r.run_name,
        "logger": r.logger,
        "algorithm": {"class_name": "PPO", **class_to_dict(train_cfg.algorithm)},
        "actor": {"class_name": "MLPModel", "hidden_dims": list(p.actor_hidden_dims), "activation": p.activation,
                  "obs_normalization": bool(p.obs_normalization), "distribution_cfg": distribution},
        "critic": {"class_name": "MLPModel", "hidden_dims": list(p.critic_hidden_dims), "activation": p.activation,
                   "obs_normalization": bool(p.obs_normalization)},
    }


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
    from squid.utils.runner import SquidOnPolicyRunner, TimeBudgetReached

    from squid.envs import task_registry

    if args.task == "squid_experts":  # every expert in one process, one run folder per class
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
            print(f"[train] resumed from {resume_path} at iteration {runner.current_learning_iteration}")
        if rank == 0:
            print(f"[train] task {args.task}: {env.num_envs} envs on {env.device}, logging to {run_dir}")
        runner.set_time_budget(getattr(args, "max_time", None))
        try:
            runner.learn(num_learning_iterations=int(r.max_iterations), init_at_random_ep_len=True)
        except TimeBudgetReached:
            pass  # the checkpoint of the last iteration is saved; resume with --resume
    finish_distributed()
    return os.path.abspath(run_dir) if run_dir else ""
