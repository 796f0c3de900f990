#!/usr/bin/env bash
# A short lease's throughput rows (issue 14): the collision window sized from the courses against 256 boxes, the
# same card and call, then the torch profiler's table of the circle step with the explicit broad phase.
# Writes $OUT/window_bench.txt and $OUT/profile.txt.   Usage: bash tools/device/window_bench.sh
set -u
source tools/device/common.sh
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/window_bench.txt"
for row in "squid_triangle 256" "squid_triangle 0" "squid_circle 256" "squid_circle 0"; do
  set -- $row
  echo "== $1 tunnel.window_size=$2" | tee -a "$OUT/window_bench.txt"
  timeout ${ROW_TIMEOUT:-90} python3 benchmarks/env_throughput.py --task $1 --num_envs ${ENVS:-4096} --device ${DEVICE:-cuda:0} \
    --steps 30 --ppo_iterations 1 tunnel.window_size=$2 2>&1 | grep -E '^\||on NVIDIA|window|Error|Traceback' | grep -v '^Module' | tee -a "$OUT/window_bench.txt"
done
[ "${PROFILE:-1}" = 1 ] && timeout ${PROFILE_TIMEOUT:-90} python3 benchmarks/profile_step.py --task squid_circle \
  --num_envs 4096 --device cuda:0 --rows 40 > "$OUT/profile.txt" 2>&1
[ -f "$OUT/profile.txt" ] && sed -n "/ envs on /,\$p" "$OUT/profile.txt" | head -30 | cut -c1-170
ls -la "$OUT"
