"""Evaluate policies with the paper's protocol: ``python squid/scripts/evaluate.py --policies logs/squid_circle/<run>``."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

from squid.eval.evaluate import evaluate, parse_args  # noqa: E402

if __name__ == "__main__":
    try:
        evaluate(parse_args())
    except (KeyError, ValueError, FileNotFoundError) as err:  # unknown task or policy, missing run: one line
        if os.getenv("SQUID_TRACEBACK"):
            raise
        sys.exit(f"evaluate.py: error: {err.args[0] if err.args else err}")
