"""Table IV's expert ablations as tasks: ``squid_<class>_<ablation>`` and ``squid_experts_<ablation>`` are the
class's task with one switch, write their own experiments, and ``squid_experts_two_layer_map`` trains one
ablation expert per class whose actor reads the 216-value floor + ceiling scan."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import torch

from legged_gym_style_configs.squid import tunnel_config as tc
from squid.envs import task_registry
from squid.utils.config import class_to_dict

CLASSES = ["triangle", "circle", "half_circle", "gap"]
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


def _diff(a: dict, b: dict, path: str = "") -> dict:
    """Return {dotted path: (a, b)} where two nested config dicts differ."""
    out = {}
    for k in sorted(set(a) | set(b)):
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict):
            out.update(_diff(va, vb, f"{path}{k}."))
        elif va != vb:
            out[f"{path}{k}"] = (va, vb)
    return out


@pytest.mark.parametrize("name", CLASSES + ["experts"])
def test_each_ablation_task_is_its_base_task_with_one_switch(name):
    base_env, base_train = (class_to_dict(c) for c in task_registry.get_cfgs(f"squid_{name}"))
    expected = {
        "two_layer_map": {"height_scan.ceiling_layer": (False, True)},
        "no_procedural_generation": {
            "tunnel.num_cols": (base_env["tunnel"]["num_cols"], len(base_env["tunnel"]["tunnel_classes"])),
            "tunnel.seed": (base_env["tunnel"]["seed"], tc.FIXED_COURSE_SEED)},
    }
    for ablation, changes in expected.items():
        task = f"squid_{name}_{ablation}"
        env, train = (class_to_dict(c) for c in task_registry.get_cfgs(task))
        assert _diff(base_env, env) == changes, task
        assert _diff(base_train, train) == {"runner.experiment_name": (f"squid_{name}", task)}, task


def test_squid_experts_two_layer_map_trains_one_ablation_expert_per_class(tmp_path):
    cmd = [sys.executable, os.path.join(REPO, "squid", "scripts", "train.py"), "--task=squid_experts_two_layer_map",
           "--num_envs", "8", "--device", "cpu", "--max_iterations", "1", "env.tunnel.num_rows=2",
           "env.tunnel.num_cols=4", "env.tunnel.num_blocks=2", "train.runner.num_steps_per_env=4"]
    out = subprocess.run(cmd, cwd=REPO, env={**os.environ, "SQUID_LOGS_DIR": str(tmp_path)}, capture_output=True,
                         text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert sorted(os.listdir(tmp_path)) == sorted(f"squid_{c}_two_layer_map" for c in CLASSES)
    for c in CLASSES:
        (run,) = os.listdir(tmp_path / f"squid_{c}_two_layer_map")
        folder = tmp_path / f"squid_{c}_two_layer_map" / run
        cfg = json.load(open(folder / "config.json"))
        assert cfg["task"] == f"squid_{c}_two_layer_map" and cfg["env_cfg"]["tunnel"]["tunnel_classes"] == [c]
        assert cfg["env_cfg"]["height_scan"]["ceiling_layer"] is True
        (checkpoint,) = [f for f in os.listdir(folder) if f.startswith("model_")]
        actor = torch.load(folder / checkpoint, map_location="cpu", weights_only=False)["actor_state_dict"]
        # the expert's 164 inputs with the ceiling layer's 108 more (12 x 9 points)
        assert actor["mlp.0.weight"].shape[1] == 164 + 108
