#!/usr/bin/env bash
# Device step 1 (after staging): CUDA sensor and window tests, then the throughput suite alone on the GPU.
set -u
source tools/device/common.sh
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
timeout 150 python3 -m pytest -q -p no:cacheprovider tests/envs/sensors tests/envs/squid/test_collision_window.py -k cuda 2>&1 | tail -2
STEPS=${STEPS:-40} timeout ${BENCH_TIMEOUT:-380} bash benchmarks/run_gpu_suite.sh 2>&1 | tee "$OUT/bench.txt"
