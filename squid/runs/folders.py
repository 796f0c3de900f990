"""Run folders under the logs root: a fresh one per training, the latest or a named one, and its checkpoints.

A run folder is ``<logs>/<experiment>/<date>_<run_name>/`` (``SQUID_LOGS_DIR`` moves the root) holding
``config.json`` and ``model_<it>.pt`` checkpoints; ``--resume`` writes into a new folder (legged_gym semantics).
"""

from __future__ import annotations

import contextlib
import glob
import os
import re
import shutil
from datetime import datetime

from squid import logs_dir

LATEST = (-1, None, "-1")  # what --load_run / --checkpoint take for "the latest"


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
    """Return the run folder ``load_run`` (a name, a path, or -1 for the latest) of an experiment.

    ``experiment`` is a name under the logs root or an experiment folder's path (the teachers' globs give those).
    """
    if load_run not in LATEST and os.path.isdir(str(load_run)):
        return os.path.abspath(str(load_run))
    root = os.path.join(logs_dir(), experiment)
    runs = sorted(d for d in os.listdir(root) if os.path.isdir(os.path.join(root, d))) if os.path.isdir(root) else []
    if not runs:
        raise FileNotFoundError(f"no runs of experiment '{experiment}' under {root}")
    if load_run in LATEST:
        # the latest run that holds a checkpoint: a run that failed before its first save has only config.json
        done = [d for d in runs if glob.glob(os.path.join(root, d, "model_*.pt"))]
        if not done:
            raise FileNotFoundError(f"no run of experiment '{experiment}' under {root} holds a model_<it>.pt "
                                    f"checkpoint; runs: {', '.join(runs)}")
        return os.path.join(root, done[-1])
    if str(load_run) not in runs:
        raise FileNotFoundError(f"run '{load_run}' not found under {root}; runs: {', '.join(runs)}")
    return os.path.join(root, str(load_run))


def checkpoint_iteration(path: str) -> int | None:
    """Return the iteration of a ``model_<it>.pt`` path (None for any other file name)."""
    m = re.fullmatch(r"model_(\d+)\.pt", os.path.basename(path))
    return int(m.group(1)) if m else None


def checkpoints(run_dir: str) -> dict[int, str]:
    """Return {iteration: path} of the run's ``model_<it>.pt`` files."""
    return {it: f for f in glob.glob(os.path.join(run_dir, "model_*.pt")) if (it := checkpoint_iteration(f)) is not None}


def find_checkpoint(run_dir: str, checkpoint=-1) -> str:
    """Return ``model_<checkpoint>.pt`` of a run (-1 = highest iteration), naming what exists when missing."""
    found = checkpoints(run_dir)
    if not found:
        raise FileNotFoundError(f"no model_<it>.pt checkpoints in {run_dir}")
    if checkpoint in LATEST:
        return found[max(found)]
    if int(checkpoint) not in found:
        raise FileNotFoundError(f"model_{checkpoint}.pt not in {run_dir}; iterations: {sorted(found)}")
    return found[int(checkpoint)]
