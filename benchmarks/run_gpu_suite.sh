#!/usr/bin/env bash
# Run the throughput benchmarks on one GPU and print their tables (docs/PERFORMANCE.md records the results).
# Most important first: a lease can end mid-suite. Usage: bash benchmarks/run_gpu_suite.sh
# ROWS picks some of: window sap depth flat mesh grid raycast (default: all, in this order).
set -u
dev=${DEVICE:-cuda:0}
steps=${STEPS:-50}
py=${PYTHON:-python3}
# line-buffered: a row printed before a timeout or a lost lease still reaches the log
filter() { grep --line-buffered -E '^\||on NVIDIA|on CPU|Error|Traceback' ; }
row_timeout=${ROW_TIMEOUT:-300}
bench() { timeout $row_timeout $py benchmarks/env_throughput.py --device $dev --steps $steps "$@" 2>&1 | filter; }
rows=" ${ROWS:-window sap depth flat mesh grid raycast} "
on() { [[ "$rows" == *" $1 "* ]]; }
on window && bench --task squid_circle --num_envs 1024 4096 --ppo_iterations 2             # window collision (default)
on sap && bench --task squid_circle --num_envs 1024 4096 --ppo_iterations 2 sim.broad_phase=sap   # the broad phase before "auto"
on sap && bench --task go2_flat --num_envs 4096 --ppo_iterations 2 sim.broad_phase=sap
on depth && bench --task squid_circle --num_envs 4096 --ppo_iterations 1 depth.enable=True # + depth camera
on flat && bench --task go2_flat --num_envs 4096 --ppo_iterations 2                        # flat baseline, same card
on mesh && bench --task squid_circle --num_envs 1024 --ppo_iterations 1 tunnel.collision=mesh  # triangle-mesh collision
if on grid; then                                                                            # window vs the shared grid
  bench --task squid_circle --num_envs 64 --steps 20 --ppo_iterations 1
  bench --task squid_circle --num_envs 64 --steps 20 --ppo_iterations 1 tunnel.collision=boxes
  bench --task squid_circle --num_envs 64 --steps 20 --ppo_iterations 1 tunnel.collision=pieces
fi
on raycast && $py benchmarks/raycast_throughput.py --num_envs 1024 4096 --device $dev 2>&1 | grep -v "Module\|^   " | tail -8
