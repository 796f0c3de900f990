#!/usr/bin/env bash
# The end of a lease: the protocol's evaluation of what the lease trained, on both trial seeds, in one call.
# One process per seed x tunnel class for the policies that see every class (the student and, once trained,
# V-RL), one per seed for each expert named in EXPERT_CLASSES (those whose checkpoints moved this lease), and
# the student's real-world scenarios (seed 0). All run at once: evaluation is launch-bound, so concurrent
# processes share the GPU well (2026-12-17: 67-79 s per class, four at once).
# Brings back one tarball of result folders and logs; merge them here with `python -m squid.eval.merge`.
# HP_SEEDS (default none): HP (go2_posture behind the planner) on every class for these seeds, one process per seed x
# class, for a lease that trained go2_posture (its other seeds run on the CPU afterwards).
# Usage: bash tools/device/eval_all.sh   (SEEDS, EXPERT_CLASSES, HP_SEEDS, SCENARIO_SEEDS, TRIALS, EVAL_TIMEOUT, SCENARIOS=0, VRL=0, ABLATIONS=0 to skip)
set -u
source tools/device/common.sh
name=${NAME:-gpu_$(date +%Y-%m-%d)}
mkdir -p /tmp/results
learned="student=$(latest_run squid_student)"
# VRL=0 leaves V-RL out (when the lease did not train it, its last evaluation stands)
[ "${VRL:-1}" = 1 ] && [ -n "$(latest_run squid_vrl)" ] && learned="$learned vrl=$(latest_run squid_vrl)"
# Table IV's single-teacher ablation, once it has a run (campaign.sh ABLATION=single_teacher): an ablation of the student
abl=""
[ "${ABLATIONS:-1}" = 1 ] && [ -n "$(latest_run squid_student_single_teacher)" ] && \
  abl="--ablations single_teacher=$(latest_run squid_student_single_teacher)"
evaluate() { evaluate_bg "$1" "$@"; }  # evaluate NAME ARGS...: the log is named as the result folder
for s in ${SEEDS:-0 1}; do
  for c in circle triangle half_circle gap; do
    evaluate ${name}_seed${s}_learned_$c --policies $learned $abl --classes $c --trials ${TRIALS:-50} --seed $s
  done
  for c in ${EXPERT_CLASSES-triangle}; do  # EXPERT_CLASSES="": no expert moved this lease
    evaluate ${name}_seed${s}_expert_$c --policies $c=$(latest_run squid_$c) --classes $c --trials ${TRIALS:-50} --seed $s
  done
done
for s in ${HP_SEEDS:-}; do
  [ -n "$(latest_run go2_posture)" ] || break
  for c in circle triangle half_circle gap; do
    evaluate ${name}_seed${s}_hp_$c --policies hp=hp:$(latest_run go2_posture) --classes $c --trials ${TRIALS:-50} --seed $s
  done
done
# SCENARIO_SEEDS (default 0): the real-world scenarios' seeds (seed 0's folder keeps its old name)
if [ "${SCENARIOS:-1}" = 1 ]; then
  for s in ${SCENARIO_SEEDS:-0}; do
    sfx=""; [ "$s" = 0 ] || sfx=_seed$s
    evaluate ${name}_scenarios$sfx --policies $learned --scenarios all --trials 10 --seed $s
  done
fi
wait
for f in "$SQUID_LOGS_DIR"/eval_${name}_*.log; do echo "== $(basename $f)"; tail -n 2 "$f"; done
cp "$SQUID_LOGS_DIR"/eval_${name}_*.log /tmp/results/ 2>/dev/null
tar -C /tmp -czf "$OUT/results.tgz" results
ls -la "$OUT"
