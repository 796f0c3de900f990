"""Play a trained run, log it to rerun and export its policy: ``python squid/scripts/play.py --task=go2_flat``.

Students too: ``--load_run logs/squid_student/<run>`` (a path: ``--task`` comes from its config.json),
``--experiment_name squid_student [--load_run <name>]``, or ``--task=squid_mixed --load_run <student run name>``.
See docs/PLAY.md.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

from squid.utils.helpers import get_args  # noqa: E402
from squid.viz.play import play  # noqa: E402
from squid.viz.rerun_logger import how_to_open  # noqa: E402

PLAY_ARGS = [
    (("--steps",), {"type": int, "default": 500, "help": "policy steps to play"}),
    (("--save",), {"default": None, "help": "write the recording to this .rrd (default: <run>/play_model_<it>.rrd)"}),
    (("--spawn",), {"action": "store_true", "help": "open a native rerun viewer"}),
    (("--serve",), {"action": "store_true", "help": "serve the web viewer from this process"}),
    (("--no_export",), {"action": "store_true", "help": "skip the TorchScript/ONNX export"}),
]

def parse_play_args(argv=None):
    """Parse the play flags; ``args.task`` is None when ``--task`` is not given (the run or a default decides)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = get_args("Play a trained SQUID run (expert or student) with rerun logging and policy export.", PLAY_ARGS,
                    argv)
    if not any(a == "--task" or a.startswith("--task=") for a in argv):
        args.task = None
    return args


if __name__ == "__main__":
    try:
        result = play(parse_play_args())
    except (KeyError, ValueError, FileNotFoundError) as err:  # unknown task, missing run or checkpoint: one line
        if os.getenv("SQUID_TRACEBACK"):
            raise
        sys.exit(f"play.py: error: {err.args[0] if err.args else err}")
    print(how_to_open(result))
    if result["url"]:
        input("[play] serving the recording; press Enter to stop\n")
