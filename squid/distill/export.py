"""Export the student for deployment (TorchScript and ONNX, GRU state as explicit input/output) and check it."""

from __future__ import annotations

import json
import os
import warnings

import numpy as np
import torch

from squid.distill.student import StudentPolicy

INPUT_NAMES = ["proprio", "depth", "h_in"]
OUTPUT_NAMES = ["actions", "h_out"]


def example_inputs(student: StudentPolicy, generator: torch.Generator | None = None) -> tuple[torch.Tensor, ...]:
    """Return one batch-1 input triple (proprio, depth within the student's range, zero GRU state)."""
    proprio = torch.randn(1, student.proprio_dim, generator=generator)
    lo, hi = student.depth_min_range, student.depth_max_range
    depth = lo + (hi - lo) * torch.rand(1, *student.depth_shape, generator=generator)
    return proprio, depth, student.initial_hidden(1, "cpu")


def onnx_runner(path: str):
    """Return a function (proprio, depth, h) -> (actions, h_out) that runs the ONNX file (onnxruntime if present)."""
    try:
        import onnxruntime as ort

        session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        run = session.run
    except ImportError:  # onnx's reference evaluator is slow but needs no extra package
        import onnx
        from onnx.reference import ReferenceEvaluator

        run = ReferenceEvaluator(onnx.load(path)).run

    def step(*inputs: np.ndarray):
        return run(None, dict(zip(INPUT_NAMES, inputs)))

    return step


def export_errors(student: StudentPolicy, jit_path: str, onnx_path: str, sequences) -> dict[str, float]:
    """Step the PyTorch student and both exports through each sequence of batch-1 (proprio, depth) inputs.

    Each sequence starts from a zero GRU state that every model carries through its steps, so the state path
    is checked too. Returns the largest |export - PyTorch| over actions and states, per format.
    """
    model = student.export_copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        jit = torch.jit.load(jit_path, map_location="cpu")
    onnx_step = onnx_runner(onnx_path)
    err = {"jit": 0.0, "onnx": 0.0}
    with torch.inference_mode():
        for sequence in sequences:
            h_ref = h_jit = model.initial_hidden(1, "cpu")
            h_onnx = h_ref.numpy()
            for proprio, depth in sequence:
                a_ref, h_ref = model(proprio, depth, h_ref)
                a_jit, h_jit = jit(proprio, depth, h_jit)
                a_onnx, h_onnx = onnx_step(proprio.numpy(), depth.numpy(), h_onnx)
                err["jit"] = max(err["jit"], float((a_jit - a_ref).abs().max()), float((h_jit - h_ref).abs().max()))
                err["onnx"] = max(err["onnx"], float(np.abs(a_onnx - a_ref.numpy()).max()),
                                  float(np.abs(h_onnx - h_ref.numpy()).max()))
    return err


def check_export(student: StudentPolicy, jit_path: str, onnx_path: str, num_steps: int = 50, seed: int = 0) -> dict:
    """Return the largest action and GRU-state differences of the exports from PyTorch over a ``num_steps``
    sequence of random inputs (``example_inputs``)."""
    g = torch.Generator().manual_seed(seed)
    sequence = [example_inputs(student, g)[:2] for _ in range(num_steps)]
    return export_errors(student, jit_path, onnx_path, [sequence])


def _export_onnx(model: StudentPolicy, inputs: tuple, path: str) -> None:
    """Write the ONNX graph (one GRU op); the TorchScript-based exporter is ~30x faster than dynamo here."""
    names = {"input_names": INPUT_NAMES, "output_names": OUTPUT_NAMES, "opset_version": 18}
    try:
        torch.onnx.export(model, inputs, path, dynamo=False, **names)
    except Exception:  # a torch without the TorchScript-based exporter: use torch.export
        torch.onnx.export(model, inputs, path, dynamo=True, external_data=False, verbose=False, **names)


def export_student(student: StudentPolicy, path: str, num_check_steps: int = 50, atol: float = 1e-4) -> dict:
    """Write ``student.pt`` (TorchScript) and ``student.onnx`` to ``path``, check both over a sequence, and report.

    Both take (proprio (1, D), depth (1, C, H, W) in the env's unit, h_in (layers, 1, H)) and return
    (actions (1, A), h_out): the deployment loop feeds h_out back as the next h_in and zeros it on a restart.
    """
    os.makedirs(path, exist_ok=True)
    model = student.export_copy()
    inputs = example_inputs(model, torch.Generator().manual_seed(0))
    jit_path, onnx_path = os.path.join(path, "student.pt"), os.path.join(path, "student.onnx")
    with torch.no_grad(), warnings.catch_warnings():
        # nn.GRU's shape checks become trace constants (right for a fixed-size deployment input); torch 2.13 also
        # marks torch.jit as deprecated, but TorchScript is still what C++ deployment stacks load
        warnings.simplefilter("ignore")
        torch.jit.trace(model, inputs).save(jit_path)
        _export_onnx(model, inputs, onnx_path)
    err = check_export(model, jit_path, onnx_path, num_check_steps)
    report = {"torchscript": jit_path, "onnx": onnx_path, "check_steps": num_check_steps, "max_error": err,
              "inputs": INPUT_NAMES, "outputs": OUTPUT_NAMES, "proprio_dim": model.proprio_dim,
              "depth_shape": list(model.depth_shape), "hidden_shape": [model.rnn_num_layers, 1, model.rnn_hidden_dim],
              "depth_input_range": [model.depth_min_range, model.depth_max_range]}
    with open(os.path.join(path, "export.json"), "w") as f:
        json.dump(report, f, indent=2)
    bad = {k: v for k, v in err.items() if not v <= atol}
    if bad:
        raise RuntimeError(f"exported student differs from PyTorch over {num_check_steps} steps: {bad} > {atol}")
    return report
