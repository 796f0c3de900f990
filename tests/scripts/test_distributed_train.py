"""train.py --distributed under torchrun with 2 CPU processes (gloo): one run folder, identical weights on ranks."""

import os
import socket
import subprocess
import sys

import torch


def test_two_rank_ppo_writes_one_run_and_keeps_ranks_in_sync(tmp_path, smoke):
    """Rank 0 alone writes the run; after training both ranks hold the same actor (all-reduced gradients).

    Once aborted (rank 1 SIGABRT at exit) before the process group was torn down at the end of training; since
    then 30 of 30 runs in a row passed beside a CPU hog (2026-12-17, docs/MULTI_GPU.md).
    """
    dump = tmp_path / "dump"
    dump.mkdir()
    # a free port, not a fixed one: two suites on one machine collided on 29533 ("address already in use")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node=2", f"--master_port={port}",
           "tests/scripts/distributed_train_probe.py", str(dump), "--task=go2_flat", "--distributed", "--device", "cpu",
           "--num_envs", "4", "--max_iterations", "2"]
    out = subprocess.run(cmd, cwd=smoke.root, env={**os.environ, "SQUID_LOGS_DIR": str(tmp_path / "logs")},
                         capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    runs = os.listdir(tmp_path / "logs" / "go2_flat")
    assert len(runs) == 1, f"only rank 0 may create a run folder, got {runs}"
    assert {"model_0.pt", "model_1.pt", "config.json"} <= set(os.listdir(tmp_path / "logs" / "go2_flat" / runs[0]))
    w0, w1 = (torch.load(dump / f"actor_rank{r}.pt") for r in (0, 1))
    for k in w0:
        torch.testing.assert_close(w0[k], w1[k], msg=f"ranks disagree on {k}")
    seeds = {int(open(dump / f"seed_rank{r}.txt").read()) for r in (0, 1)}
    assert len(seeds) == 2, "each rank must draw its own envs (seed + rank)"
