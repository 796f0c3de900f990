"""DAgger's mixing probability beta: the chance that the teacher's action is executed instead of the student's."""

from __future__ import annotations

import math

BETA_SCHEDULES = ("constant", "linear", "exponential", "error")


class BetaSchedule:
    """Return beta for a DAgger iteration: constant, linear to ``final`` or exponential towards ``final``.

    - constant: ``initial`` at every iteration;
    - linear: ``initial`` at iteration 0, ``final`` from ``decay_iterations`` on;
    - exponential: ``final + (initial - final) * decay_rate ** iteration``;
    - error: tied to the student's on-policy action error, not to the iteration count. Beta starts at
      ``initial``; after each iteration ``observe(error)`` multiplies it by ``decay_rate`` when the error is at
      most ``error_threshold`` and by ``slow_decay_rate`` otherwise, never below ``final``. The fixed exponential
      handed control to a student whose action error was still 0.3 (2026-12-13) and its success collapsed.
    Ross et al. (2011) start with beta = 1 (the first dataset comes from the experts) and let it decay.
    """

    def __init__(self, schedule: str = "exponential", initial: float = 1.0, final: float = 0.0,
                 decay_iterations: int = 100, decay_rate: float = 0.95, error_threshold: float = 0.2,
                 slow_decay_rate: float = 1.0) -> None:
        if schedule not in BETA_SCHEDULES:
            raise ValueError(f"beta schedule must be one of {BETA_SCHEDULES}, got {schedule!r}")
        for name, value in (("initial", initial), ("final", final)):
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"beta {name} must lie in [0, 1], got {value}")
        if schedule == "linear" and decay_iterations <= 0:
            raise ValueError(f"linear beta needs decay_iterations > 0, got {decay_iterations}")
        if schedule in ("exponential", "error") and not 0.0 <= decay_rate <= 1.0:
            raise ValueError(f"{schedule} beta needs 0 <= decay_rate <= 1, got {decay_rate}")
        if schedule == "error" and not 0.0 <= slow_decay_rate <= 1.0:
            raise ValueError(f"error beta needs 0 <= slow_decay_rate <= 1, got {slow_decay_rate}")
        if schedule == "error" and not error_threshold > 0.0:
            raise ValueError(f"error beta needs error_threshold > 0, got {error_threshold}")
        self.schedule, self.initial, self.final = schedule, float(initial), float(final)
        self.decay_iterations, self.decay_rate = int(decay_iterations), float(decay_rate)
        self.error_threshold, self.slow_decay_rate = float(error_threshold), float(slow_decay_rate)
        self.value = self.initial  # the "error" schedule's current beta (its state, saved in checkpoints)

    @classmethod
    def from_cfg(cls, cfg) -> "BetaSchedule":
        """Build the schedule from a config object with the constructor's fields as attributes."""
        return cls(cfg.schedule, cfg.initial, cfg.final, cfg.decay_iterations, cfg.decay_rate,
                   getattr(cfg, "error_threshold", 0.2), getattr(cfg, "slow_decay_rate", 1.0))

    def observe(self, action_error: float) -> None:
        """Feed the last iteration's on-policy action error (the "error" schedule decays on it; others ignore it)."""
        if self.schedule != "error":
            return
        rate = self.decay_rate if float(action_error) <= self.error_threshold else self.slow_decay_rate
        self.value = max(self.final, self.value * rate)

    def state_dict(self) -> dict:
        """Return the schedule's state (only the "error" schedule has one)."""
        return {"value": self.value}

    def load_state_dict(self, state: dict) -> None:
        """Restore ``state_dict()``'s state."""
        self.value = float(state["value"])

    def __call__(self, iteration: int) -> float:
        """Return beta in [0, 1] at ``iteration`` (0-based)."""
        it = max(int(iteration), 0)
        if self.schedule == "error":
            return self.value
        if self.schedule == "constant":
            return self.initial
        if self.schedule == "linear":
            frac = min(it / self.decay_iterations, 1.0)
            return self.initial + (self.final - self.initial) * frac
        return self.final + (self.initial - self.final) * math.pow(self.decay_rate, it)
