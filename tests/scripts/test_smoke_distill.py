"""CI smoke run: 10 DAgger iterations of the depth student on the CPU from the 10-iteration smoke experts."""

import json
import os
import subprocess
import sys

SMALL = ["train.runner.num_steps_per_env=8", "train.buffer.chunk_length=4", "train.buffer.capacity=64",
         "train.algorithm.mini_batch_chunks=8", "train.algorithm.num_mini_batches=1",
         "train.algorithm.gradient_length=4", "env.tunnel.num_rows=2", "env.tunnel.num_cols=4",
         "env.tunnel.num_blocks=2"]


def test_distill_10_iterations_from_smoke_teachers(smoke_teachers, smoke, tmp_path):
    """distill.py runs 10 iterations with one teacher per class, writes checkpoints and the exported student."""
    cmd = [sys.executable, "squid/scripts/distill.py", "--task", "squid_mixed", "--num_envs", "4", "--device", "cpu",
           "--max_iterations", str(smoke.iterations), "--teachers", *smoke_teachers.values(), *SMALL]
    out = subprocess.run(cmd, cwd=smoke.root, env={**os.environ, "SQUID_LOGS_DIR": str(tmp_path)},
                         capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    (run,) = os.listdir(tmp_path / "squid_student")
    run = tmp_path / "squid_student" / run
    assert f"model_{smoke.iterations - 1}.pt" in os.listdir(run)
    assert {"student.pt", "student.onnx"} <= set(os.listdir(run / "exported"))
    teachers = json.load(open(run / "config.json"))["train_cfg"]["runner"]["teachers"]
    assert len(teachers) == 4
