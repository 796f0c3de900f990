"""Tunnel curriculum: one function of progress along the course centreline (legged_gym's terrain levels)."""

from __future__ import annotations

import torch


def update_levels(levels: torch.Tensor, passed: torch.Tensor, progress: torch.Tensor, num_levels: int,
                  demote_below: float = 0.5) -> torch.Tensor:
    """Return new rows: +1 for envs that passed their course, -1 for those that covered < ``demote_below``.

    ``progress`` is the fraction of the course length covered (0..1). Envs that pass the hardest row are sent
    to a random row so that the top of the curriculum keeps being revisited (legged_gym does the same).
    """
    up = passed
    down = ~passed & (progress < demote_below)
    new = levels + up.long() - down.long()
    wrapped = torch.randint_like(levels, 0, num_levels)
    new = torch.where(new >= num_levels, wrapped, new)
    return torch.clamp(new, min=0)
