"""Play a trained run: find it, rebuild its env with play-time changes, load and export its policy, and log it.

The logic behind ``scripts/play.py``. A run folder is what ``train`` wrote: ``config.json`` plus
``model_<it>.pt``. Play-time changes (few envs, no observation noise, no pushes, no randomisation) are applied
to the run's own resolved config here, so the script stays thin and every task gets the same treatment.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch

from squid.utils.config import update_class_from_dict
from squid.utils.helpers import find_checkpoint, find_run, load_run_config
from squid.utils.training import ppo_runner_dict

EXPORT_DIR = "exported"
EXPORT_ATOL = 1e-4  # [action units] largest |exported - PyTorch| accepted by check_exported_policy


@dataclass
class PlayRun:
    """A run chosen for play: its folder, checkpoint and saved configuration."""

    run_dir: str
    checkpoint: str
    task: str
    config: dict

    @property
    def algorithm(self) -> str:
        """Return the run's algorithm class name ("PPO" for experts, "DAgger" for students)."""
        return str(self.config.get("train_cfg", {}).get("algorithm", {}).get("class_name", "PPO"))


def find_play_run(task: str, load_run=None, checkpoint=None) -> PlayRun:
    """Return the run ``load_run`` (name, path, or None for the latest) of a task's experiment and its checkpoint."""
    from squid.envs import task_registry

    if load_run is not None and os.path.isdir(str(load_run)):
        run_dir = os.path.abspath(str(load_run))
    else:
        _, train_cfg = task_registry.get_cfgs(task)  # an unknown task raises, listing the registered ones
        run_dir = find_run(train_cfg.runner.experiment_name, -1 if load_run is None else load_run)
    config = load_run_config(run_dir)
    ckpt = find_checkpoint(run_dir, -1 if checkpoint is None else checkpoint)
    return PlayRun(run_dir=run_dir, checkpoint=ckpt, task=str(config.get("task", task)), config=config)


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


def make_play_env(run: PlayRun, num_envs: int = 4, device: str | None = None, overrides: list[str] | None = None):
    """Return (env, env_cfg, train_cfg) rebuilt from the run's ``config.json`` with play-time changes."""
    from squid.envs import task_registry
    from squid.utils.config import apply_overrides

    spec = task_registry.get(run.task)
    env_cfg, train_cfg = task_registry.get_cfgs(run.task)
    update_class_from_dict(env_cfg, run.config["env_cfg"])
    update_class_from_dict(train_cfg, run.config["train_cfg"])
    apply_play_changes(env_cfg, num_envs, play_device(device))
    apply_overrides(env_cfg, [o[len("env."):] for o in overrides or [] if o.startswith("env.")], "env")
    return spec.env_class(env_cfg), env_cfg, train_cfg


def load_play_policy(env, run: PlayRun, train_cfg):
    """Return (runner, policy) with the run's checkpoint loaded; the policy maps observations to actions."""
    if run.algorithm == "DAgger":
        # Hook for students: build the DAgger runner from run.config["train_cfg"] here once it exists, and
        # return its student (depth encoder + MLP) as the policy; export then needs its own wrapper.
        raise NotImplementedError(
            f"{run.run_dir} is a student (DAgger) run; play for students is not implemented yet "
            "(squid/utils/play.py: load_play_policy)")
    if run.algorithm != "PPO":
        raise ValueError(f"{run.run_dir}: unknown algorithm '{run.algorithm}' in config.json")
    from rsl_rl.runners import OnPolicyRunner

    from squid.utils.runner import SquidOnPolicyRunner

    cfg = ppo_runner_dict(train_cfg)
    runner = SquidOnPolicyRunner(env, cfg, log_dir=None, device=str(env.device))
    # OnPolicyRunner.load, not ours: play starts fresh envs instead of restoring a training curriculum state
    OnPolicyRunner.load(runner, run.checkpoint, map_location=str(env.device))
    return runner, runner.get_inference_policy(device=str(env.device))


def policy_input(policy, obs) -> torch.Tensor:
    """Return the flat observation tensor the exported policies take (the actor's groups, concatenated)."""
    return torch.cat([obs[g] for g in policy.obs_groups], dim=-1)


def export_policy(runner, run_dir: str) -> dict[str, str]:
    """Export the policy as TorchScript and ONNX into ``<run>/exported/``; return their paths."""
    out = os.path.join(run_dir, EXPORT_DIR)
    runner.export_policy_to_jit(out, filename="policy.pt")
    runner.export_policy_to_onnx(out, filename="policy.onnx")
    return {"jit": os.path.join(out, "policy.pt"), "onnx": os.path.join(out, "policy.onnx")}


def check_exported_policy(policy, paths: dict[str, str], obs, atol: float = EXPORT_ATOL) -> dict[str, float]:
    """Run the exported files on ``obs`` and return max |exported - PyTorch| per format; raise beyond ``atol``."""
    import numpy as np
    import onnx
    from onnx.reference import ReferenceEvaluator

    with torch.inference_mode():
        expected = policy(obs).detach().cpu().numpy()
        x = policy_input(policy, obs).detach().cpu()
    jit = torch.jit.load(paths["jit"], map_location="cpu")
    with torch.inference_mode():
        got_jit = jit(x).numpy()
    session = ReferenceEvaluator(onnx.load(paths["onnx"]))  # onnxruntime is not a dependency
    # one row at a time: the export traces a batch of 1, which may be a fixed dimension of the graph
    got_onnx = np.concatenate([session.run(None, {"obs": x[i:i + 1].numpy()})[0] for i in range(x.shape[0])])
    errors = {"jit": float(np.abs(got_jit - expected).max()), "onnx": float(np.abs(got_onnx - expected).max())}
    bad = {k: v for k, v in errors.items() if not v <= atol}
    if bad:
        raise RuntimeError(f"exported policy differs from the PyTorch policy by {bad} (atol {atol}): {paths}")
    return errors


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


def play(args) -> dict:
    """Play a run as the arguments say; return the paths written (``rrd``, ``jit``, ``onnx``) and errors."""
    from squid.viz.rerun_logger import RerunPlayLogger, open_recording

    run = find_play_run(args.task, args.load_run, args.checkpoint)
    env, _, train_cfg = make_play_env(run, args.num_envs or 4, args.device, getattr(args, "overrides", None))
    runner, policy = load_play_policy(env, run, train_cfg)
    obs = env.get_observations()
    result = {"run": run.run_dir, "checkpoint": run.checkpoint, "rrd": None, "url": None}
    if not getattr(args, "no_export", False):
        result.update(export_policy(runner, run.run_dir))
        result["export_error"] = check_exported_policy(policy, result, obs)
    save = args.save
    if save is None and not (args.spawn or args.serve):
        stem = os.path.splitext(os.path.basename(run.checkpoint))[0]
        save = os.path.join(run.run_dir, f"play_{stem}.rrd")
    rec, info = open_recording(f"squid_play_{run.task}", save=save, spawn=args.spawn, serve=args.serve)
    result.update(info)
    logger = RerunPlayLogger(env, rec)
    logger.log_static()
    terms = tap_reward_terms(env)
    with torch.inference_mode():
        for _ in range(int(args.steps)):
            obs, rew, dones, extras = env.step(policy(obs))
            logger.log_step(obs, rew, dones, extras, terms)
    if info["url"] is None:
        logger.close()  # writes the .rrd footer / hands the data to the spawned viewer
    else:
        logger.flush()  # the served recording lives in this process until it exits
    result["steps"] = logger.step
    return result
