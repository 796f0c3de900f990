"""Checkpoint files: written atomically, so that a crash or a full disk never leaves a half-written one."""

from __future__ import annotations

import os

import torch


def atomic_torch_save(obj, path: str) -> None:
    """Write ``obj`` with torch.save to a temporary file, then rename it over ``path`` (never half-written)."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        torch.save(obj, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
