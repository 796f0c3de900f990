"""A run's policy rebuilt from its ``config.json`` and checkpoint: the PPO actor MLP or the DAgger depth student.

The one place that knows how each network is built from a saved run. PPO actors serve the experts, V-RL, the
HP baseline's posture controller (``squid.eval.hp_kind``) and the distillation's teachers; students are
played, evaluated and exported. Network construction draws the initial weights from torch's global RNG before
the checkpoint replaces them, exactly as before this module existed (evaluation seeds the RNG first).
"""

from __future__ import annotations

from types import SimpleNamespace

import torch

from squid.rl.config import ppo_runner_dict

CHECKPOINT_KINDS = {"actor_state_dict": "an rsl-rl PPO", "student_state_dict": "a DAgger student"}


def read_checkpoint(path: str, key: str, map_location="cpu") -> dict:
    """Return the checkpoint dict at ``path``, which must hold ``key``; ``ValueError`` naming the file otherwise."""
    what = CHECKPOINT_KINDS.get(key, "a training")
    try:
        saved = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # an empty or truncated file: say which one
        raise ValueError(f"cannot read {what} checkpoint {path} ({exc})") from None
    if not isinstance(saved, dict) or key not in saved:
        raise ValueError(f"{path} is not {what} checkpoint (no {key})")
    return saved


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


# ------------------------------------------------------------------------------------------------ PPO actor
def ppo_actor_cfg(train_cfg: dict) -> tuple[dict, list[str]]:
    """Return (MLPModel keyword arguments, actor observation groups) of a PPO run from its saved train config."""
    try:
        ns = SimpleNamespace(**{k: SimpleNamespace(**train_cfg[k]) for k in ("policy", "runner", "algorithm")})
        runner = ppo_runner_dict(ns)
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"the train config lacks a PPO policy/runner/algorithm entry ({exc!r})") from None
    actor = {k: v for k, v in runner["actor"].items() if k != "class_name"}
    return actor, list(runner["obs_groups"]["actor"])


def ppo_actor(train_cfg: dict, state: dict, obs, num_actions: int, device, groups: list[str] | None = None):
    """Return the PPO actor (``MLPModel``, eval mode) of a run, built on ``obs`` and loaded with ``state``.

    ``groups`` replaces the run's actor groups (HP feeds its own ``policy`` group). Raises ``ValueError`` when
    the env's observations do not fit the checkpoint (missing groups, other sizes).
    """
    from rsl_rl.models import MLPModel

    actor_cfg, run_groups = ppo_actor_cfg(train_cfg)
    groups = list(groups or run_groups)
    absent = [g for g in groups if g not in obs.keys()]
    if absent:
        raise ValueError(f"reads observation groups {absent} that the env does not provide")
    model = MLPModel(obs, {"actor": groups}, "actor", num_actions, **actor_cfg).to(device)
    expected = model.state_dict()
    if set(expected) != set(state):
        raise ValueError(f"actor keys differ from its run config's model ({sorted(set(expected) ^ set(state))[:4]})")
    for key, value in expected.items():
        if tuple(state[key].shape) != tuple(value.shape):
            raise ValueError(
                f"'{key}' has shape {tuple(state[key].shape)} but the env gives {tuple(value.shape)} "
                f"(obs groups {groups} = {model.obs_dim} dims, {num_actions} actions): observation layout differs")
    model.load_state_dict(state, strict=True)
    return model.eval()


class StatelessActor:
    """A feed-forward policy as an actor: ``actor(obs) -> actions``; ``reset(dones)`` has nothing to reset."""

    def __init__(self, model):
        self.model = model
        self.obs_groups = list(model.obs_groups)

    def __call__(self, obs):
        return self.model(obs)

    def reset(self, dones) -> None:
        pass


# ------------------------------------------------------------------------------------------------ student
def student_proprio_dim(train_cfg: dict, state: dict) -> int:
    """Return the proprioception size a student checkpoint takes (its GRU input minus the depth latent)."""
    return int(state["rnn.weight_ih_l0"].shape[1]) - int(train_cfg["student"]["depth_latent_dim"])


def student_policy(train_cfg: dict, state: dict, depth_shape, num_actions: int, device, who: str = "student"):
    """Return the run's ``StudentPolicy`` (eval mode) for depth images of ``depth_shape`` (C, H, W)."""
    from squid.distill.student import StudentPolicy

    student = StudentPolicy(student_proprio_dim(train_cfg, state), tuple(depth_shape), num_actions,
                            **dict(train_cfg["student"])).to(device)
    try:
        student.load_state_dict(state)
    except RuntimeError as e:
        raise ValueError(f"{who}: the checkpoint does not fit the depth image {tuple(depth_shape)}: {e}") from e
    return student.eval()


class StudentActor:
    """The recurrent depth student as an actor: ``actor(obs) -> actions`` carrying its GRU state.

    ``reset(dones)`` zeroes the state of envs whose episode ended (call it after every ``env.step``), as the
    DAgger rollouts do. Inputs: ``obs_groups`` (the student's 1-D groups, concatenated) and ``depth_group``
    (N, C, H, W) in the env's unit (TunnelRobot: augmented and normalised to [0, 1]).
    """

    def __init__(self, student, obs_cfg: dict, num_envs: int, device):
        self.student = student
        self.obs_groups, self.depth_group = list(obs_cfg["student_groups"]), obs_cfg["depth_group"]
        self.hidden = student.initial_hidden(num_envs, device)

    def inputs(self, obs) -> tuple[torch.Tensor, torch.Tensor]:
        """Return (proprio (N, D), depth (N, C, H, W)) as the student (and its export) takes them."""
        return torch.cat([obs[g] for g in self.obs_groups], dim=-1), obs[self.depth_group]

    def __call__(self, obs):
        actions, self.hidden = self.student(*self.inputs(obs), self.hidden)
        return actions

    def reset(self, dones) -> None:
        self.hidden = self.hidden.masked_fill(dones.reshape(1, -1, 1).bool(), 0.0)


# ------------------------------------------------------------------------------------------------ any run
def load_actor(run, env):
    """Return the run's policy as an actor on the built ``env`` (its observations checked against the checkpoint).

    PPO runs give a ``StatelessActor``, student runs a ``StudentActor``; both map the observation TensorDict
    to actions and take ``reset(dones)`` after each step.
    """
    if run.kind not in ("ppo", "student"):
        raise ValueError(f"{run.run_dir}: policy kind '{run.kind}' has no actor here (ppo and student runs only)")
    key = "actor_state_dict" if run.kind == "ppo" else "student_state_dict"
    state = read_checkpoint(run.checkpoint, key, env.device)[key]  # first: a bad file fails before the env is read
    obs = env.get_observations()
    if run.kind == "ppo":
        groups = ppo_actor_cfg(run.config["train_cfg"])[1]
        check_obs(obs, groups, int(state["mlp.0.weight"].shape[1]), f"policy {run.label}")
        return StatelessActor(ppo_actor(run.config["train_cfg"], state, obs, env.num_actions, env.device))
    tc, who = run.config["train_cfg"], f"student {run.label}"
    obs_cfg, dg = tc["obs"], tc["obs"]["depth_group"]
    check_obs(obs, list(obs_cfg["student_groups"]), student_proprio_dim(tc, state), who)
    if dg not in obs.keys():
        raise ValueError(f"{who}: the env gives no depth group '{dg}' (env.depth.enable); it gives "
                         f"{sorted(obs.keys())}")
    if obs[dg].ndim != 4:
        raise ValueError(f"{who}: depth group '{dg}' must be (N, C, H, W), got {tuple(obs[dg].shape)}")
    student = student_policy(tc, state, obs[dg].shape[1:], env.num_actions, env.device, who)
    return StudentActor(student, obs_cfg, env.num_envs, env.device)
