"""CI smoke runs: 10 PPO iterations of go2_flat and of every tunnel expert on the CPU through train.py.

The tunnel experts trained here (tiny grids, 4 envs) are the teachers of the 10-iteration distillation smoke
in tests/scripts/test_smoke_distill.py, through the session fixture ``smoke_teachers``.
"""

import json
import os
import subprocess
import sys

import pytest
import torch



def test_train_go2_flat_10_iterations(tmp_path, smoke):
    """train.py runs 10 iterations of go2_flat and writes the config and the final checkpoint."""
    run = smoke.train("go2_flat", tmp_path, num_envs=8)
    cfg = json.load(open(os.path.join(run, "config.json")))
    assert cfg["task"] == "go2_flat" and cfg["env_cfg"]["env"]["num_envs"] == 8
    ckpt = torch.load(os.path.join(run, f"model_{smoke.iterations - 1}.pt"), weights_only=False)
    assert ckpt["iter"] == smoke.iterations - 1 and "actor_state_dict" in ckpt


def test_smoke_teachers_exist(smoke_teachers, smoke):
    """Every tunnel class got a 10-iteration expert whose config names that class."""
    assert sorted(smoke_teachers) == ["circle", "gap", "half_circle", "triangle"]
    for cls, run in smoke_teachers.items():
        cfg = json.load(open(os.path.join(run, "config.json")))
        assert cfg["env_cfg"]["tunnel"]["tunnel_classes"] == [cls]
        assert os.path.isfile(os.path.join(run, f"model_{smoke.iterations - 1}.pt"))


def test_unknown_task_is_one_clear_line(tmp_path, smoke):
    """An unknown task name fails with the list of registered tasks."""
    env = {**os.environ, "SQUID_LOGS_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "squid/scripts/train.py", "--task=squid_hexagon", "--device", "cpu"],
                         cwd=smoke.root, env=env, capture_output=True, text=True)
    assert out.returncode != 0
    assert "unknown task 'squid_hexagon'" in out.stderr and "squid_circle" in out.stderr
