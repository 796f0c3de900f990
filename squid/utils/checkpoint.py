"""Checkpoint files: written atomically (a crash or a full disk never leaves a half-written one), and the
random-number generators' states they carry for an exact resume."""

from __future__ import annotations

import os
import warnings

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


# ------------------------------------------------------------------------------------------------ RNG states
def states_on_cpu(states):
    """Return ``states`` (nested dicts, lists and tuples) with every tensor on the CPU.

    Generator states are restored only from CPU byte tensors, and a checkpoint read with ``map_location="cuda"``
    holds them on the GPU (every resume of a CPU-trained checkpoint on the GPU stopped there, 2026-12-21).
    """
    if isinstance(states, torch.Tensor):
        return states.cpu()
    if isinstance(states, dict):
        return {k: states_on_cpu(v) for k, v in states.items()}
    if isinstance(states, (list, tuple)):
        return type(states)(states_on_cpu(v) for v in states)
    return states


def rng_states() -> dict:
    """Return the global generators' states: torch (CPU and every CUDA device), numpy's legacy global, python's.

    Values are tensors, ints and tuples only, so ``torch.load(weights_only=True)`` reads them back.
    """
    import random

    import numpy as np

    legacy = np.random.get_state(legacy=False)
    legacy["state"]["key"] = torch.from_numpy(legacy["state"]["key"].astype(np.int64))
    states = {"torch": torch.get_rng_state(), "numpy": legacy, "python": random.getstate()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        states["cuda"] = torch.cuda.get_rng_state_all()
    return states


def set_rng_states(states: dict) -> None:
    """Restore what ``rng_states`` returned (CUDA only onto as many devices as were saved)."""
    import random

    import numpy as np

    torch.set_rng_state(states["torch"])
    legacy = {**states["numpy"], "state": {**states["numpy"]["state"]}}
    legacy["state"]["key"] = legacy["state"]["key"].numpy().astype(np.uint32)
    np.random.set_state(legacy)
    random.setstate(tuple(tuple(x) if isinstance(x, list) else x for x in states["python"]))
    cuda = states.get("cuda")
    if cuda and torch.cuda.is_available() and torch.cuda.device_count() == len(cuda):
        torch.cuda.set_rng_state_all(cuda)


def generator_state(generator) -> dict:
    """Return a numpy ``Generator``'s or a ``torch.Generator``'s state in a form ``weights_only`` loads."""
    if isinstance(generator, torch.Generator):
        return {"torch": generator.get_state()}
    return {"numpy": generator.bit_generator.state}


def set_generator_state(generator, state: dict, name: str = "a") -> bool:
    """Restore what ``generator_state`` returned into ``generator``; return whether it was restored.

    A torch generator's state is its device's: a CPU generator's (Mersenne Twister, 5056 bytes) and a CUDA
    generator's (Philox seed and offset, 16 bytes) do not convert. A run resumed on another kind of device than
    it was saved on (a GPU-trained student resumed on the CPU) keeps this generator as seeded and says so,
    instead of stopping the resume.
    """
    if isinstance(generator, torch.Generator):
        return restore_torch_generator(generator, state["torch"], name)
    generator.bit_generator.state = state["numpy"]
    return True


def restore_torch_generator(generator: torch.Generator, state: torch.Tensor, name: str = "a") -> bool:
    """Set ``generator`` to ``state`` if the state is of its device's kind; else warn, keep it, return False."""
    own = generator.get_state()  # a CPU byte tensor, as ``state`` (``states_on_cpu`` on resume)
    if state.numel() != own.numel():
        warnings.warn(f"{name} generator's saved state ({state.numel()} bytes) is not a {generator.device.type} "
                      f"generator's ({own.numel()} bytes): saved on another kind of device, it keeps its seed",
                      RuntimeWarning, stacklevel=3)
        return False
    generator.set_state(state)
    return True
