#!/usr/bin/env bash
# Issue 14's scaling rows on the GPU: env-steps/s, PPO end to end and GPU memory of the teacher env (squid_circle)
# over 1024-16384 envs, go2_flat's physics-only ceiling at 4096 in the same call (so that ratios hold across
# cards), then the student env with depth and the DAgger runner end to end. One process per row: the memory
# column reads the driver, so a row must not inherit the previous row's allocations.
# Writes $OUT/scale_bench.txt.   Usage: bash tools/device/scale_bench.sh   (CIRCLE_ENVS, STUDENT_ENVS, ROW_TIMEOUT:
# 150 s a row; the 16384-env row took over 75 s on the H100 of 2026-12-22, 74 s of it the build)
set -u
source tools/device/common.sh
f="$OUT/scale_bench.txt"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$f"
keep() { grep --line-buffered -E "^\||on NVIDIA|Error|Traceback|update graph" | grep -v '^Module' | tee -a "$f"; }
# PPO's update alone (no env: seconds): rsl-rl's against squid.rl.ppo_update's read-free and graph updates
timeout ${ROW_TIMEOUT:-150} python3 benchmarks/ppo_update.py --num_envs ${UPDATE_ENVS:-4096 16384} --device cuda:0 2>&1 | keep
for n in ${CIRCLE_ENVS:-4096 16384 1024 8192}; do  # the two rows most wanted first: a call can end mid-table
  timeout ${ROW_TIMEOUT:-150} python3 benchmarks/env_throughput.py --task squid_circle --num_envs $n --device cuda:0 \
    --steps 30 --ppo_iterations 3 2>&1 | keep
done
for n in ${GRAPH_UPDATE_ENVS:-4096}; do  # the same row with squid.rl.ppo_update's graph: its end-to-end gain
  timeout ${ROW_TIMEOUT:-150} python3 benchmarks/env_throughput.py --task squid_circle --num_envs $n --device cuda:0 \
    --steps 30 --ppo_iterations 3 train.runner.update_graph=True 2>&1 | keep
done
for n in ${RSL_DRAW_ENVS:-4096}; do  # the same row with rsl-rl's action draw (a host read per step): the draw's gain
  timeout ${ROW_TIMEOUT:-150} python3 benchmarks/env_throughput.py --task squid_circle --num_envs $n --device cuda:0 \
    --steps 30 --ppo_iterations 3 train.runner.read_free_draw=False 2>&1 | keep
done
timeout ${ROW_TIMEOUT:-150} python3 benchmarks/env_throughput.py --task go2_flat --num_envs 4096 --device cuda:0 \
  --steps 30 --ppo_iterations 3 2>&1 | keep
for n in ${STUDENT_ENVS:-4096 1024}; do
  timeout ${ROW_TIMEOUT:-150} python3 benchmarks/student_throughput.py --num_envs $n --device cuda:0 --steps 30 \
    --iterations 3 2>&1 | keep
done
ls -la "$OUT"
