"""The generator states a checkpoint saves restore the same random streams, wherever the checkpoint was loaded."""

import io
import random

import numpy as np
import pytest
import torch

from squid.utils.checkpoint import generator_state, rng_states, set_generator_state, set_rng_states, states_on_cpu


def _draws() -> tuple:
    """One draw from each global generator that ``rng_states`` covers."""
    return float(torch.rand(1)), float(np.random.rand()), random.random()


def _through_file(state: dict, map_location=None) -> dict:
    """Save and load ``state`` as a checkpoint does (``weights_only``)."""
    buf = io.BytesIO()
    torch.save(state, buf)
    buf.seek(0)
    return torch.load(buf, map_location=map_location, weights_only=True)


def test_global_states_round_trip_through_a_checkpoint():
    saved = _through_file(rng_states())
    expected = _draws()
    _draws()  # move every stream on
    set_rng_states(saved)
    assert _draws() == expected


def test_generator_states_round_trip_through_a_checkpoint():
    g, rng = torch.Generator().manual_seed(3), np.random.default_rng(3)
    saved = _through_file({"torch": generator_state(g), "numpy": generator_state(rng)})
    expected = (torch.rand(4, generator=g), rng.random(4))
    set_generator_state(g, saved["torch"])
    set_generator_state(rng, saved["numpy"])
    assert torch.equal(torch.rand(4, generator=g), expected[0])
    assert np.array_equal(rng.random(4), expected[1])


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_states_of_a_checkpoint_loaded_onto_the_gpu_restore():
    """A CPU run's checkpoint resumed on the GPU is loaded with map_location="cuda": its byte-tensor states land
    on the GPU, and torch's set_state takes CPU byte tensors only (the resumes of 2026-12-21 stopped there);
    the runner's resume passes them through ``states_on_cpu`` first."""
    g = torch.Generator().manual_seed(5)
    loaded = _through_file({"global": rng_states(), "g": generator_state(g)}, map_location="cuda")
    assert loaded["global"]["torch"].is_cuda
    saved = states_on_cpu(loaded)
    expected = (_draws(), torch.rand(2, generator=g))
    set_rng_states(saved["global"])
    set_generator_state(g, saved["g"])
    assert _draws() == expected[0]
    assert torch.equal(torch.rand(2, generator=g), expected[1])


def test_states_on_cpu_keeps_the_tree():
    """Dicts, lists, tuples and non-tensor leaves come back as they were (python's random state is a tuple)."""
    states = {"a": torch.arange(3), "b": [torch.ones(2), 4], "c": (1, (2, 3)), "d": None}
    out = states_on_cpu(states)
    assert set(out) == set(states) and isinstance(out["b"], list) and out["c"] == (1, (2, 3)) and out["d"] is None
    assert torch.equal(out["a"], states["a"]) and torch.equal(out["b"][0], states["b"][0]) and out["b"][1] == 4


def test_a_generator_state_of_another_device_kind_keeps_the_seed_and_warns():
    # a CUDA generator's state is 16 bytes (Philox seed and offset); a GPU-trained student resumed on the CPU
    # carried them into CPU generators and the resume stopped (2026-12-22)
    cuda_like = {"torch": torch.tensor([7, 0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0], dtype=torch.uint8)}
    gen = torch.Generator().manual_seed(11)
    with pytest.warns(RuntimeWarning, match=r"depth augmentation generator's saved state \(16 bytes\) is not a cpu"):
        assert set_generator_state(gen, cuda_like, "the depth augmentation") is False
    assert torch.equal(torch.rand(4, generator=gen), torch.rand(4, generator=torch.Generator().manual_seed(11)))
    same = generator_state(torch.Generator().manual_seed(5))
    assert set_generator_state(gen, same) is True
    assert torch.equal(torch.rand(4, generator=gen), torch.rand(4, generator=torch.Generator().manual_seed(5)))
