"""The tunnel-class experts as one labeller: each sample is labelled by the teacher of its tunnel class."""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from tensordict import TensorDict

from squid.distill.teacher_runs import TeacherError, TeacherSpec
from squid.runs.policy import ppo_actor, read_checkpoint
from squid.tunnels import TUNNEL_CLASSES


def load_teacher(spec: TeacherSpec, obs: TensorDict, num_actions: int, device: str | torch.device) -> MLPModel:
    """Build a teacher's PPO actor as its run trained it, check it fits the env's observations, and load it
    (``squid.runs.policy.ppo_actor``); frozen, in eval mode."""
    name = f"teacher '{spec.tunnel_class}' ({spec.checkpoint})"
    try:
        state = read_checkpoint(spec.checkpoint, "actor_state_dict", device)["actor_state_dict"]
        model = ppo_actor(spec.train_cfg, state, obs, num_actions, device)
    except ValueError as exc:
        raise TeacherError(f"{name}: {exc}") from None
    return model.requires_grad_(False)


class MultiTeacher(nn.Module):
    """Label each env with the action of the teacher of its tunnel class: one batched forward per teacher.

    Args:
        teachers: ``{tunnel class index: model}``; each model takes a TensorDict and has ``obs_groups``.
        num_actions: action dimension of every teacher.
    """

    def __init__(self, teachers: dict[int, nn.Module], num_actions: int) -> None:
        super().__init__()
        self.class_indices = sorted(int(k) for k in teachers)
        self.teachers = nn.ModuleList([teachers[k] for k in self.class_indices])
        self.num_actions = int(num_actions)
        self.obs_groups = sorted({g for t in self.teachers for g in t.obs_groups})
        self.last_counts = torch.zeros(len(TUNNEL_CLASSES), dtype=torch.long)
        self.eval()

    def train(self, mode: bool = True) -> "MultiTeacher":
        """Keep the teachers in eval mode always (their normalisers are frozen)."""
        return super().train(False)

    @torch.no_grad()
    def forward(self, obs: TensorDict, tunnel_class: torch.Tensor) -> torch.Tensor:
        """Return the teacher actions (N, A) for tunnel classes (N,) or (N, 1) in 0..3."""
        cls = tunnel_class.reshape(-1).long()
        counts = torch.bincount(cls, minlength=len(TUNNEL_CLASSES)).cpu()  # the one host sync per step
        unserved = [k for k in torch.nonzero(counts).flatten().tolist() if k not in self.class_indices]
        if unserved:
            names = [TUNNEL_CLASSES[k] if k < len(TUNNEL_CLASSES) else str(k) for k in unserved]
            raise TeacherError(f"the env has samples of tunnel class {names} but no teacher was loaded for them")
        self.last_counts = counts
        order = torch.argsort(cls, stable=True)  # envs grouped by class, so each teacher sees one contiguous slice
        grouped = obs.select(*self.obs_groups)[order]
        outs, start = [], 0
        for k, teacher in zip(self.class_indices, self.teachers):
            n = int(counts[k])
            if n:
                outs.append(teacher(grouped[start : start + n]))
                start += n
        actions = torch.empty(cls.numel(), self.num_actions, device=cls.device, dtype=outs[0].dtype)
        actions[order] = torch.cat(outs)
        return actions


def build_multi_teacher(specs: list[TeacherSpec], obs: TensorDict, num_actions: int, device) -> MultiTeacher:
    """Load every teacher of ``specs`` against the env's observations and return the routing labeller."""
    return MultiTeacher({s.class_index: load_teacher(s, obs, num_actions, device) for s in specs}, num_actions)
