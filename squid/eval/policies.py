"""Policy kinds for evaluation: a registry of loaders that turn a run folder into an actor on a tunnel env.

A kind says how to change the evaluation env's config for the policy (``env_changes``: e.g. the student needs the
depth camera) and how to build an actor on a built env (``build``). An actor maps the observation TensorDict to
actions and is told which envs finished (``reset``). Kinds here: ``ppo`` (experts, V-RL, teacher ablations) and
``student`` (the DAgger depth student of ``squid/distill``). The HP baseline plugs in later as one more kind:
``@register_kind("hp")`` on a class with the same three methods, chosen by ``"policy_kind": "hp"`` in the run's
config.json or by ``hp:<path>`` on the command line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import torch

from squid.runs.config import load_run_config
from squid.runs.folders import find_checkpoint

KINDS: dict[str, type] = {}
ALGORITHM_KINDS = {"PPO": "ppo", "DAgger": "student"}  # train_cfg.algorithm.class_name -> kind


def register_kind(name: str):
    """Register a policy-kind class under ``name`` (decorator)."""

    def deco(cls):
        if name in KINDS:
            raise ValueError(f"policy kind '{name}' is already registered")
        cls.kind = name
        KINDS[name] = cls
        return cls

    return deco


@dataclass
class PolicyRun:
    """A policy to evaluate: its label, run folder, checkpoint, saved config.json and kind name."""

    label: str
    run_dir: str
    checkpoint: str | None
    config: dict = field(repr=False)
    kind: str

    @property
    def task(self) -> str:
        """Return the task the run was trained on."""
        return str(self.config.get("task", ""))


def parse_policy_arg(text: str) -> tuple[str | None, str | None, str]:
    """Split ``[label=][kind:]path`` into (label, kind, path)."""
    label = kind = None
    if "=" in text:
        label, text = text.split("=", 1)
    head, sep, rest = text.partition(":")
    if sep and head in KINDS:
        kind, text = head, rest
    return label, kind, text


def kind_of(config: dict) -> str:
    """Return the kind named by a run's config.json (``policy_kind``, else from the training algorithm)."""
    if config.get("policy_kind"):
        return str(config["policy_kind"])
    algo = str(config.get("train_cfg", {}).get("algorithm", {}).get("class_name", "PPO"))
    if algo not in ALGORITHM_KINDS:
        raise ValueError(f"unknown training algorithm '{algo}' in config.json; known: {sorted(ALGORITHM_KINDS)}")
    return ALGORITHM_KINDS[algo]


def load_policy_run(text: str, checkpoint: int | None = None) -> PolicyRun:
    """Return the PolicyRun of ``[label=][kind:]<run folder or model_<it>.pt>``."""
    label, kind, path = parse_policy_arg(text)
    ckpt = None
    if os.path.isfile(path):
        path, ckpt = os.path.dirname(os.path.abspath(path)), os.path.abspath(path)
    if not os.path.isdir(path):
        raise FileNotFoundError(f"policy '{text}': {path} is not a run folder")
    run_dir = os.path.abspath(path)
    config = load_run_config(run_dir)
    kind = kind or kind_of(config)
    if kind not in KINDS:
        raise KeyError(f"policy kind '{kind}' of {run_dir} is not registered; registered: {sorted(KINDS)}")
    if ckpt is None and KINDS[kind].needs_checkpoint:
        ckpt = find_checkpoint(run_dir, -1 if checkpoint is None else checkpoint)
    label = label or f"{os.path.basename(os.path.dirname(run_dir))}/{os.path.basename(run_dir)}"
    return PolicyRun(label=label, run_dir=run_dir, checkpoint=ckpt, config=config, kind=kind)


def make_kind(run: PolicyRun):
    """Return the kind instance that loads ``run``."""
    return KINDS[run.kind](run)


def check_obs(obs, groups: list[str], expected_dim: int, who: str) -> int:
    """Check that the env gives ``groups`` whose concatenated size is ``expected_dim``; raise a clear error."""
    missing = [g for g in groups if g not in obs.keys()]
    have = {k: tuple(obs[k].shape[1:]) for k in obs.keys()}
    if missing:
        raise ValueError(f"{who}: the env gives no observation group(s) {missing}; it gives {have}")
    dims = {g: int(obs[g].shape[-1]) for g in groups}
    if sum(dims.values()) != expected_dim:
        raise ValueError(
            f"{who}: observation set mismatch: the policy takes {expected_dim} values from groups {groups}, "
            f"the env gives {sum(dims.values())} ({dims}). The run was trained with another observation set "
            "(e.g. env.height_scan.ceiling_layer or the height-scan grid); evaluate it with the env settings of "
            "its own config.json and do not override them.")
    return expected_dim


class PolicyKind:
    """Base of the kinds: no env change, a checkpoint is needed."""

    kind = ""
    needs_checkpoint = True

    def __init__(self, run: PolicyRun):
        self.run = run

    def eval_task(self) -> str:
        """Return the task whose env class and config the evaluation env starts from."""
        return self.run.task

    def env_changes(self, env_cfg) -> None:
        """Change the evaluation env config for this policy (before the env is built)."""

    def build(self, env):
        """Return an actor for ``env`` (``actor(obs) -> actions``, ``actor.reset(dones)``)."""
        raise NotImplementedError


class _StatelessActor:
    def __init__(self, fn):
        self.fn = fn

    def __call__(self, obs):
        return self.fn(obs)

    def reset(self, dones) -> None:
        pass


@register_kind("ppo")
class PPOKind(PolicyKind):
    """An rsl-rl PPO run (experts, V-RL, two-layer map ablation): the deterministic actor MLP."""

    def build(self, env):
        from rsl_rl.models import MLPModel

        from squid.envs import task_registry
        from squid.utils.config import update_class_from_dict
        from squid.rl.config import ppo_runner_dict

        _, train_cfg = task_registry.get_cfgs(self.run.task)
        update_class_from_dict(train_cfg, self.run.config["train_cfg"])
        cfg = ppo_runner_dict(train_cfg)
        state = torch.load(self.run.checkpoint, map_location=env.device, weights_only=True)["actor_state_dict"]
        obs = env.get_observations()
        groups = cfg["obs_groups"]["actor"]
        check_obs(obs, groups, int(state["mlp.0.weight"].shape[1]), f"policy {self.run.label}")
        actor_cfg = {k: v for k, v in cfg["actor"].items() if k != "class_name"}
        actor = MLPModel(obs, cfg["obs_groups"], "actor", env.num_actions, **actor_cfg).to(env.device)
        actor.load_state_dict(state)
        actor.eval()
        return _StatelessActor(actor)


class StudentActor:
    """The recurrent depth student stepping with its GRU state; ``depth_transform`` replaces the env's depth."""

    def __init__(self, student, obs_cfg: dict, num_envs: int, device):
        self.student, self.groups, self.depth_group = student, list(obs_cfg["student_groups"]), obs_cfg["depth_group"]
        self.hidden = student.initial_hidden(num_envs, device)
        self.depth_transform = None

    def __call__(self, obs):
        proprio = torch.cat([obs[g] for g in self.groups], dim=-1)
        depth = obs[self.depth_group]
        if self.depth_transform is not None:
            depth = self.depth_transform(depth)
        actions, self.hidden = self.student(proprio, depth, self.hidden)
        return actions

    def reset(self, dones) -> None:
        self.hidden = self.hidden.masked_fill(dones.reshape(1, -1, 1).bool(), 0.0)


@register_kind("student")
class StudentKind(PolicyKind):
    """A DAgger student run written by ``squid/distill`` (depth + proprioception, GRU)."""

    def env_changes(self, env_cfg) -> None:
        env_cfg.depth.enable = True  # the student sees the depth camera

    def build(self, env):
        try:
            from squid.distill.student import StudentPolicy
        except ImportError as e:  # the distillation package is being built alongside
            raise RuntimeError(f"policy {self.run.label} is a DAgger student run but squid.distill cannot be "
                               f"imported ({e}); student evaluation needs squid/distill") from e
        tc = self.run.config["train_cfg"]
        obs_cfg, scfg = tc["obs"], dict(tc["student"])
        state = torch.load(self.run.checkpoint, map_location=env.device, weights_only=True)["student_state_dict"]
        obs = env.get_observations()
        proprio = int(state["rnn.weight_ih_l0"].shape[1]) - int(scfg["depth_latent_dim"])
        who = f"student {self.run.label}"
        check_obs(obs, list(obs_cfg["student_groups"]), proprio, who)
        check_obs(obs, [obs_cfg["depth_group"]], int(obs[obs_cfg["depth_group"]].shape[-1]), who)
        depth = obs[obs_cfg["depth_group"]]
        if depth.ndim != 4:
            raise ValueError(f"{who}: depth group '{obs_cfg['depth_group']}' must be (N, C, H, W), got {tuple(depth.shape)}")
        student = StudentPolicy(proprio, tuple(depth.shape[1:]), env.num_actions, **scfg).to(env.device)
        try:
            student.load_state_dict(state)
        except RuntimeError as e:
            raise ValueError(f"{who}: the checkpoint does not fit the env's depth image {tuple(depth.shape[1:])}: {e}") from e
        student.eval()
        return StudentActor(student, obs_cfg, env.num_envs, env.device)
import squid.eval.hp_kind  # noqa: E402,F401  registers the "hp" kind (HP baseline, docs/HP_BASELINE.md)
