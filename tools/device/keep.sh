#!/usr/bin/env bash
# Here, right after each device call of a lease: make what it brought back last. Session 19's lease trained three
# legs and brought them back, and all of it was lost when the session was cut off before the files, which lay
# outside the repository until unpacked, were committed (docs/GPU_RUNS.md). This unpacks FILES_AT into logs/
# (tools/device/unpack.sh), shrinks each returned checkpoint for release (squid.utils.release; the warm machine
# resumes from its own full copies) and commits the checkpoints with their run's config.json at once.
#   bash tools/device/keep.sh FILES_AT [message]
# It commits only those paths (git commit --only), so it also works while slim_tree.sh is on: the index's
# slimming removals stay staged and out of the commit (--no-verify passes slim_tree's pre-commit guard, which
# is there to stop exactly those removals). metrics.json and the docs follow after the lease.
set -euo pipefail
src=$1
msg=${2:-"lease: keep the checkpoints a device call brought back"}
cd "$(git rev-parse --show-toplevel)"
bash tools/device/unpack.sh "$src"
paths=()
# the checkpoints unpack.sh put under logs/: files of their own, and those in a squid_experts process's tar
names=$(cd "$src" && { ls -- *__*__model_*.pt 2>/dev/null || true
  for t in *__models.tar; do [ -f "$t" ] && tar -tf "$t" | sed 's|^\./||' | grep '__model_[0-9]*\.pt$'; done; } || true)
for b in $names; do
  exp=${b%%__*}; rest=${b#*__}; run=${rest%%__*}; ck=${rest#*__}
  model="logs/$exp/$run/$ck"
  python3 -m squid.utils.release "$model"
  paths+=("$model")
  [ -f "logs/$exp/$run/config.json" ] && paths+=("logs/$exp/$run/config.json")
done
# a returned kernel cache holds what the carried one had plus the modules the device compiled: carry it next time
# (in parts when it passed 16 MB: common.sh save_kernel_cache)
cache=$(ls "$src"/warp_cache.tgz "$src"/warp_cache.tgz.part* 2>/dev/null | sort -V || true)
if [ -n "$cache" ]; then mkdir -p .device && cat $cache > .device/warp_cache.tgz \
  && echo "keep: .device/warp_cache.tgz updated ($(stat -c %s .device/warp_cache.tgz) bytes)"; fi
[ ${#paths[@]} -gt 0 ] || { echo "keep: no checkpoint in $src: nothing to commit"; exit 0; }
git add -f -- "${paths[@]}"
git commit -q --no-verify --only -m "$msg" -- "${paths[@]}"
echo "keep: committed ${#paths[@]} paths as $(git rev-parse --short HEAD): ${paths[*]}"
