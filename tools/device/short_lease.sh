#!/usr/bin/env bash
# The last staging call of a short lease (under ~15 min of device time): unpack, the step graph's CUDA test, then
# one campaign leg. If the test does not pass, the leg trains with the torch side eager (sim.step_graph=False).
# The test result goes to the console only: campaign.sh already returns the most files a call can bring back.
# Usage (with part03, .device/bin and .device/warp_cache.tgz carried):
#   SQUID_PARTS=4 bash .device/stage.sh && HARD_LIMIT=420 bash tools/device/short_lease.sh 280
set -u
source tools/device/common.sh
budget=${1:-280}
timeout ${TEST_TIMEOUT:-100} python3 -m pytest -q -x tests/envs/base/test_step_graph.py 2>&1 | tail -3 | tee /tmp/graph_test.txt
if ! grep -q " passed" /tmp/graph_test.txt || grep -q -E "failed|error" /tmp/graph_test.txt; then
  echo "short_lease: the step graph's CUDA test did not pass; training with sim.step_graph=False"
  export STEP_GRAPH=False  # train.sh and distill_eval.sh pass env.sim.step_graph=False
fi
bash tools/device/campaign.sh "$budget"
