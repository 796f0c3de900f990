#!/usr/bin/env bash
# Device step 1 (after staging): CUDA sensor and window tests, then the throughput suite alone on the GPU.
# TESTS=0 skips the tests; ROWS (benchmarks/run_gpu_suite.sh) picks rows.
set -u
source tools/device/common.sh
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
[ "${TESTS:-1}" = 1 ] && timeout 150 python3 -m pytest -q -p no:cacheprovider tests/envs/sensors tests/envs/squid/test_collision_window.py -k cuda 2>&1 | tail -2
# PROFILE=1: the torch profiler's table of one tunnel step first (benchmarks/profile_step.py), to $OUT/profile.txt
[ "${PROFILE:-0}" = 1 ] && timeout ${PROFILE_TIMEOUT:-120} python3 benchmarks/profile_step.py --task squid_circle \
  --num_envs 4096 --device cuda:0 --rows 40 > "$OUT/profile.txt" 2>&1
[ -f "$OUT/profile.txt" ] && sed -n "/ envs on /,\$p" "$OUT/profile.txt" | head -34 | cut -c1-170
STEPS=${STEPS:-40} timeout ${BENCH_TIMEOUT:-380} bash benchmarks/run_gpu_suite.sh 2>&1 | tee "$OUT/bench.txt"
