"""squid/scripts/distill.py end to end on the real tunnel env (runs once squid_mixed and four experts exist)."""

import os
import shlex
import subprocess
import sys

import pytest

from squid import logs_dir
from squid.distill import TeacherError, resolve_teachers
from squid.envs import task_registry

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SMALL = ["train.runner.num_steps_per_env=8", "train.buffer.chunk_length=4", "train.buffer.capacity=64",
         "train.algorithm.mini_batch_chunks=8", "train.algorithm.num_mini_batches=1",
         "train.algorithm.gradient_length=4"]


def test_distill_script_smoke(tmp_path):
    if "squid_mixed" not in task_registry.names:
        pytest.skip("task squid_mixed is not registered yet (the tunnel tasks are not merged)")
    teachers = os.environ.get("SQUID_DISTILL_TEACHERS", os.path.join(logs_dir(), "*"))  # e.g. smoke experts
    try:
        resolve_teachers([teachers], verbose=False)
    except TeacherError as exc:
        pytest.skip(f"no expert for every tunnel class in {teachers}: {exc}")
    extra = shlex.split(os.environ.get("SQUID_DISTILL_SMOKE_ARGS", ""))  # e.g. the env override enabling depth
    cmd = [sys.executable, os.path.join(REPO, "squid", "scripts", "distill.py"), "--task", "squid_mixed",
           "--num_envs", "4", "--max_iterations", "2", "--device", "cpu", "--teachers", teachers, *SMALL, *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "SQUID_LOGS_DIR": str(tmp_path)}, cwd=REPO)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    runs = os.listdir(tmp_path / "squid_student")
    assert len(runs) == 1
    run = tmp_path / "squid_student" / runs[0]
    assert {"config.json", "model_0.pt", "model_1.pt"} <= set(os.listdir(run))
    assert {"student.pt", "student.onnx"} <= set(os.listdir(run / "exported"))
