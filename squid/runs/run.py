"""A trained run: its folder, checkpoint and saved config; opened from a path or looked up by task and name.

Every caller finds runs here: play (``find_run_of``: a task, a run name or path, an experiment), evaluation
(``open_run``: ``[label=][kind:]<run folder or model_<it>.pt>``), the distillation's teachers (``open_run`` on
each path of their globs) and sim-to-sim.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from squid import logs_dir
from squid.runs.config import algorithm_of, kind_of, load_run_config, student_experiment
from squid.runs.folders import LATEST, find_checkpoint, find_run

DEFAULT_TASK = "go2_flat"  # when neither --task nor a run folder nor --experiment_name says which run


def default_label(run_dir: str) -> str:
    """Return ``<experiment>/<run>``: how reports and logs name a run."""
    return f"{os.path.basename(os.path.dirname(run_dir))}/{os.path.basename(run_dir)}"


@dataclass
class Run:
    """One trained run and the checkpoint chosen of it.

    ``checkpoint`` is None for a policy kind that needs none; ``kind`` is the policy kind (``ppo``, ``student``,
    ``hp``: ``config.json``'s ``policy_kind`` or its training algorithm's, unless given); ``label`` names it in
    reports (default ``<experiment>/<run>``).
    """

    run_dir: str
    checkpoint: str | None
    config: dict = field(repr=False)
    label: str = ""
    kind: str = ""

    def __post_init__(self) -> None:
        self.label = self.label or default_label(self.run_dir)
        self.kind = self.kind or kind_of(self.config)

    @property
    def task(self) -> str:
        """Return the task the run was trained on."""
        return str(self.config.get("task") or "")

    @property
    def algorithm(self) -> str:
        """Return the algorithm that trained the run ("PPO" or "DAgger")."""
        return algorithm_of(self.config)


def open_run(path: str, checkpoint=None, need_checkpoint: bool = True, label: str = "", kind: str = "") -> Run:
    """Return the run at ``path``: a run folder (with its checkpoint ``checkpoint``, default the latest, when
    ``need_checkpoint``) or one of its ``model_<it>.pt`` files."""
    path = str(path)
    if os.path.isfile(path):
        run_dir, ckpt = os.path.dirname(os.path.abspath(path)), os.path.abspath(path)
    elif os.path.isdir(path):
        run_dir, ckpt = os.path.abspath(path), None
    else:
        raise FileNotFoundError(f"{path} is not a run folder or a checkpoint file")
    config = load_run_config(run_dir)
    if ckpt is None and need_checkpoint:
        ckpt = find_checkpoint(run_dir, LATEST[0] if checkpoint is None else checkpoint)
    return Run(run_dir=run_dir, checkpoint=ckpt, config=config, label=label, kind=kind)


def find_run_of(task: str | None, load_run=None, checkpoint=None, experiment: str | None = None) -> Run:
    """Return the run (and checkpoint, default the latest) that play's flags name.

    ``load_run`` is a run folder path (``task`` may then be None: the run's config.json names it), a run name,
    or None for the latest run. Names and "latest" are looked up under ``experiment`` if given, else under the
    task's experiment; a name not found there is also looked up among the student runs (``logs/squid_student``),
    so ``--task=squid_mixed --load_run <student run>`` works.
    """
    from squid.envs import task_registry

    if load_run is not None and os.path.isdir(str(load_run)):
        run_dir = os.path.abspath(str(load_run))
    elif experiment is not None:
        run_dir = find_run(str(experiment), LATEST[0] if load_run is None else load_run)
    else:
        task = task or DEFAULT_TASK
        _, train_cfg = task_registry.get_cfgs(task)  # an unknown task raises, listing the registered ones
        try:
            run_dir = find_run(train_cfg.runner.experiment_name, LATEST[0] if load_run is None else load_run)
        except FileNotFoundError:
            student_dir = os.path.join(logs_dir(), student_experiment(), str(load_run))
            if load_run is None or not os.path.isdir(student_dir):
                raise
            run_dir = student_dir
    run = open_run(run_dir, checkpoint)
    run.config.setdefault("task", task or DEFAULT_TASK)  # a config.json that names no task plays as asked
    return run
