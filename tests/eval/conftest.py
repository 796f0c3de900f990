"""A tiny PPO run of squid_circle (2 envs, 1 iteration, CPU), trained once per session for the evaluation tests."""

import os
import subprocess
import sys

import pytest

from squid import SQUID_ROOT_DIR


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """Return the run folder of a 1-iteration squid_circle PPO run written under a temporary logs root."""
    logs = tmp_path_factory.mktemp("logs")
    cmd = [sys.executable, "squid/scripts/train.py", "--task=squid_circle", "--num_envs", "2", "--device", "cpu",
           "--max_iterations", "1", "env.tunnel.num_rows=2", "env.tunnel.num_cols=1", "env.tunnel.num_blocks=2"]
    proc = subprocess.run(cmd, cwd=SQUID_ROOT_DIR, env={**os.environ, "SQUID_LOGS_DIR": str(logs)},
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    runs = sorted((logs / "squid_circle").iterdir())
    assert len(runs) == 1 and (runs[0] / "model_0.pt").is_file()
    return str(runs[0])
