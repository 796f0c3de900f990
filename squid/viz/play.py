"""Play a trained run: rebuild its env with play-time changes, load and export its policy, and log it to rerun.

The logic behind ``scripts/play.py``. The run is found, rebuilt and exported by ``squid.runs`` (experts and
DAgger students alike: a student's env gets the depth camera, its policy carries the GRU state, zeroed on
done); play-time changes (few envs, no observation noise, no pushes, no randomisation) are applied to the
run's own resolved config here, so the script stays thin and every task gets the same treatment.
"""

from __future__ import annotations

import os

import torch

from squid.runs.config import run_cfgs
from squid.runs.export import check_export, export_policy
from squid.runs.policy import load_actor
from squid.runs.run import Run, find_run_of


def apply_play_changes(env_cfg, num_envs: int = 4, device: str | None = None) -> None:
    """Make a run's env config fit for viewing: few envs, no noise, no pushes, no randomisation, given device."""
    env_cfg.env.num_envs = int(num_envs)
    env_cfg.noise.add_noise = False
    dr = env_cfg.domain_rand
    for key in dir(dr):  # every randomize_* / push_* switch, so subclasses' added ones are covered too
        if key.startswith(("randomize_", "push_")) and isinstance(getattr(dr, key), bool):
            setattr(dr, key, False)
    if device is not None:
        env_cfg.sim.device = device


def play_device(device: str | None = None) -> str:
    """Return the device to play on: the one asked for, else CUDA when torch sees it, else the CPU."""
    return device or ("cuda:0" if torch.cuda.is_available() else "cpu")


def make_play_env(run: Run, num_envs: int = 4, device: str | None = None, overrides: list[str] | None = None):
    """Return (env, env_cfg, train_cfg) rebuilt from the run's ``config.json`` with play-time changes."""
    from squid.envs import task_registry
    from squid.utils.config import apply_overrides

    env_cfg, train_cfg = run_cfgs(run.config, run.run_dir)
    apply_play_changes(env_cfg, num_envs, play_device(device))
    apply_overrides(env_cfg, [o[len("env."):] for o in overrides or [] if o.startswith("env.")], "env")
    return task_registry.get(run.task).env_class(env_cfg), env_cfg, train_cfg


def tap_reward_terms(env) -> dict[str, torch.Tensor]:
    """Return a dict that holds each reward term's value of the last step (scaled, per env), kept up to date.

    ``LeggedRobot`` only keeps per-episode sums, and resets zero them inside ``step``; wrapping this
    instance's ``compute_reward`` reads each term as the change of its sum, before any reset.
    """
    terms: dict[str, torch.Tensor] = {}
    original = env.compute_reward

    def compute_reward_and_keep_terms() -> None:
        before = {k: v.clone() for k, v in env.episode_sums.items()}
        original()
        terms.update({k: env.episode_sums[k] - before[k] for k in before})

    env.compute_reward = compute_reward_and_keep_terms
    return terms


def reward_terms_of(env) -> dict[str, torch.Tensor]:
    """Return the dict of this step's scaled reward terms: ``env.reward_terms`` if the env keeps one, else tapped."""
    terms = getattr(env, "reward_terms", None)
    return terms if isinstance(terms, dict) else tap_reward_terms(env)


def play(args) -> dict:
    """Play a run as the arguments say; return the paths written (``rrd``, ``jit``, ``onnx``) and errors."""
    from squid.viz.rerun_logger import RerunPlayLogger, open_recording

    run = find_run_of(args.task, args.load_run, args.checkpoint, getattr(args, "experiment_name", None))
    if run.kind not in ("ppo", "student"):
        raise ValueError(f"{run.run_dir}: play takes PPO and DAgger runs, not policy kind '{run.kind}'")
    env, _, _ = make_play_env(run, args.num_envs or 4, args.device, getattr(args, "overrides", None))
    policy = load_actor(run, env)  # the student's GRU state is zeroed on done (policy.reset)
    obs = env.get_observations()
    result = {"run": run.run_dir, "checkpoint": run.checkpoint, "task": run.task, "algorithm": run.algorithm,
              "rrd": None, "url": None}
    if not getattr(args, "no_export", False):
        result.update(export_policy(policy, run.run_dir))
        result["export_error"] = check_export(policy, result, obs)
    save = args.save
    if save is None and not (args.spawn or args.serve):
        stem = os.path.splitext(os.path.basename(run.checkpoint))[0]
        save = os.path.join(run.run_dir, f"play_{stem}.rrd")
    rec, info = open_recording(f"squid_play_{run.task}", save=save, spawn=args.spawn, serve=args.serve)
    result.update(info)
    logger = RerunPlayLogger(env, rec)
    logger.log_static()
    terms = reward_terms_of(env)
    with torch.inference_mode():
        for _ in range(int(args.steps)):
            obs, rew, dones, extras = env.step(policy(obs))
            policy.reset(dones)
            logger.log_step(obs, rew, dones, extras, terms)
    if info["url"] is None:
        logger.close()  # writes the .rrd footer / hands the data to the spawned viewer
    else:
        logger.flush()  # the served recording lives in this process until it exits
    result["steps"] = logger.step
    return result
