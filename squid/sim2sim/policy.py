"""The committed runs as exported TorchScript policies (what a deployment stack loads), run in numpy loops.

Experts (PPO, ``policy`` group in, actions out) are exported as rsl-rl's runner does
(``torch.jit.script(MLPModel.as_jit())``, play.py's ``<run>/exported/policy.pt``); students (DAgger) as
``squid.distill.export`` does (``torch.jit.trace`` of the CPU copy: (proprio, depth, h_in) -> (actions, h_out)).
An existing ``<run>/exported/policy.pt`` / ``student.pt`` is used as it is; otherwise the export is written to
``export_dir`` (default: a temporary folder), not into the run.
"""

from __future__ import annotations

import glob
import json
import os
import re
import tempfile
import warnings

import numpy as np
import torch


def load_config(run_dir: str) -> dict:
    with open(os.path.join(run_dir, "config.json")) as f:
        return json.load(f)


def latest_checkpoint(run_dir: str) -> str:
    ckpts = glob.glob(os.path.join(run_dir, "model_*.pt"))
    if not ckpts:
        raise FileNotFoundError(f"no model_<it>.pt in {run_dir}")
    return max(ckpts, key=lambda p: int(re.findall(r"model_(\d+)\.pt", p)[0]))


def policy_kind(config: dict) -> str:
    algo = str(config.get("train_cfg", {}).get("algorithm", {}).get("class_name", "PPO"))
    return {"PPO": "ppo", "DAgger": "student"}.get(algo, algo)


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


def _export_expert(config: dict, ckpt: str, out: str) -> str:
    from rsl_rl.models import MLPModel
    from tensordict import TensorDict

    state = torch.load(ckpt, map_location="cpu", weights_only=True)["actor_state_dict"]
    p = config["train_cfg"]["policy"]
    dim = int(state["mlp.0.weight"].shape[1])
    obs = TensorDict({"policy": torch.zeros(1, dim)}, batch_size=[1])
    dist = {"class_name": "GaussianDistribution", "init_std": p["init_noise_std"], "std_type": "scalar"}
    actor = MLPModel(obs, {"actor": ["policy"]}, "actor", int(state["mlp.6.bias"].shape[0]) if "mlp.6.bias" in state
                     else 12, hidden_dims=list(p["actor_hidden_dims"]), activation=p["activation"],
                     obs_normalization=bool(p["obs_normalization"]), distribution_cfg=dist)
    actor.load_state_dict(state)
    actor.eval()
    path = os.path.join(out, "policy.pt")
    torch.jit.script(actor.as_jit()).save(path)
    return path


def _export_student(config: dict, ckpt: str, out: str) -> tuple[str, tuple]:
    from squid.distill.student import StudentPolicy

    tc = config["train_cfg"]
    scfg = dict(tc["student"])
    state = torch.load(ckpt, map_location="cpu", weights_only=True)["student_state_dict"]
    proprio = int(state["rnn.weight_ih_l0"].shape[1]) - int(scfg["depth_latent_dim"])
    d = config["env_cfg"]["depth"]
    student = StudentPolicy(proprio, (1, int(d["height"]), int(d["width"])), 12, **scfg)
    student.load_state_dict(state)
    model = student.export_copy()
    inputs = (torch.zeros(1, proprio), torch.full((1, 1, int(d["height"]), int(d["width"])), 0.5),
              model.initial_hidden(1, "cpu"))
    path = os.path.join(out, "student.pt")
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.jit.trace(model, inputs).save(path)
    return path, (model.rnn_num_layers, 1, model.rnn_hidden_dim)


def load_exported(run_dir: str, export_dir: str | None = None, checkpoint: str | None = None):
    """Return (policy, config) for a run folder: its exported TorchScript, written first if missing."""
    config = load_config(run_dir)
    kind = policy_kind(config)
    if kind not in ("ppo", "student"):
        raise ValueError(f"{run_dir}: policy kind {kind!r} is not supported by sim2sim (experts and students only)")
    ckpt = checkpoint or latest_checkpoint(run_dir)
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
