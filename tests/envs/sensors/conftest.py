"""Make the shared reference helpers of the sensor tests importable under any pytest import mode."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
