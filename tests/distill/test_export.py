"""Student export: TorchScript and ONNX with the GRU state as explicit input/output, equal to PyTorch over 50 steps."""

import json
import os

import onnx
import torch
from distill_helpers import NUM_ACTIONS, STUDENT_DIM, small_cfg

from squid.distill import make_student
from squid.distill.export import check_export, export_student


def test_export_matches_pytorch_over_50_steps(tmp_path):
    student = make_student(small_cfg().student, STUDENT_DIM, (1, 48, 64), NUM_ACTIONS)
    with torch.no_grad():  # a non-trivial normaliser, so that the export must carry it
        student.obs_normalizer._mean.normal_()
    report = export_student(student, str(tmp_path))
    assert report["check_steps"] == 50
    assert report["max_error"]["jit"] < 1e-5 and report["max_error"]["onnx"] < 1e-4
    graph = onnx.load(report["onnx"]).graph
    assert [i.name for i in graph.input] == ["proprio", "depth", "h_in"]
    assert [o.name for o in graph.output] == ["actions", "h_out"]
    assert json.load(open(os.path.join(tmp_path, "export.json")))["hidden_shape"] == [1, 1, 16]
    # the check itself notices a wrong export: a student with other weights differs
    other = make_student(small_cfg().student, STUDENT_DIM, (1, 48, 64), NUM_ACTIONS)
    assert check_export(other, report["torchscript"], report["onnx"], num_steps=3)["onnx"] > 1e-3
