"""Command-line arguments, run folders, saved configs and checkpoint lookup shared by the scripts."""

from __future__ import annotations

import argparse
import contextlib
import glob
import json
import os
import re
import shutil
from datetime import datetime

from squid import logs_dir
from squid.utils.config import apply_overrides, class_to_dict, update_class_from_dict


def get_args(description: str, extra: list[tuple] | None = None, argv: list[str] | None = None) -> argparse.Namespace:
    """Parse legged_gym's flags plus config overrides (``env.env.num_envs=16``, ``train.runner.save_interval=10``)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--task", default="go2_flat", help="registered task name")
    p.add_argument("--num_envs", type=int, default=None, help="number of parallel envs (worlds)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--max_iterations", type=int, default=None)
    p.add_argument("--max_time", type=float, default=None,
                   help="[s] stop after the iteration that passes this wall time, saving a resumable checkpoint")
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
    return p.parse_args(argv)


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


def check_run_name(kind: str, name: str) -> str:
    """Return ``name`` if it is a plain folder name; a path (``/``, ``..``, absolute) is refused: runs are written
    under the logs root only (``SQUID_LOGS_DIR`` moves the root)."""
    name = str(name)
    if os.path.isabs(name) or "/" in name or "\\" in name or name in (".", "..") or ".." in name.split(os.sep):
        raise ValueError(f"{kind} {name!r} must be a plain folder name under the logs root, not a path "
                         "(set SQUID_LOGS_DIR to write elsewhere)")
    return name


def new_run_dir(experiment: str, run_name: str = "") -> str:
    """Return a fresh ``<logs>/<experiment>/<date>_<run_name>`` path (created)."""
    check_run_name("experiment name", experiment)
    if run_name:
        check_run_name("run name", run_name)
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    base = os.path.join(logs_dir(), experiment, stamp + (f"_{run_name}" if run_name else ""))
    path, k = base, 1
    while True:  # two runs started in the same second get distinct folders
        try:
            os.makedirs(path)
            return path
        except FileExistsError:
            k += 1
            path = f"{base}_{k}"


@contextlib.contextmanager
def removed_if_no_checkpoint(run_dir: str | None):
    """Remove ``run_dir`` when the block fails before a checkpoint was written there, then re-raise.

    A corrupt checkpoint, a teacher mismatch or a crash in the first iteration left a config-only folder that the
    next ``--resume`` took for the latest run. A folder that holds a checkpoint is kept: it can be resumed.
    """
    try:
        yield
    except BaseException:
        discard_run_without_checkpoint(run_dir)
        raise


def discard_run_without_checkpoint(run_dir: str | None) -> None:
    """Remove a run folder that holds no ``model_<it>.pt`` (a start that failed), saying so."""
    if run_dir and os.path.isdir(run_dir) and not glob.glob(os.path.join(run_dir, "model_*.pt")):
        shutil.rmtree(run_dir, ignore_errors=True)
        print(f"[squid] removed {run_dir}: the run failed before its first checkpoint")


def find_run(experiment: str, load_run=-1) -> str:
    """Return the run folder ``load_run`` (a name, a path, or -1 for the latest) of an experiment."""
    if load_run not in (-1, None, "-1") and os.path.isdir(str(load_run)):
        return os.path.abspath(str(load_run))
    root = os.path.join(logs_dir(), experiment)
    runs = sorted(d for d in os.listdir(root) if os.path.isdir(os.path.join(root, d))) if os.path.isdir(root) else []
    if not runs:
        raise FileNotFoundError(f"no runs of experiment '{experiment}' under {root}")
    if load_run in (-1, None, "-1"):
        # the latest run that holds a checkpoint: a run that failed before its first save has only config.json
        done = [d for d in runs if glob.glob(os.path.join(root, d, "model_*.pt"))]
        if not done:
            raise FileNotFoundError(f"no run of experiment '{experiment}' under {root} holds a model_<it>.pt "
                                    f"checkpoint; runs: {', '.join(runs)}")
        return os.path.join(root, done[-1])
    if str(load_run) not in runs:
        raise FileNotFoundError(f"run '{load_run}' not found under {root}; runs: {', '.join(runs)}")
    return os.path.join(root, str(load_run))


def find_checkpoint(run_dir: str, checkpoint=-1) -> str:
    """Return ``model_<checkpoint>.pt`` of a run (-1 = highest iteration), naming what exists when missing."""
    found = {int(m.group(1)): f for f in glob.glob(os.path.join(run_dir, "model_*.pt"))
             if (m := re.fullmatch(r"model_(\d+)\.pt", os.path.basename(f)))}
    if not found:
        raise FileNotFoundError(f"no model_<it>.pt checkpoints in {run_dir}")
    if checkpoint in (-1, None):
        return found[max(found)]
    if int(checkpoint) not in found:
        raise FileNotFoundError(f"model_{checkpoint}.pt not in {run_dir}; iterations: {sorted(found)}")
    return found[int(checkpoint)]


def save_run_config(run_dir: str, task: str, env_cfg, train_cfg) -> str:
    """Write the fully resolved task, env and train configs to ``<run>/config.json`` (rebuilds the env later)."""
    path = os.path.join(run_dir, "config.json")
    with open(path + ".tmp", "w") as f:
        json.dump({"task": task, "env_cfg": class_to_dict(env_cfg), "train_cfg": class_to_dict(train_cfg)}, f, indent=2)
    os.replace(path + ".tmp", path)
    return path


# runner fields that describe this invocation, not the resumed run: never taken from the saved config
RESUME_KEEP = ("resume", "load_run", "checkpoint", "resumed_from", "max_iterations")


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


def load_run_config(run_dir: str) -> dict:
    """Read ``<run>/config.json`` written by ``save_run_config``."""
    path = os.path.join(run_dir, "config.json")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path} is missing: not a run folder written by squid/scripts/train.py")
    with open(path) as f:
        return json.load(f)
