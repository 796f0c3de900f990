"""rsl-rl's OnPolicyRunner with atomic checkpoints and the env's resumable state (curriculum) in ``infos``."""

from __future__ import annotations

import os

import torch
from rsl_rl.runners import OnPolicyRunner


def atomic_torch_save(obj, path: str) -> None:
    """Write ``obj`` with torch.save to a temporary file, then rename it over ``path`` (never half-written)."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        torch.save(obj, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


class SquidOnPolicyRunner(OnPolicyRunner):
    """PPO runner whose checkpoints are written atomically and carry ``env.get_state()`` for resuming."""

    def save(self, path: str, infos: dict | None = None) -> None:
        """Save models, optimizer, iteration and env state to ``path`` atomically."""
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        env_state = self.env.get_state() if hasattr(self.env, "get_state") else None
        saved["infos"] = {**(infos or {}), "env_state": env_state}
        atomic_torch_save(saved, path)
        self.logger.save_model(path, self.current_learning_iteration)

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None):
        """Load a checkpoint, and restore the env's saved state when the env supports it."""
        infos = super().load(path, load_cfg=load_cfg, strict=strict, map_location=map_location or self.device)
        env_state = (infos or {}).get("env_state")
        if env_state is not None and hasattr(self.env, "set_state"):
            self.env.set_state(env_state)
        return infos
