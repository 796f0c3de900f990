#!/usr/bin/env bash
# The last staging call of a short lease (under ~15 min of device time): unpack, the step graph's and the PPO update
# graph's CUDA tests, then one campaign leg. If the step graph's test fails, the leg trains with the torch side
# eager (sim.step_graph=False); if the update graph's passes, with it (train.runner.update_graph=True).
# The test result goes to the console only: campaign.sh already returns the most files a call can bring back.
# BUDGET and HARD_LIMIT count from this script's start: the test's time (up to TEST_TIMEOUT, longer on a machine
# whose kernels are cold) comes off both, so the call ends inside its 600 s (2026-12-21: a 100 s test plus a
# 560 s leg ran past the call's limit and brought back none of the leg's checkpoints).
# Usage (with part03, .device/bin and .device/warp_cache.tgz carried):
#   SQUID_PARTS=4 bash .device/stage.sh && HARD_LIMIT=540 bash tools/device/short_lease.sh 420
set -u
source tools/device/common.sh
start=$(date +%s)
budget=${1:-280}
hard=${HARD_LIMIT:-$(( budget + 120 ))}
timeout ${TEST_TIMEOUT:-100} python3 -m pytest -q -x tests/envs/base/test_step_graph.py 2>&1 | tail -3 | tee /tmp/graph_test.txt
if grep -q -E "failed|error" /tmp/graph_test.txt; then
  echo "short_lease: the step graph's CUDA test failed; training with sim.step_graph=False"
  export STEP_GRAPH=False  # train.sh and distill_eval.sh pass env.sim.step_graph=False
elif ! grep -q " passed" /tmp/graph_test.txt; then
  # on 2026-12-21 the cold kernels' compile used up the 100 s; the leg's own self-check then passed
  echo "short_lease: the step graph's CUDA test ran out of its ${TEST_TIMEOUT:-100} s; the leg's self-check decides"
fi
# the PPO update graph (squid.rl.ppo_update, off by default) against rsl-rl's update: a few seconds, tiny networks;
# the leg trains with it only when the test passes here (2026-12-24: its capture failed on the H200, since fixed)
timeout ${UPDATE_TEST_TIMEOUT:-60} python3 -m pytest -q -x tests/rl/test_ppo_update.py -k cuda 2>&1 | tail -3 | tee /tmp/update_test.txt
if grep -q " passed" /tmp/update_test.txt; then
  echo "short_lease: the PPO update graph's CUDA test passed; training with train.runner.update_graph=True"
  export UPDATE_GRAPH=True
else
  echo "short_lease: the PPO update graph's CUDA test did not pass; training with rsl-rl's update (the default)"
fi
spent=$(( $(date +%s) - start ))
echo "short_lease: the test took ${spent} s; the leg gets $(( budget - spent )) s, killed after $(( hard - spent )) s"
HARD_LIMIT=$(( hard - spent )) bash tools/device/campaign.sh $(( budget - spent ))
