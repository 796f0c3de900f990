"""DAgger's mixing probability beta: the chance that the teacher's action is executed instead of the student's."""

from __future__ import annotations

import math

BETA_SCHEDULES = ("constant", "linear", "exponential")


class BetaSchedule:
    """Return beta for a DAgger iteration: constant, linear to ``final`` or exponential towards ``final``.

    - constant: ``initial`` at every iteration;
    - linear: ``initial`` at iteration 0, ``final`` from ``decay_iterations`` on;
    - exponential: ``final + (initial - final) * decay_rate ** iteration``.
    Ross et al. (2011) start with beta = 1 (the first dataset comes from the experts) and let it decay.
    """

    def __init__(self, schedule: str = "exponential", initial: float = 1.0, final: float = 0.0,
                 decay_iterations: int = 100, decay_rate: float = 0.95) -> None:
        if schedule not in BETA_SCHEDULES:
            raise ValueError(f"beta schedule must be one of {BETA_SCHEDULES}, got {schedule!r}")
        for name, value in (("initial", initial), ("final", final)):
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"beta {name} must lie in [0, 1], got {value}")
        if schedule == "linear" and decay_iterations <= 0:
            raise ValueError(f"linear beta needs decay_iterations > 0, got {decay_iterations}")
        if schedule == "exponential" and not 0.0 <= decay_rate <= 1.0:
            raise ValueError(f"exponential beta needs 0 <= decay_rate <= 1, got {decay_rate}")
        self.schedule, self.initial, self.final = schedule, float(initial), float(final)
        self.decay_iterations, self.decay_rate = int(decay_iterations), float(decay_rate)

    @classmethod
    def from_cfg(cls, cfg) -> "BetaSchedule":
        """Build the schedule from a config object with the constructor's fields as attributes."""
        return cls(cfg.schedule, cfg.initial, cfg.final, cfg.decay_iterations, cfg.decay_rate)

    def __call__(self, iteration: int) -> float:
        """Return beta in [0, 1] at ``iteration`` (0-based)."""
        it = max(int(iteration), 0)
        if self.schedule == "constant":
            return self.initial
        if self.schedule == "linear":
            frac = min(it / self.decay_iterations, 1.0)
            return self.initial + (self.final - self.initial) * frac
        return self.final + (self.initial - self.final) * math.pow(self.decay_rate, it)
