"""Helpers shared by the play tests: run play.py headless into an .rrd, and read a recording back."""

from __future__ import annotations

import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_play(args: list[str], logs_root, rrd, timeout: int) -> tuple:
    """Run ``play.py <args> --save=<rrd>`` with SQUID_LOGS_DIR=logs_root; return (rrd, stdout)."""
    cmd = [sys.executable, os.path.join(REPO, "squid", "scripts", "play.py"), *args, f"--save={rrd}"]
    proc = subprocess.run(cmd, env={**os.environ, "SQUID_LOGS_DIR": str(logs_root)}, capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return rrd, proc.stdout


def read_back(path) -> dict:
    """Return {entity path: (is_static, sorted step indices)} of a recording, via rerun's chunk API."""
    from rerun.chunk import RrdReader

    out = {}
    for chunk in RrdReader(str(path)).stream().collect().stream():
        static, steps = out.get(chunk.entity_path, (True, []))
        if not chunk.is_static and "step" in chunk.timeline_names:
            steps = steps + chunk.to_record_batch().column("step").to_pylist()
            static = False
        out[chunk.entity_path] = (static, steps)
    return {k: (s, sorted(v)) for k, (s, v) in out.items()}

