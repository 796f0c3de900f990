"""The policies evaluation runs: ``[label=][kind:]<run folder or model_<it>.pt>`` opened as a ``squid.runs`` run
of a registered kind (``squid.eval.kinds``). Kinds here: ``ppo`` (experts, V-RL, teacher ablations) and
``student`` (the DAgger depth student); importing this module registers ``hp`` (``squid.eval.hp_kind``) too.
"""

from __future__ import annotations

import os

import squid.eval.hp_kind  # noqa: F401  registers the "hp" kind (HP baseline, docs/HP_BASELINE.md)
from squid.eval.kinds import KINDS, PolicyKind, parse_policy_arg, register_kind
from squid.runs.config import enable_student_inputs
from squid.runs.folders import find_checkpoint
from squid.runs.policy import load_actor
from squid.runs.run import Run, open_run


def load_policy_run(text: str, checkpoint: int | None = None) -> Run:
    """Return the run of ``[label=][kind:]<run folder or model_<it>.pt>`` (its latest checkpoint by default)."""
    label, kind, path = parse_policy_arg(text)
    if not os.path.exists(path):
        raise FileNotFoundError(f"policy '{text}': {path} is not a run folder")
    run = open_run(path, need_checkpoint=False, label=label or "", kind=kind or "")
    if run.kind not in KINDS:
        raise KeyError(f"policy kind '{run.kind}' of {run.run_dir} is not registered; registered: {sorted(KINDS)}")
    if run.checkpoint is None and KINDS[run.kind].needs_checkpoint:
        run.checkpoint = find_checkpoint(run.run_dir, -1 if checkpoint is None else checkpoint)
    return run


def make_kind(run: Run) -> PolicyKind:
    """Return the kind instance that loads ``run``."""
    return KINDS[run.kind](run)


@register_kind("ppo")
class PPOKind(PolicyKind):
    """An rsl-rl PPO run (experts, V-RL, two-layer map ablation): the deterministic actor MLP."""

    def build(self, env):
        return load_actor(self.run, env)


@register_kind("student")
class StudentKind(PolicyKind):
    """A DAgger student run written by ``squid/distill`` (depth + proprioception, GRU)."""

    def env_changes(self, env_cfg) -> None:
        enable_student_inputs(env_cfg, f"student {self.run.label}")

    def build(self, env):
        return load_actor(self.run, env)
