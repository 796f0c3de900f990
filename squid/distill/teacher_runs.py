"""Find the expert (teacher) of each tunnel class from run folders, experiment folders or checkpoint files."""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field, replace

from squid.runs.folders import find_run
from squid.runs.run import Run, open_run
from squid.tunnels import TUNNEL_CLASSES


class TeacherError(ValueError):
    """A teacher is missing, duplicated, unreadable or does not fit the env (the message is one line)."""


@dataclass
class TeacherSpec:
    """One tunnel-class expert: its class, checkpoint and saved run config."""

    tunnel_class: str
    checkpoint: str
    run_dir: str
    task: str
    train_cfg: dict = field(repr=False)
    env_cfg: dict = field(repr=False)

    @property
    def class_index(self) -> int:
        """Return the index of the tunnel class in ``squid.tunnels.TUNNEL_CLASSES``."""
        return TUNNEL_CLASSES.index(self.tunnel_class)

    @classmethod
    def of_run(cls, run: Run, tunnel_class: str) -> "TeacherSpec":
        """Return the spec of an expert run (``squid.runs.run.Run``) as the teacher of ``tunnel_class``."""
        return cls(tunnel_class, run.checkpoint, run.run_dir, run.task, run.config.get("train_cfg") or {},
                   run.config.get("env_cfg") or {})


def expert_class(config: dict) -> str | None:
    """Return the single tunnel class of an expert run's config, or None if the run is not a tunnel expert."""
    classes = ((config.get("env_cfg") or {}).get("tunnel") or {}).get("tunnel_classes")
    if not isinstance(classes, (list, tuple)) or len(classes) != 1:
        return None  # no tunnel section (e.g. go2_flat) or several classes (squid_mixed, the student)
    return str(classes[0])


def _expand(patterns: list[str]) -> list[tuple[str, bool]]:
    """Return (path, named) pairs: globs expanded (named=False), literal paths checked to exist (named=True)."""
    out = []
    for pattern in patterns:
        if glob.has_magic(pattern):
            out += [(p, False) for p in sorted(glob.glob(pattern))]
        elif not os.path.exists(pattern):
            raise TeacherError(f"teacher path '{pattern}' does not exist (missing run folder or checkpoint)")
        else:
            out.append((pattern, True))
    return out


def _spec_from(path: str, named: bool, notes: list[str]) -> TeacherSpec | None:
    """Return the spec of one path, None (with a note) for things that are not teachers, or raise."""
    if os.path.isfile(path) and not path.endswith(".pt"):
        notes.append(f"skipped {path}: not a checkpoint")
        return None
    if not os.path.isfile(path) and not os.path.isfile(os.path.join(path, "config.json")):
        # an experiment folder (logs/<experiment>): its latest run, skipped if it is not a tunnel expert
        try:
            run_dir = find_run(os.path.abspath(path))
        except FileNotFoundError:
            notes.append(f"skipped {path}: no run folders")
            return None
        if not os.path.isfile(os.path.join(run_dir, "config.json")):
            notes.append(f"skipped {path}: its latest run {run_dir} has no config.json")
            return None
        return _spec_from(run_dir, False, notes)
    try:
        run = open_run(path, kind="ppo")  # a teacher is an expert; a student run is told by its tunnel classes
    except FileNotFoundError as exc:
        where = f"teacher checkpoint {os.path.abspath(path)}" if os.path.isfile(path) else \
            f"teacher run {os.path.abspath(path)} has no checkpoint"
        raise TeacherError(f"{where}: {exc}") from None
    cls = expert_class(run.config)
    if cls is None:
        msg = f"{run.run_dir} is not a tunnel expert (its env_cfg.tunnel.tunnel_classes is not one class)"
        if named:
            raise TeacherError(msg)
        notes.append(f"skipped {msg}")
        return None
    if cls not in TUNNEL_CLASSES:
        raise TeacherError(f"teacher {run.run_dir} has unknown tunnel class '{cls}'; known: {', '.join(TUNNEL_CLASSES)}")
    return TeacherSpec.of_run(run, cls)


def single_teacher_specs(patterns: list[str], teacher_class: str, tunnel_classes=TUNNEL_CLASSES,
                         verbose: bool = True) -> list[TeacherSpec]:
    """Return the ``teacher_class`` expert relabelled as the teacher of every class (the single-teacher ablation)."""
    if teacher_class not in TUNNEL_CLASSES:
        raise TeacherError(f"single teacher class '{teacher_class}' is unknown; known: {', '.join(TUNNEL_CLASSES)}")
    (spec,) = resolve_teachers(patterns, [teacher_class], verbose=verbose,
                               skipped_why=f"is not the single teacher ('{teacher_class}' labels every class)")
    return [replace(spec, tunnel_class=c) for c in tunnel_classes]


def expert_ablation(task: str) -> str:
    """Return the Table IV expert ablation a run's task trains (``squid_<class>_<ablation>``), or ""."""
    from legged_gym_style_configs.squid.tunnel_config import EXPERT_ABLATIONS

    return next((a for a in EXPERT_ABLATIONS if str(task).endswith(f"_{a}")), "")


def resolve_teachers(patterns: list[str], tunnel_classes=TUNNEL_CLASSES, verbose: bool = True,
                     skipped_why: str = "is not distilled", ablation: str = "") -> list[TeacherSpec]:
    """Return one teacher per tunnel class (in ``tunnel_classes`` order) from paths/globs, or raise TeacherError.

    A path is a checkpoint file ``model_<it>.pt``, a run folder (its latest checkpoint) or an experiment folder
    (its latest run; skipped with a note when that run is not a tunnel expert, so ``logs/*`` works next to
    other experiments). A run or checkpoint named directly must be a tunnel expert. Only experts of
    ``ablation`` count ("": the full SQUID's; "two_layer_map" or "no_procedural_generation": Table IV's
    ``squid_<class>_<ablation>`` runs); the others are skipped with a note, so ``logs/*`` works beside them.
    """
    unknown = [c for c in tunnel_classes if c not in TUNNEL_CLASSES]
    if unknown:
        raise TeacherError(f"unknown tunnel classes {unknown}; known: {', '.join(TUNNEL_CLASSES)}")
    notes: list[str] = []
    by_class: dict[str, TeacherSpec] = {}
    for path, named in _expand(list(patterns)):
        spec = _spec_from(path, named, notes)
        if spec is None:
            continue
        if spec.tunnel_class not in tunnel_classes:
            notes.append(f"skipped {spec.checkpoint}: class '{spec.tunnel_class}' {skipped_why}")
            continue
        have = expert_ablation(spec.task)
        if have != ablation:
            what = f"a '{have}' ablation expert" if have else f"not a '{ablation}' ablation expert"
            notes.append(f"skipped {spec.run_dir}: {what} (task {spec.task}); "
                         f"train.runner.teacher_ablation='{have}' distils from those")
            continue
        old = by_class.get(spec.tunnel_class)
        if old is not None and os.path.realpath(old.checkpoint) != os.path.realpath(spec.checkpoint):
            raise TeacherError(f"two teachers claim tunnel class '{spec.tunnel_class}': "
                               f"{old.checkpoint} and {spec.checkpoint}")
        by_class[spec.tunnel_class] = spec
    if verbose:
        for note in notes:
            print(f"[distill] {note}")
    missing = [c for c in tunnel_classes if c not in by_class]
    if missing:
        found = ", ".join(f"{c}={s.run_dir}" for c, s in by_class.items()) or "none"
        skipped = "".join(f"; {n}" for n in notes if "ablation expert" in n)
        raise TeacherError(f"no teacher for tunnel class {', '.join(repr(c) for c in missing)} (found: {found}"
                           f"{skipped})")
    return [by_class[c] for c in tunnel_classes]
