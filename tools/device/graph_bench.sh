#!/usr/bin/env bash
# Issue 14's step graph on the GPU: the CUDA test (replayed step == eager step), then env throughput with the
# torch side of the step eager (sim.step_graph=False) and replayed as a CUDA graph, same card, same call.
# Writes $OUT/graph_bench.txt.   Usage: bash tools/device/graph_bench.sh   (ROWS="task:graph ..." to choose)
set -u
source tools/device/common.sh
f="$OUT/graph_bench.txt"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$f"
timeout ${TEST_TIMEOUT:-150} python3 -m pytest -q -x tests/envs/base/test_step_graph.py 2>&1 | tail -4 | tee -a "$f"
rows=()
for row in ${ROWS:-squid_circle:False squid_circle:True go2_flat:False go2_flat:True}; do rows+=("${row%%:*} sim.step_graph=${row##*:}"); done
bench_rows "$f" "step graph|step_graph" "${rows[@]}"
save_kernel_cache
ls -la "$OUT"
