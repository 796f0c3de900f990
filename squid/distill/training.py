"""Build the env, teachers and DAgger runner from CLI arguments, and distill: the logic behind distill.py."""

from __future__ import annotations

import os
import re
import sys

from legged_gym_style_configs.squid.student_config import SquidStudentCfg
from squid.distill.teacher_runs import resolve_teachers, single_teacher_specs
from squid.utils.config import class_to_dict
from squid.runs.config import enable_student_inputs, load_run_config, restore_run_config, save_run_config
from squid.runs.folders import find_checkpoint, find_run, new_run_dir, removed_if_no_checkpoint
from squid.utils.helpers import apply_args, cli_summary, distributed_rank, finish_distributed, get_args

DEFAULT_TASK = "squid_mixed"
_OVERRIDE = re.compile(r"^(env|train)\.[^=]+=")
# env-config sections whose values change what an observation or an action means (same shapes, other meaning)
LAYOUT_SECTIONS = ("normalization", "control", "height_scan")


def parse_distill_args(argv: list[str] | None = None):
    """Parse train.py's flags plus ``--teachers`` (paths or globs); the task defaults to ``squid_mixed``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = [(["--teachers"], {"nargs": "+", "default": None,
                               "help": "teacher run folders, experiment folders or model_<it>.pt files (globs ok)"})]
    args = get_args("Distill the tunnel-class experts into the depth student with DAgger.", extra, argv)
    if not any(a == "--task" or a.startswith("--task=") for a in argv):
        args.task = DEFAULT_TASK  # get_args' default is the PPO task
    # '--teachers a b env.x=1' gives the overrides to --teachers (both take many values): hand them back
    args.overrides += [t for t in args.teachers or [] if _OVERRIDE.match(t)]
    args.teachers = [t for t in args.teachers or [] if not _OVERRIDE.match(t)] or None
    return args


def teacher_cfg_warnings(specs, env_cfg: dict) -> list[str]:
    """Return a line per env-config section that shapes observations or actions and differs from a teacher's."""
    out = []
    for spec in specs:
        for section in LAYOUT_SECTIONS:
            if section in spec.env_cfg and section in env_cfg and spec.env_cfg[section] != env_cfg[section]:
                out.append(f"teacher '{spec.tunnel_class}' was trained with another env_cfg.{section} than this env")
    return out


def distill(args) -> str:
    """Distill as the arguments say; return the run folder."""
    from squid.distill.runner import DAggerRunner
    from squid.envs import task_registry

    cfg = SquidStudentCfg()
    env_cfg, _ = task_registry.get_cfgs(args.task)
    if hasattr(env_cfg, "depth"):  # a task default, so the CLI may still override it
        enable_student_inputs(env_cfg)
    apply_args(env_cfg, cfg, args)
    r, resume_path = cfg.runner, None
    teachers = args.teachers
    if r.resume:
        # legged_gym semantics: load from an earlier run (default: the latest), write into a new run folder
        resume_run = find_run(r.experiment_name, r.load_run)
        resume_path = find_checkpoint(resume_run, r.checkpoint)
        teachers = teachers or load_run_config(resume_run)["train_cfg"]["runner"]["teachers"]
        cfg, (env_cfg, _) = SquidStudentCfg(), task_registry.get_cfgs(args.task)  # the resumed run's, CLI on top
        restore_run_config(env_cfg, cfg, resume_run, args.task)
        apply_args(env_cfg, cfg, args)
        r = cfg.runner
        r.resumed_from = resume_path
        if distributed_rank()[0] == 0:
            print(f"[distill] resuming with the configs of {resume_run}; on top: {cli_summary(args) or 'nothing'}")
    if not teachers:
        raise SystemExit("[distill] no teachers: pass --teachers logs/<experiment>[/<run>] ... (globs ok)")
    rank = distributed_rank()[0] if getattr(args, "distributed", False) else 0
    if r.single_teacher:  # ablation: one expert (the paper: the circle expert) supervises every class
        specs = single_teacher_specs(teachers, r.single_teacher, list(r.tunnel_classes), verbose=rank == 0)
    else:
        specs = resolve_teachers(teachers, list(r.tunnel_classes), verbose=rank == 0,
                                 ablation=getattr(r, "teacher_ablation", ""))
    r.teachers = [s.checkpoint for s in specs]  # the resolved checkpoints, so the run can be repeated exactly
    for line in [f"teacher {s.tunnel_class:<12} {s.checkpoint} (task {s.task})" for s in specs] + [
            f"warning: {w}" for w in teacher_cfg_warnings(specs, class_to_dict(env_cfg))]:
        if rank == 0:
            print(f"[distill] {line}")
    env = task_registry.get(args.task).env_class(env_cfg)
    run_dir = None
    if rank == 0:  # only rank 0 writes the run folder, config, checkpoints, logs and exports
        run_dir = new_run_dir(r.experiment_name, r.run_name)
        save_run_config(run_dir, args.task, env_cfg, cfg)
    with removed_if_no_checkpoint(run_dir):
        runner = DAggerRunner(env, cfg, specs, log_dir=run_dir, device=str(env.device))
        if resume_path is not None:
            runner.load(resume_path)
            how = "envs, generators and GRU states as saved; the buffer refills" if runner.resumed_exactly else \
                "envs start fresh"
            print(f"[distill] resumed from {resume_path} at iteration {runner.current_learning_iteration} ({how})")
        print(f"[distill] rank {rank}: task {args.task}, {env.num_envs} envs on {env.device}, logging to {run_dir}")
        runner.learn(int(r.max_iterations), max_time=getattr(args, "max_time", None),
                     started=getattr(args, "started", None))
    finish_distributed()
    return os.path.abspath(run_dir) if run_dir else ""
