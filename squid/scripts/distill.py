"""Distill the four tunnel experts into the depth student: ``python squid/scripts/distill.py --teachers logs/*``."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

from squid.distill.teacher_runs import TeacherError  # noqa: E402
from squid.distill.training import distill, parse_distill_args  # noqa: E402
from squid.rl.base import NonFiniteLoss  # noqa: E402

if __name__ == "__main__":
    try:
        run_dir = distill(parse_distill_args())
        if run_dir:  # empty on the ranks > 0 of a --distributed run
            print(f"[distill] run folder: {run_dir}")
    except NonFiniteLoss as exc:  # the last good student is saved: the message names the file
        sys.exit(f"[distill] error: {exc}")
    except TeacherError as exc:  # a missing, duplicated or mismatched teacher: one clear line, no traceback
        sys.exit(f"[distill] {exc}")
    except (KeyError, ValueError, FileNotFoundError) as err:  # unknown task, config key or value, run, checkpoint
        if os.getenv("SQUID_TRACEBACK"):  # the full traceback for debugging
            raise
        sys.exit(f"[distill] error: {err.args[0] if err.args else err}")
