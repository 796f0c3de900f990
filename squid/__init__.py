"""SQUID on Newton: quadrupedal locomotion through narrow tunnels (Go2, Newton physics, rsl-rl).

Paths used across the project. ``SQUID_LOGS_DIR`` moves the logs root (default ``<repo>/logs``).
"""

import os

SQUID_ROOT_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESOURCES_DIR = os.path.join(SQUID_ROOT_DIR, "resources")


def logs_dir() -> str:
    """Return the logs root, honouring the ``SQUID_LOGS_DIR`` environment variable at call time."""
    return os.path.abspath(os.environ.get("SQUID_LOGS_DIR", os.path.join(SQUID_ROOT_DIR, "logs")))
