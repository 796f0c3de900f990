"""Fixtures of the distillation tests (helpers live in distill_helpers.py, importable by the test modules)."""

import pytest
from distill_helpers import teacher_bias, write_teacher

from squid.tunnels import TUNNEL_CLASSES


@pytest.fixture
def logs(tmp_path):
    """Return a logs root holding one dummy expert per tunnel class."""
    root = str(tmp_path / "logs")
    for k, c in enumerate(TUNNEL_CLASSES):
        write_teacher(root, c, teacher_bias(k))
    return root
