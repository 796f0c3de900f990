"""Named observation groups whose sizes and noise vectors are computed from their terms.

legged_gym keeps a hand-typed observation size and a hand-built noise vector in step with the layout; here a
group is a list of terms, each with its own scale and noise, so adding a term cannot desynchronise either.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import torch


@dataclass
class ObsTerm:
    """One observation term: a function of the env returning (N, D), its scale and uniform noise half-range."""

    name: str
    fn: Callable[[], torch.Tensor]
    scale: float = 1.0
    noise: float = 0.0  # in the unscaled unit of the term; multiplied by scale like the value


class ObsGroup:
    """Concatenate terms into one (N, D) tensor, adding uniform noise when enabled, and clip."""

    def __init__(self, terms: list[ObsTerm], clip: float, add_noise: bool, noise_level: float = 1.0):
        if not terms:
            raise ValueError("an observation group needs at least one term")
        self.terms = terms
        self.clip = clip
        self.add_noise = add_noise
        self.noise_level = noise_level
        self.slices: dict[str, slice] = {}
        self._noise_vec: torch.Tensor | None = None

    def compute(self) -> torch.Tensor:
        """Return the group's observation (N, D); the first call also fixes the layout and noise vector."""
        parts = [t.fn() * t.scale for t in self.terms]
        if self._noise_vec is None:
            start, noise = 0, []
            for term, part in zip(self.terms, parts):
                width = part.shape[-1]
                self.slices[term.name] = slice(start, start + width)
                noise.append(torch.full((width,), term.noise * term.scale * self.noise_level, device=part.device))
                start += width
            self._noise_vec = torch.cat(noise)
        obs = torch.cat(parts, dim=-1)
        if self.add_noise:
            obs = obs + (2.0 * torch.rand_like(obs) - 1.0) * self._noise_vec
        return torch.clamp(obs, -self.clip, self.clip)

    @property
    def dim(self) -> int:
        """Return the group's width (known after the first ``compute``)."""
        if self._noise_vec is None:
            raise RuntimeError("call compute() once before asking for the group's width")
        return int(self._noise_vec.numel())
