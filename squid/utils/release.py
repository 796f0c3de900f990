"""Shrink checkpoints for committing: drop optimizer state and the envs' exact state, keep models, iteration
and infos (curriculum state, generator states).

    python -m squid.utils.release logs/squid_circle/<run>/model_245.pt [more.pt ...]

A PPO checkpoint is about a third model, two thirds Adam moments; play, evaluation, distillation teachers and
export need only the models, and a resume from a release checkpoint restarts Adam (squid.rl.runner.SquidOnPolicyRunner.load,
DAgger.load). The file is rewritten atomically in place.
"""

from __future__ import annotations

import argparse
import os

import torch

from squid.utils.checkpoint import atomic_torch_save


def release_checkpoint(path: str) -> tuple[int, int]:
    """Rewrite ``path`` without its optimizer state; return (bytes before, bytes after)."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"no checkpoint at {path}")
    before = os.path.getsize(path)
    saved = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(saved, dict) or not any(k.endswith("state_dict") for k in saved):
        raise ValueError(f"{path} is not a training checkpoint (no *_state_dict entries)")
    kept = {k: v for k, v in saved.items() if "optimizer" not in k}
    if isinstance(kept.get("infos"), dict):  # the envs' exact state serves a resume on the same machine, not a release
        kept["infos"] = {k: v for k, v in kept["infos"].items() if not k.startswith("exact_")}
    atomic_torch_save(kept, path)
    return before, os.path.getsize(path)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description="Drop optimizer state from checkpoints (in place) for committing.")
    p.add_argument("paths", nargs="+")
    for path in p.parse_args().paths:
        before, after = release_checkpoint(path)
        print(f"{path}: {before / 1e6:.1f} MB -> {after / 1e6:.1f} MB")
