"""A run's ``config.json``: written at the start of training, read to resume, play, evaluate or distil from it.

``config.json`` holds the task name and the fully resolved env and train configs (``class_to_dict``). The train
config says which algorithm made the run (``train_cfg.algorithm.class_name``: PPO experts save none, DAgger
students save "DAgger") and so which policy the checkpoint holds.
"""

from __future__ import annotations

import json
import os

from squid.utils.config import class_to_dict, update_class_from_dict

ALGORITHM_KINDS = {"PPO": "ppo", "DAgger": "student"}  # train_cfg.algorithm.class_name -> policy kind
# runner fields that describe this invocation, not the resumed run: never taken from the saved config
RESUME_KEEP = ("resume", "load_run", "checkpoint", "resumed_from", "max_iterations")


def save_run_config(run_dir: str, task: str, env_cfg, train_cfg) -> str:
    """Write the fully resolved task, env and train configs to ``<run>/config.json`` (rebuilds the env later)."""
    path = os.path.join(run_dir, "config.json")
    with open(path + ".tmp", "w") as f:
        json.dump({"task": task, "env_cfg": class_to_dict(env_cfg), "train_cfg": class_to_dict(train_cfg)}, f, indent=2)
    os.replace(path + ".tmp", path)
    return path


def load_run_config(run_dir: str) -> dict:
    """Read ``<run>/config.json`` written by ``save_run_config``."""
    path = os.path.join(run_dir, "config.json")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path} is missing: not a run folder written by squid/scripts/train.py")
    with open(path) as f:
        return json.load(f)


def restore_run_config(env_cfg, train_cfg, run_dir: str, task: str) -> None:
    """Write a run's saved configs into the task's default config instances, for ``--resume``.

    A resumed run continues with the configs it was trained with (rewards, learning rate, seed, ...); the CLI is
    applied on top afterwards. Fields added to the code since the run was saved keep their defaults. A run of
    another task is refused: its observations and actions need not match.
    """
    saved = load_run_config(run_dir)
    if saved.get("task") not in (None, task):
        raise ValueError(f"--resume: run {run_dir} was trained on task '{saved['task']}', not '{task}'")
    runner = {k: v for k, v in saved["train_cfg"].get("runner", {}).items() if k not in RESUME_KEEP}
    update_class_from_dict(env_cfg, saved["env_cfg"])
    update_class_from_dict(train_cfg, {**saved["train_cfg"], "runner": runner})


def algorithm_of(config: dict) -> str:
    """Return the algorithm that trained a run ("PPO" for experts, whose configs name none; "DAgger" for students)."""
    return str((config.get("train_cfg") or {}).get("algorithm", {}).get("class_name") or "PPO")


def kind_of(config: dict) -> str:
    """Return the policy kind of a run: its config's ``policy_kind`` if set, else its algorithm's (ppo, student)."""
    if config.get("policy_kind"):
        return str(config["policy_kind"])
    algo = algorithm_of(config)
    if algo not in ALGORITHM_KINDS:
        raise ValueError(f"unknown training algorithm '{algo}' in config.json; known: {sorted(ALGORITHM_KINDS)}")
    return ALGORITHM_KINDS[algo]


def student_train_cfg():
    """Return a fresh ``SquidStudentCfg``: the train config of every DAgger student run."""
    from legged_gym_style_configs.squid.student_config import SquidStudentCfg

    return SquidStudentCfg()


def student_experiment() -> str:
    """Return the experiment folder the student runs are written to (``logs/squid_student``)."""
    return str(student_train_cfg().runner.experiment_name)


def enable_student_inputs(env_cfg, who: str = "the student") -> None:
    """Switch on what the depth student sees that the experts' envs leave off: the depth camera.

    The one place that says so, for distillation (a task default the CLI may still override), play and
    evaluation; an env config without a depth section cannot serve a student.
    """
    if not hasattr(env_cfg, "depth"):
        raise ValueError(f"{who} needs a depth camera, but the env config has no depth section")
    env_cfg.depth.enable = True


def run_cfgs(config: dict, run_dir: str = "the run"):
    """Return (env_cfg, train_cfg) of a run: its task's config classes with the saved values written in.

    A student run's train config is ``SquidStudentCfg`` (the task's is the PPO one) and its env gets the depth
    camera (``enable_student_inputs``).
    """
    from squid.envs import task_registry

    task = str(config["task"])
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    update_class_from_dict(env_cfg, config["env_cfg"])
    if kind_of(config) == "student":
        train_cfg = student_train_cfg()
        enable_student_inputs(env_cfg, f"{run_dir} (a student run on task '{task}')")
    update_class_from_dict(train_cfg, config["train_cfg"])
    return env_cfg, train_cfg
