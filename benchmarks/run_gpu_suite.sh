#!/usr/bin/env bash
# Run the throughput benchmarks on one GPU and print their tables (docs/PERFORMANCE.md records the results).
# Usage: bash benchmarks/run_gpu_suite.sh [quick]
set -u
dev=${DEVICE:-cuda:0}
steps=${STEPS:-50}
py=${PYTHON:-python3}
filter() { grep -E '^\||on NVIDIA|on CPU|Error|Traceback' ; }
$py benchmarks/env_throughput.py --task go2_flat --num_envs 1024 4096 --device $dev --steps $steps --ppo_iterations 2 2>&1 | filter
$py benchmarks/env_throughput.py --task squid_circle --num_envs 1024 4096 --device $dev --steps $steps --ppo_iterations 2 2>&1 | filter
$py benchmarks/env_throughput.py --task squid_circle --num_envs 4096 --device $dev --steps $steps --ppo_iterations 1 depth.enable=True 2>&1 | filter
$py benchmarks/env_throughput.py --task squid_circle --num_envs 1024 --device $dev --steps $steps --ppo_iterations 1 tunnel.collision=mesh 2>&1 | filter
$py benchmarks/env_throughput.py --task squid_circle --num_envs 1024 --device $dev --steps $steps --ppo_iterations 1 tunnel.collision=pieces 2>&1 | filter
$py benchmarks/raycast_throughput.py --num_envs 1024 4096 --device $dev 2>&1 | grep -v "Module\|^   " | tail -8
