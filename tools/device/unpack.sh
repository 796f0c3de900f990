#!/usr/bin/env bash
# Here, after a device call: put what bring_back returned (FILES_AT) back into logs/<experiment>/<run>/ —
# the tarball's configs, events and train logs, and each `<experiment>__<run>__model_<it>.pt` — so that the
# next call can carry `logs` and resume on a fresh machine. Usage: bash tools/device/unpack.sh FILES_AT
set -eu
src=$1
# a squid_experts process's checkpoints come in one tar (common.sh bring_back_tar): unpack them beside the rest
if ls "$src"/*__models.tar > /dev/null 2>&1; then
  work=$(mktemp -d)
  cp "$src"/*__model_*.pt "$src"/*_runs.tgz "$work"/ 2>/dev/null || true
  for t in "$src"/*__models.tar; do tar -C "$work" -xf "$t"; done
  src=$work
fi
mkdir -p logs/device_logs
for t in "$src"/*_runs.tgz; do  # run folders into logs/, the top-level train/distill/eval logs into logs/device_logs/
  # two tarballs of one call may hold one file at two moments: the newer copy wins (--keep-newer-files)
  [ -f "$t" ] || continue
  keep="--keep-newer-files --warning=no-ignore-newer"
  tar -C logs $keep -xzf "$t" --exclude='./*.log'
  tar -C logs/device_logs $keep -xzf "$t" --wildcards './*.log' 2>/dev/null || true
done
for f in "$src"/*__*__model_*.pt; do
  [ -f "$f" ] || continue
  b=$(basename "$f"); exp=${b%%__*}; rest=${b#*__}; run=${rest%%__*}; ck=${rest#*__}
  mkdir -p "logs/$exp/$run" && cp "$f" "logs/$exp/$run/$ck" && echo "unpack: logs/$exp/$run/$ck"
done
