"""Train a task's expert with rsl-rl PPO: ``python squid/scripts/train.py --task=go2_flat``."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

from squid.utils.helpers import get_args  # noqa: E402
from squid.rl.base import NonFiniteLoss  # noqa: E402
from squid.rl.training import train  # noqa: E402

if __name__ == "__main__":
    try:
        run_dir = train(get_args("Train a SQUID task with PPO."))
    except NonFiniteLoss as err:  # the last good weights are saved: the message names the file
        sys.exit(f"train.py: error: {err}")
    except (KeyError, ValueError, FileNotFoundError) as err:  # unknown task, config key or value, run, checkpoint
        if os.getenv("SQUID_TRACEBACK"):  # the full traceback for debugging
            raise
        sys.exit(f"train.py: error: {err.args[0] if err.args else err}")
    if run_dir:  # empty on ranks > 0 of a distributed run
        print(f"[train] run folder: {run_dir}")
