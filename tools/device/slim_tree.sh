#!/usr/bin/env bash
# Runs HERE, not on the GPU machine. A device call carries the tracked files (64 MiB with the carried paths), and
# the committed checkpoints and figures outgrew the room that the staging calls leave (docs/GPU_RUNS.md).
#   bash tools/device/slim_tree.sh on    take out of git's index (not off the disk) what no device call reads:
#                                        docs/ and the checkpoints of every run but the newest of each experiment
#                                        (common.sh seeds the GPU machine with the newest runs; resumes start there)
#   bash tools/device/slim_tree.sh on EXP...   also every checkpoint of the named experiments (logs/EXP), newest
#                                        included: those no leg of this lease reads (2026-12-24: go2_flat go2_posture
#                                        squid_vrl squid_student while the student and the baselines rest)
#   bash tools/device/slim_tree.sh off   put them back (git reset of those paths); the files never left the disk
# While on, a pre-commit hook refuses every commit, so the removals cannot be committed by mistake.
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
gitdir=$(git rev-parse --git-dir)
list="$gitdir/squid_slim_paths"
mark_begin="# squid slim_tree: begin"; mark_end="# squid slim_tree: end"
hooks=$(git rev-parse --git-path hooks)
case "${1:-}" in
  on)
    [ -f "$list" ] && { echo "slim_tree: already on ($(wc -l < "$list") paths out of the index)"; exit 0; }
    : > "$list"
    git ls-files docs >> "$list"
    for exp in logs/*/; do
      # an experiment folder without a committed checkpoint (logs/device_logs, untracked) has no newest run
      newest=$(git ls-files "$exp" | { grep '/model_[0-9]*\.pt$' || true; } | xargs -r -n1 dirname | sort -u | tail -1)
      [ -n "$newest" ] || continue
      git ls-files "$exp" | grep '/model_[0-9]*\.pt$' | { grep -v "^$newest/" || true; } >> "$list"
    done
    for exp in "${@:2}"; do
      [ -d "logs/$exp" ] || { echo "slim_tree: no experiment logs/$exp (have: $(ls logs | tr '\n' ' '))" >&2; rm -f "$list"; exit 2; }
      git ls-files "logs/$exp" | { grep '/model_[0-9]*\.pt$' || true; } >> "$list"
    done
    sort -u -o "$list" "$list"
    before=$(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)
    xargs -a "$list" -d '\n' git rm -q --cached --
    printf '%s\n/docs/\n%s\n' "$mark_begin" "$mark_end" >> "$gitdir/info/exclude"
    mkdir -p "$hooks"
    printf '#!/bin/sh\n[ -f "%s" ] && { echo "slim_tree is on: run bash tools/device/slim_tree.sh off first"; exit 1; }\nexit 0\n' "$list" > "$hooks/pre-commit"
    chmod +x "$hooks/pre-commit"
    after=$(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)
    echo "slim_tree: on: $(wc -l < "$list") paths out of the index; tracked files $before -> $after bytes"
    ;;
  off)
    [ -f "$list" ] || { echo "slim_tree: already off"; exit 0; }
    xargs -a "$list" -d '\n' git reset -q HEAD --
    sed -i "/^$mark_begin\$/,/^$mark_end\$/d" "$gitdir/info/exclude"
    rm -f "$list" "$hooks/pre-commit"
    git diff --cached --quiet || echo "slim_tree: note: the index still differs from HEAD (changes staged before 'on')"
    echo "slim_tree: off"
    ;;
  *) echo "usage: bash tools/device/slim_tree.sh on [EXPERIMENT...] | off (got '${1:-}')" >&2; exit 2 ;;
esac
