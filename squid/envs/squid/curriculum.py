"""Tunnel curriculum: one function of progress along the course centreline (legged_gym's terrain levels)."""

from __future__ import annotations

import torch


def update_levels(levels: torch.Tensor, passed: torch.Tensor, progress: torch.Tensor, num_levels: int,
                  demote_below: float = 0.5, wrap_min: int = 0) -> torch.Tensor:
    """Return new rows: +1 for envs that passed their course, -1 for those that covered < ``demote_below``.

    ``progress`` is the fraction of the course length covered (0..1). Envs that pass the hardest row are sent
    to a random row in ``[wrap_min, num_levels)`` so that the curriculum keeps being revisited (legged_gym: any
    row, ``wrap_min = 0``). A higher ``wrap_min`` keeps more of the experience at the frontier: an env sent to
    row r climbs back in ``num_levels - 1 - r`` passed episodes, and failures past ``demote_below`` stay put.
    """
    if not 0 <= int(wrap_min) < num_levels:
        raise ValueError(f"wrap_min={wrap_min!r} is outside the allowed range [0, {num_levels - 1}] (num_levels - 1)")
    up = passed
    down = ~passed & (progress < demote_below)
    new = levels + up.long() - down.long()
    wrapped = torch.randint_like(levels, int(wrap_min), num_levels)
    new = torch.where(new >= num_levels, wrapped, new)
    return torch.clamp(new, min=0)
