"""The PPO actor's action draw without a host read per env step.

rsl-rl 5.5.1's ``GaussianDistribution.sample`` calls ``torch.distributions.Normal.sample``, which is
``torch.normal(mean, std)`` with a tensor std; ATen checks that tensor with ``std.min() >= 0`` read on the host
(the check that failed the PPO update graph's capture on the H200, 2026-12-24). ``PPO.act`` draws once per env
step, so every step of a rollout waits there until the GPU has finished all the work queued before it, and the
host cannot launch the next step's kernels while the GPU runs. ``Normal.rsample`` makes the same draw with no
check: ATen's ``torch.normal(mean, std)`` fills the output with N(0, 1) and then computes ``out * std + mean``,
and ``rsample`` draws N(0, 1) of the same size from the same generator and computes ``mean + eps * std``: the
same numbers and the same generator state after it (``tests/rl/test_action_draw.py``).
"""

from __future__ import annotations

import torch
from rsl_rl.modules.distribution import GaussianDistribution


class ReadFreeGaussian(GaussianDistribution):
    """rsl-rl's ``GaussianDistribution`` whose ``sample`` reads nothing back to the host."""

    def sample(self) -> torch.Tensor:
        """Draw an action as ``GaussianDistribution.sample`` does (no gradient), without the std check."""
        with torch.no_grad():
            return self._distribution.rsample()

    @classmethod
    def adopt(cls, model: torch.nn.Module) -> bool:
        """Switch a model's plain ``GaussianDistribution`` to this class in place (parameters and state dict
        stay as they are); return whether it did. Other distributions keep their own draw."""
        dist = getattr(model, "distribution", None)
        if type(dist) is not GaussianDistribution:
            return False
        dist.__class__ = cls
        return True
