"""An env's exact state, for a resume that continues bit for bit: every tensor it holds, counters, the physics.

A resumed run rebuilds its env from ``config.json`` and respawns every robot; continuing as if never stopped
needs what the envs were doing (robot poses and velocities, episode lengths, commands, last actions, contact
history, episode sums, observations, MuJoCo's warm start) and the random generators. The env's tensors are
taken wholesale rather than from a hand-kept list, so that a buffer added later cannot be forgotten; constants
come along (a few per env), which is why a state is only restored onto an env built from the same config.
"""

from __future__ import annotations

import hashlib
import json

import torch
from tensordict import TensorDict


def config_fingerprint(cfg) -> str:
    """Return a hash of the env config: an exact state fits only an env built from the same one."""
    from squid.utils.config import class_to_dict

    return hashlib.sha256(json.dumps(class_to_dict(cfg), sort_keys=True, default=str).encode()).hexdigest()


def tensors_of(obj) -> dict:
    """Return CPU copies of an object's tensor attributes, dicts of tensors and TensorDicts (by attribute name)."""
    out = {}
    for name, value in vars(obj).items():
        if isinstance(value, torch.Tensor):
            out[name] = value.detach().clone().cpu()
        elif isinstance(value, TensorDict):
            out[name] = {k: v.detach().clone().cpu() for k, v in value.items()}
        elif isinstance(value, dict) and value and all(isinstance(v, torch.Tensor) for v in value.values()):
            out[name] = {k: v.detach().clone().cpu() for k, v in value.items()}
    return out


def load_tensors(obj, saved: dict, where: str) -> None:
    """Write ``tensors_of``'s copies back into ``obj`` in place (views, e.g. of Warp arrays, stay bound).

    Call under ``torch.inference_mode()``: buffers written during a rollout are inference tensors.
    """
    for name, value in saved.items():
        current = getattr(obj, name, None)
        if isinstance(current, TensorDict):
            setattr(obj, name, TensorDict({k: v.to(current.device) for k, v in value.items()},
                                          batch_size=current.batch_size, device=current.device))
        elif isinstance(current, dict):
            for k, v in value.items():
                if isinstance(current.get(k), torch.Tensor) and current[k].shape == v.shape:
                    current[k].copy_(v)
                else:
                    current[k] = v.to(next(iter(current.values())).device if current else "cpu")
        elif isinstance(current, torch.Tensor):
            if current.shape != value.shape:
                raise ValueError(f"{where}.{name}: the saved state has shape {tuple(value.shape)}, the env "
                                 f"{tuple(current.shape)}")
            current.copy_(value)
