"""Fixtures of the CLI smoke tests: train.py with few envs on the CPU, and the smoke tunnel experts."""

import glob
import os
import subprocess
import sys
from types import SimpleNamespace

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SMOKE_ITERATIONS = 10
TINY_GRID = ["env.tunnel.num_rows=2", "env.tunnel.num_cols=1", "env.tunnel.num_blocks=2"]


def train_smoke(task: str, logs: str, num_envs: int = 4, extra=()) -> str:
    """Run train.py for SMOKE_ITERATIONS on the CPU into ``logs``; return the run folder."""
    env = {**os.environ, "SQUID_LOGS_DIR": str(logs)}
    cmd = [sys.executable, "squid/scripts/train.py", f"--task={task}", "--num_envs", str(num_envs), "--device", "cpu",
           "--max_iterations", str(SMOKE_ITERATIONS), *(TINY_GRID if task.startswith("squid_") else []), *extra]
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, f"{' '.join(cmd)} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    runs = sorted(glob.glob(os.path.join(str(logs), task, "*")))
    assert runs, f"no run folder under {logs}/{task}"
    return runs[-1]


@pytest.fixture(scope="session")
def smoke_teachers(tmp_path_factory) -> dict:
    """Train a 10-iteration expert for each tunnel class once per session; return {class: run folder}."""
    logs = tmp_path_factory.mktemp("smoke_logs")
    classes = ("triangle", "circle", "half_circle", "gap")
    return {c: train_smoke(f"squid_{c}", logs) for c in classes}


@pytest.fixture
def smoke():
    """Give tests the smoke-run helper and constants."""
    return SimpleNamespace(train=train_smoke, iterations=SMOKE_ITERATIONS, root=ROOT)
