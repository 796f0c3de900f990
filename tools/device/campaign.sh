#!/usr/bin/env bash
# One campaign leg in one device call: the four experts (train.sh, TASKS) and the student's distillation
# (distill_eval.sh, EXPERTS=0 STUDENT=0) side by side on one GPU for BUDGET s, each resumed from its newest run.
# Brings back the trainings' checkpoints, the student's (and the ablations' students', ABLATION), one tarball of every
# run's configs, events and logs, packed after all processes end, and the Warp kernel cache (8 files at most: a
# call returns no more). Usage: bash tools/device/campaign.sh BUDGET   (HARD_LIMIT: kill-after, default BUDGET + 200 s)
set -u
source tools/device/common.sh
export RUNS_TARBALL=0  # the processes below bring back their checkpoints; the one tarball is packed at the end
budget=${1:-360}
limit=${HARD_LIMIT:-$(( budget + 200 < 570 ? budget + 200 : 570 ))}
# EXPERTS_ONE=1: the four experts in one process (train.py --task=squid_experts, 4096 envs per class)
if [ "${EXPERTS_ONE:-0}" = 1 ]; then export TASKS=${TASKS:-"squid_experts:16384"}; fi
export TASKS=${TASKS:-"squid_circle:4096 squid_triangle:4096 squid_half_circle:2048 squid_gap:2048"}
# the distillation picks its teachers first; the trainings' new run folders appear later (latest_run skips
# folders without a checkpoint anyway)
# the committed student (2026-12-13) was trained with the exponential beta and 4 mini-batches: a resume keeps
# its configs, so the recipe of 2026-12-17 is given on top
# (and the collision window sized from the courses, 240 boxes for squid_mixed instead of the saved 256)
# and 8 course variants per class instead of the saved 2 (docs/DESIGN.md, deviation 13; MixedCfg.tunnel.num_cols)
# and the curriculum tops of 2026-12-24 (the gap columns to 0.50 m, the circle to r 0.16 m: docs/DESIGN.md deviations 19, 11)
tops='env.tunnel.max_difficulty={"circle":1.6,"triangle":1.65,"gap":2.0}'
export DISTILL_FLAGS=${DISTILL_FLAGS:-"train.beta.schedule=error train.algorithm.num_mini_batches=8 env.tunnel.window_size=0 env.tunnel.num_cols=32 $tops"}
# STUDENT_TRAIN=0: the student rests (it meets its targets, docs/RESULTS.md) and the card goes to Table IV's ablations
: > /tmp/campaign_distill.txt
if [ "${STUDENT_TRAIN:-1}" = 1 ]; then
  RESUME=${STUDENT_RESUME:-1} EXPERTS=0 STUDENT=0 DISTILL_LIMIT=$limit bash tools/device/distill_eval.sh "$budget" > /tmp/campaign_distill.txt 2>&1 &
fi
# ABLATION (a list): Table IV's ablations distil beside the student, each in its own experiment so that the
# student's latest_run never picks it; each leg resumes its newest run (the first starts fresh).
# single_teacher: the circle expert labels every class (the paper's). no_procedural_generation / two_layer_map:
# the student of that ablation's experts (squid_<class>_<ablation>, trained by TASKS=squid_experts_<ablation>:N),
# with the switches of squid/eval/evaluate.py ABLATION_SWITCHES. Each brings back its checkpoint: TASKS may then
# bring back the rest of the 8 files (a squid_experts* process's four checkpoints come in one tar).
for abl in ${ABLATION:-}; do
  case $abl in
    single_teacher) extra="train.runner.single_teacher=circle"; suffix="";;
    no_procedural_generation) extra="train.runner.teacher_ablation=$abl env.tunnel.num_cols=4 env.tunnel.seed=7"; suffix=_$abl;;
    two_layer_map) extra="train.runner.teacher_ablation=$abl env.height_scan.ceiling_layer=True"; suffix=_$abl;;
    *) echo "campaign: unknown ABLATION '$abl' (allowed: single_teacher no_procedural_generation two_layer_map)"; continue;;
  esac
  exp=squid_student_$abl
  STUDENT_EXP=$exp TEACHER_SUFFIX=$suffix RESUME=1 EXPERTS=0 STUDENT=0 DISTILL_LIMIT=$limit \
    DISTILL_FLAGS="$DISTILL_FLAGS train.runner.experiment_name=$exp $extra" \
    bash tools/device/distill_eval.sh "$budget" > /tmp/campaign_ablation_$abl.txt 2>&1 &
done
sleep 3
RESUME=1 HARD_LIMIT=$limit bash tools/device/train.sh "$budget" > /tmp/campaign_train.txt 2>&1
wait
runs_tarball campaign
# a call returns 64 MiB and 8 files at most: the kernel cache (10-16 MB, perhaps in two parts; carried in anyway)
# goes first when the rest needs the room or the file slots (three ablations' checkpoints beside it)
total=$(du -cb "$OUT"/* 2>/dev/null | tail -1 | cut -f1); files=$(ls "$OUT" | wc -l)
if ls "$OUT"/warp_cache.tgz* > /dev/null 2>&1 && { [ "${total:-0}" -gt 62000000 ] || [ "$files" -gt 8 ]; }; then
  echo "campaign: $total bytes in $files files to bring back; the kernel cache stays behind"; rm "$OUT"/warp_cache.tgz*
fi
cat /tmp/campaign_distill.txt
for abl in ${ABLATION:-}; do [ -f /tmp/campaign_ablation_$abl.txt ] && cat /tmp/campaign_ablation_$abl.txt; done
cat /tmp/campaign_train.txt
ls -la "$OUT"
