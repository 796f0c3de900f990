"""DAgger under torch.distributed (2 CPU processes, gloo): equal to one process fed the same data."""

import os

import torch
import torch.multiprocessing as mp
from distill_helpers import DummyTunnelEnv, NUM_ACTIONS, NUM_ENVS, small_cfg

from squid.distill import DAgger, build_multi_teacher, make_student, resolve_teachers

BATCH, STEPS = 8, 4


def make_alg(logs, seed):
    """Return a DAgger with the dummy teachers whose student is initialised from ``seed``."""
    obs = DummyTunnelEnv().get_observations()
    teacher = build_multi_teacher(resolve_teachers([os.path.join(logs, "*")], verbose=False), obs, NUM_ACTIONS, "cpu")
    torch.manual_seed(seed)
    student = make_student(small_cfg().student, obs["student"].shape[-1], tuple(obs["depth"].shape[1:]), NUM_ACTIONS)
    return DAgger(student, teacher, NUM_ENVS, small_cfg(), "cpu", seed=seed)


def fixed_batch(alg):
    """Return a mini-batch of chunks shaped as the buffer gives them."""
    g = torch.Generator().manual_seed(7)
    s = alg.student
    return {"proprio": torch.randn(BATCH, STEPS, s.proprio_dim, generator=g),
            "depth": torch.rand(BATCH, STEPS, *s.depth_shape, generator=g).half(),
            "label": torch.randn(BATCH, STEPS, NUM_ACTIONS, generator=g),
            "done": torch.rand(BATCH, STEPS, generator=g) < 0.2,
            "tunnel_class": torch.arange(BATCH).remainder(4).view(-1, 1).expand(BATCH, STEPS).clone(),
            "hidden": torch.randn(BATCH, s.rnn_num_layers, s.rnn_hidden_dim, generator=g)}


def _worker(rank, world, init_file, logs, out):
    torch.distributed.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    try:
        alg = make_alg(logs, seed=rank)  # other initial weights per rank: the broadcast must align them
        alg.broadcast_parameters()
        batch = fixed_batch(alg)
        alg.update_batch({k: v[rank::world] for k, v in batch.items()})  # each rank fits its half
        if rank == 0:
            torch.save(alg.student.state_dict(), out)
    finally:
        torch.distributed.destroy_process_group()


def test_two_ranks_equal_one_process(logs, tmp_path):
    out = str(tmp_path / "rank0.pt")
    mp.spawn(_worker, args=(2, str(tmp_path / "init"), logs, out), nprocs=2, join=True)
    single = make_alg(logs, seed=0)
    single.update_batch(fixed_batch(single))
    distributed = torch.load(out)
    for key, value in single.student.state_dict().items():
        torch.testing.assert_close(distributed[key], value, rtol=1e-5, atol=1e-6)
