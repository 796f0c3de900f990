"""benchmarks/training_rows.py refuses what it cannot run, naming the bad value (before any env is built)."""

import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _module():
    spec = importlib.util.spec_from_file_location("training_rows", ROOT / "benchmarks" / "training_rows.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_a_several_class_run_needs_its_class_and_rows_stay_in_the_grid():
    rows = _module().row_table
    student = str(ROOT / "logs/squid_student/2026-12-22_06-45-50")
    triangle = str(ROOT / "logs/squid_triangle/2026-12-22_06-45-50")
    with pytest.raises(ValueError, match=r"trains on \['triangle', 'circle', 'half_circle', 'gap'\]: name one"):
        rows(student, [5], 4, 0)
    with pytest.raises(ValueError, match=r"tunnel_class='squircle' is not in the run's grid; allowed: triangle"):
        rows(student, [5], 4, 0, tunnel_class="squircle")
    with pytest.raises(ValueError, match=r"rows \[6\] are outside the run's grid, rows 0..5"):
        rows(triangle, [4, 6], 4, 0)
