#!/usr/bin/env bash
# One device call for a short lease: the tunnel throughput rows, then squid_circle (4096 envs) trained for the
# rest of TOTAL seconds, bringing back its checkpoint and logs. Usage: bash tools/device/bench_and_circle.sh TOTAL
set -u
source tools/device/common.sh
total=${1:-540}; start=$(date +%s)
left() { echo $(( total - ($(date +%s) - start) )); }
filter() { grep --line-buffered -E '^\||on NVIDIA|Error|Traceback' ; }
b() { timeout $1 python3 benchmarks/env_throughput.py --device cuda:0 "${@:2}" 2>&1 | filter | tee -a "$OUT/bench.txt"; }
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/bench.txt"
b 200 --task squid_circle --num_envs 1024 4096 --steps 30 --ppo_iterations 2
b 70 --task squid_circle --num_envs 4096 --steps 30 --ppo_iterations 1 depth.enable=True
b 60 --task squid_circle --num_envs 1024 --steps 20 --ppo_iterations 1 tunnel.collision=mesh
b 50 --task squid_circle --num_envs 64 --steps 10 --ppo_iterations 1 tunnel.collision=boxes
budget=$(( $(left) - 75 ))  # env build (~40 s) and the final save come on top of --max_time
echo "training squid_circle for $budget s"
if [ $budget -gt 30 ]; then
  python3 squid/scripts/train.py --task=squid_circle --num_envs 4096 --device cuda:0 --max_iterations 20000 \
    --max_time $budget train.runner.save_interval=100000 > "$SQUID_LOGS_DIR/train_squid_circle.log" 2>&1
  grep -E "Learning iteration|Computation|time budget|Error" "$SQUID_LOGS_DIR/train_squid_circle.log" | tail -3
  bring_back train squid_circle
fi
ls -la "$OUT"
