#!/usr/bin/env bash
# Everything in one device call (for short leases: a fresh machine costs minutes, and it goes back after 30 s
# idle): one clean throughput row, the five trainings side by side for TRAIN s, then the experts' and HP's
# evaluation (no distillation). Usage: bash tools/device/one_call.sh TRAIN
set -u
PRE_BENCH=1 BENCH_TIMEOUT=150 bash tools/device/train.sh ${1:-330}
EVAL_TIMEOUT=${EVAL_TIMEOUT:-150} bash tools/device/distill_eval.sh 0
