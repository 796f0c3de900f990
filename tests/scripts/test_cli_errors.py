"""Bad command lines end in one line naming the bad value, with no traceback and a non-zero exit."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("script, argv, message", [
    ("train.py", ["--task=go2_flat", "--num_envs", "-3"], "env.env.num_envs (--num_envs) must be an integer >= 1, got -3"),
    ("train.py", ["--task=squid_circle", "env.tunnel.num_rows=abc"], "'tunnel.num_rows' takes an integer"),
    ("train.py", ["--task=go2_flat", "foo.bar=1"], "overrides must start with 'env.' or 'train.'"),
    ("train.py", ["--task=go2_flat", "env.rewards"], "not of the form key.path=value"),
    ("evaluate.py", ["--policies", "logs/squid_nothing/xyz", "--trials", "1"], "is not a run folder"),
    ("play.py", ["--task=squid_nope"], "unknown task 'squid_nope'"),
])
def test_bad_command_lines_fail_in_one_line(script, argv, message, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "SQUID_TRACEBACK"}
    env["SQUID_LOGS_DIR"] = str(tmp_path)
    out = subprocess.run([sys.executable, str(REPO / "squid" / "scripts" / script), *argv, "--device", "cpu"],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode != 0
    assert message in out.stderr and "Traceback" not in out.stderr, out.stderr[-2000:]
    assert not list(tmp_path.iterdir()), "a failed start must leave nothing in the logs root"
