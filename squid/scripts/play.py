"""Play a trained run, log it to rerun and export its policy: ``python squid/scripts/play.py --task=go2_flat``."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

from squid.utils.helpers import get_args  # noqa: E402
from squid.utils.play import play  # noqa: E402
from squid.viz.rerun_logger import how_to_open  # noqa: E402

PLAY_ARGS = [
    (("--steps",), {"type": int, "default": 500, "help": "policy steps to play"}),
    (("--save",), {"default": None, "help": "write the recording to this .rrd (default: <run>/play_model_<it>.rrd)"}),
    (("--spawn",), {"action": "store_true", "help": "open a native rerun viewer"}),
    (("--serve",), {"action": "store_true", "help": "serve the web viewer from this process"}),
    (("--no_export",), {"action": "store_true", "help": "skip the TorchScript/ONNX export"}),
]

if __name__ == "__main__":
    result = play(get_args("Play a trained SQUID run with rerun logging and policy export.", PLAY_ARGS))
    print(how_to_open(result))
    if result["url"]:
        input("[play] serving the recording; press Enter to stop\n")
