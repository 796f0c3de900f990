#!/usr/bin/env bash
# A short lease's throughput rows (issue 14): the collision window sized from the courses against 256 boxes, the
# same card and call, then the torch profiler's table of the circle step with the explicit broad phase.
# Writes $OUT/window_bench.txt and $OUT/profile.txt.   Usage: bash tools/device/window_bench.sh
set -u
source tools/device/common.sh
f="$OUT/window_bench.txt"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$f"
ROW_TIMEOUT=${ROW_TIMEOUT:-90} bench_rows "$f" "window" "squid_triangle tunnel.window_size=256" \
  "squid_triangle tunnel.window_size=0" "squid_circle tunnel.window_size=256" "squid_circle tunnel.window_size=0"
[ "${PROFILE:-1}" = 1 ] && timeout ${PROFILE_TIMEOUT:-90} python3 benchmarks/profile_step.py --task squid_circle \
  --num_envs 4096 --device cuda:0 --rows 40 > "$OUT/profile.txt" 2>&1
[ -f "$OUT/profile.txt" ] && sed -n "/ envs on /,\$p" "$OUT/profile.txt" | head -30 | cut -c1-170
ls -la "$OUT"
