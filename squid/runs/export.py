"""Export a run's policy (TorchScript and ONNX) into ``<run>/exported/`` and check the files against PyTorch.

Experts: ``policy.pt`` / ``policy.onnx``, flat observation in, actions out (as rsl-rl's runner exports them).
Students: ``squid.distill.export.export_student``'s ``student.pt`` / ``student.onnx`` / ``export.json``,
(proprio, depth, h_in) -> (actions, h_out), checked there over a 50-step random sequence and here on the env's
own observations.
"""

from __future__ import annotations

import os

import numpy as np
import torch

from squid.runs.policy import StudentActor

EXPORT_DIR = "exported"
EXPORT_ATOL = 1e-4  # [action units] largest |exported - PyTorch| accepted by check_export


def export_ppo(model, out: str, jit_name: str = "policy.pt", onnx_name: str | None = "policy.onnx") -> dict:
    """Write a PPO actor (``MLPModel``) as TorchScript (scripted) and ONNX (opset 18) into ``out``; return paths."""
    os.makedirs(out, exist_ok=True)
    paths = {"jit": os.path.join(out, jit_name)}
    jit_model = model.as_jit().to("cpu")
    torch.jit.script(jit_model).save(paths["jit"])
    if onnx_name:
        paths["onnx"] = os.path.join(out, onnx_name)
        onnx_model = model.as_onnx(verbose=False).to("cpu").eval()
        torch.onnx.export(onnx_model, onnx_model.get_dummy_inputs(), paths["onnx"], export_params=True,
                          opset_version=18, verbose=False, input_names=onnx_model.input_names,
                          output_names=onnx_model.output_names)
    return paths


def export_policy(actor, run_dir: str) -> dict[str, str]:
    """Export an actor of ``squid.runs.policy.load_actor`` into ``<run_dir>/exported/``; return the two paths."""
    out = os.path.join(run_dir, EXPORT_DIR)
    if isinstance(actor, StudentActor):
        from squid.distill.export import export_student

        report = export_student(actor.student, out)
        return {"jit": report["torchscript"], "onnx": report["onnx"]}
    return export_ppo(actor.model, out)


def check_export(actor, paths: dict[str, str], obs, atol: float = EXPORT_ATOL, num_steps: int = 3) -> dict:
    """Run the exported files on the env's ``obs`` and return max |exported - PyTorch| per format; raise beyond
    ``atol``. A student steps ``num_steps`` times per env row (a batch of 1, the export's fixed batch), carrying
    its GRU state, so the state path is checked on real depth images too."""
    errors = _student_errors(actor, paths, obs, num_steps) if isinstance(actor, StudentActor) else \
        _ppo_errors(actor, paths, obs)
    bad = {k: v for k, v in errors.items() if not v <= atol}
    if bad:
        raise RuntimeError(f"exported policy differs from the PyTorch policy by {bad} (atol {atol}): {paths}")
    return errors


def _ppo_errors(actor, paths: dict[str, str], obs) -> dict[str, float]:
    """Return max |exported - PyTorch| of a PPO actor's TorchScript and ONNX files on ``obs``."""
    import onnx
    from onnx.reference import ReferenceEvaluator

    with torch.inference_mode():
        expected = actor(obs).detach().cpu().numpy()
        x = torch.cat([obs[g] for g in actor.obs_groups], dim=-1).detach().cpu()
    jit = torch.jit.load(paths["jit"], map_location="cpu")
    with torch.inference_mode():
        got_jit = jit(x).numpy()
    session = ReferenceEvaluator(onnx.load(paths["onnx"]))  # onnxruntime is not a dependency
    # one row at a time: the export traces a batch of 1, which may be a fixed dimension of the graph
    got_onnx = np.concatenate([session.run(None, {"obs": x[i:i + 1].numpy()})[0] for i in range(x.shape[0])])
    return {"jit": float(np.abs(got_jit - expected).max()), "onnx": float(np.abs(got_onnx - expected).max())}


def _student_errors(actor: StudentActor, paths: dict[str, str], obs, num_steps: int) -> dict[str, float]:
    """Return max |exported - PyTorch| of a student's files, each env row stepped ``num_steps`` times."""
    from squid.distill.export import export_errors

    proprio, depth = (t.detach().cpu().float() for t in actor.inputs(obs))
    rows = [[(proprio[i:i + 1], depth[i:i + 1])] * int(num_steps) for i in range(proprio.shape[0])]
    return export_errors(actor.student, paths["jit"], paths["onnx"], rows)
