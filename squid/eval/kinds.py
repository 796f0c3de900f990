"""The registry of policy kinds for evaluation: how a kind changes the evaluation env and builds its actor.

A kind says how to change the evaluation env's config for the policy (``env_changes``: e.g. the student needs the
depth camera) and how to build an actor on a built env (``build``). An actor maps the observation TensorDict to
actions and is told which envs finished (``reset``). The kinds register themselves with ``@register_kind``:
``ppo`` and ``student`` in ``squid.eval.policies``, ``hp`` in ``squid.eval.hp_kind``; a run's kind is named by
``"policy_kind"`` in its config.json, by its training algorithm, or by ``<kind>:<path>`` on the command line.
"""

from __future__ import annotations

KINDS: dict[str, type] = {}


def register_kind(name: str):
    """Register a policy-kind class under ``name`` (decorator)."""

    def deco(cls):
        if name in KINDS:
            raise ValueError(f"policy kind '{name}' is already registered")
        cls.kind = name
        KINDS[name] = cls
        return cls

    return deco


def parse_policy_arg(text: str) -> tuple[str | None, str | None, str]:
    """Split ``[label=][kind:]path`` into (label, kind, path)."""
    label = kind = None
    if "=" in text:
        label, text = text.split("=", 1)
    head, sep, rest = text.partition(":")
    if sep and head in KINDS:
        kind, text = head, rest
    return label, kind, text


class PolicyKind:
    """Base of the kinds: no env change, a checkpoint is needed."""

    kind = ""
    needs_checkpoint = True

    def __init__(self, run):
        self.run = run  # a squid.runs.run.Run

    def eval_task(self) -> str:
        """Return the task whose env class and config the evaluation env starts from."""
        return self.run.task

    def env_changes(self, env_cfg) -> None:
        """Change the evaluation env config for this policy (before the env is built)."""

    def build(self, env):
        """Return an actor for ``env`` (``actor(obs) -> actions``, ``actor.reset(dones)``)."""
        raise NotImplementedError
