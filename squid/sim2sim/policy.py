"""The committed runs as exported TorchScript policies (what a deployment stack loads), run in numpy loops.

The networks are rebuilt by ``squid.runs.policy``. Experts (PPO, ``policy`` group in, actions out) are exported
as play exports them (``squid.runs.export.export_ppo``: ``torch.jit.script(MLPModel.as_jit())``, play.py's
``<run>/exported/policy.pt``); students (DAgger) as ``squid.distill.export`` does (``torch.jit.trace`` of the CPU
copy: (proprio, depth, h_in) -> (actions, h_out)).
An existing ``<run>/exported/policy.pt`` / ``student.pt`` is used as it is; otherwise the export is written to
``export_dir`` (default: a temporary folder), not into the run.
"""

from __future__ import annotations

import os
import re
import tempfile
import warnings

import numpy as np
import torch

from squid.runs.config import kind_of, load_run_config
from squid.runs.folders import find_checkpoint


class ExpertPolicy:
    """Flat ``policy`` observation (164,) -> actions (12,)."""

    kind = "ppo"

    def __init__(self, jit_path: str):
        self.path = jit_path
        self.module = torch.jit.load(jit_path, map_location="cpu").eval()

    def reset(self) -> None:
        pass

    def __call__(self, obs: np.ndarray, depth: np.ndarray | None = None) -> np.ndarray:
        with torch.inference_mode():
            return self.module(torch.as_tensor(obs, dtype=torch.float32)[None])[0].numpy().astype(float)


class StudentJitPolicy:
    """``student`` proprioception (45,) and normalised depth (1, H, W) -> actions, carrying the GRU state."""

    kind = "student"

    def __init__(self, jit_path: str, hidden_shape):
        self.path, self.hidden_shape = jit_path, tuple(hidden_shape)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.module = torch.jit.load(jit_path, map_location="cpu").eval()
        self.reset()

    def reset(self) -> None:
        self.h = torch.zeros(self.hidden_shape)

    def __call__(self, obs: np.ndarray, depth: np.ndarray | None = None) -> np.ndarray:
        with torch.inference_mode():
            p = torch.as_tensor(obs, dtype=torch.float32)[None]
            dep = torch.as_tensor(depth, dtype=torch.float32).reshape(1, 1, *depth.shape[-2:])
            a, self.h = self.module(p, dep, self.h)
            return a[0].numpy().astype(float)


def _num_actions(state: dict) -> int:
    """Return the output size of an actor MLP's state dict (its last layer's bias)."""
    last = max((int(m.group(1)), k) for k in state if (m := re.fullmatch(r"mlp\.(\d+)\.bias", k)))[1]
    return int(state[last].shape[0])


def _export_expert(config: dict, ckpt: str, out: str) -> str:
    from tensordict import TensorDict

    from squid.runs.export import export_ppo
    from squid.runs.policy import ppo_actor, read_checkpoint

    state = read_checkpoint(ckpt, "actor_state_dict")["actor_state_dict"]
    obs = TensorDict({"policy": torch.zeros(1, int(state["mlp.0.weight"].shape[1]))}, batch_size=[1])
    actor = ppo_actor(config["train_cfg"], state, obs, _num_actions(state), "cpu", groups=["policy"])
    return export_ppo(actor, out, onnx_name=None)["jit"]


def _export_student(config: dict, ckpt: str, out: str) -> tuple[str, tuple]:
    from squid.runs.policy import read_checkpoint, student_policy

    state = read_checkpoint(ckpt, "student_state_dict")["student_state_dict"]
    d = config["env_cfg"]["depth"]
    shape = (1, int(d["height"]), int(d["width"]))
    model = student_policy(config["train_cfg"], state, shape, 12, "cpu").export_copy()
    inputs = (torch.zeros(1, model.proprio_dim), torch.full((1, *shape), 0.5), model.initial_hidden(1, "cpu"))
    path = os.path.join(out, "student.pt")
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.jit.trace(model, inputs).save(path)
    return path, (model.rnn_num_layers, 1, model.rnn_hidden_dim)


def load_exported(run_dir: str, export_dir: str | None = None, checkpoint: str | None = None):
    """Return (policy, config) for a run folder: its exported TorchScript, written first if missing."""
    config = load_run_config(run_dir)
    kind = kind_of(config)
    if kind not in ("ppo", "student"):
        raise ValueError(f"{run_dir}: policy kind {kind!r} is not supported by sim2sim (experts and students only)")
    ckpt = checkpoint or find_checkpoint(run_dir)
    committed = os.path.join(run_dir, "exported", "policy.pt" if kind == "ppo" else "student.pt")
    out = export_dir or tempfile.mkdtemp(prefix="sim2sim_export_")
    os.makedirs(out, exist_ok=True)
    if kind == "ppo":
        path = committed if os.path.isfile(committed) and checkpoint is None else _export_expert(config, ckpt, out)
        return ExpertPolicy(path), config
    path, hidden = _export_student(config, ckpt, out)  # the hidden shape comes from the checkpoint
    if os.path.isfile(committed) and checkpoint is None:
        path = committed
    return StudentJitPolicy(path, hidden), config
