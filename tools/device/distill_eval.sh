#!/usr/bin/env bash
# Device step 3: distill the student from the newest expert of each class (BUDGET s) while the experts and
# HP (go2_posture through the planner) are evaluated, one process per tunnel class; then evaluate the
# student the same way. Results of the per-class processes merge on the CPU (evaluate.py --merge).
# Brings back the student's checkpoint and one tarball of results, configs, events and logs.
# EXPERTS=0 skips the experts' and HP's evaluation, STUDENT=0 the student's; DISTILL_LIMIT (default budget +
# 200 s, at most 560 s) stops a distillation whose env build runs long, with a checkpoint every 25 iterations.
# DISTILL_FLAGS: more distill.py arguments (a resume keeps the resumed run's configs: overrides go here);
# STEP_GRAPH=False steps the distillation's env eagerly (as train.sh does for the trainings).
# STUDENT_EXP (default squid_student): the experiment the distillation writes, resumes and brings back; an
# ablation's own (campaign.sh ABLATION=single_teacher) passes train.runner.experiment_name=$STUDENT_EXP with it.
set -u
source tools/device/common.sh
budget=${1:-240}  # 0: evaluate only
name=${NAME:-gpu_$(date +%Y-%m-%d)}
classes="circle triangle half_circle gap"
mkdir -p /tmp/results
export EVAL_TIMEOUT=${EVAL_TIMEOUT:-3000}  # evaluate_bg's kill-after: these evaluations share the GPU with a distillation
# TEACHER_SUFFIX=_<ablation>: Table IV's expert ablations distil from squid_<class>_<ablation> (campaign.sh ABLATION)
ts=${TEACHER_SUFFIX:-}
teachers="$(latest_run squid_circle$ts) $(latest_run squid_triangle$ts) $(latest_run squid_half_circle$ts) $(latest_run squid_gap$ts)"
exp=${STUDENT_EXP:-squid_student}
resume=""  # RESUME=1 continues the newest run of $exp (its teachers: --teachers below, the newest of each expert)
[ "${RESUME:-0}" = 1 ] && [ -n "$(latest_run $exp)" ] && resume="--resume --load_run $(basename $(latest_run $exp))"
limit=${DISTILL_LIMIT:-$(( budget + 200 < 560 ? budget + 200 : 560 ))}
[ "$budget" -gt 0 ] && timeout -s INT $limit python3 squid/scripts/distill.py --teachers $teachers --num_envs ${DISTILL_ENVS:-4096} --device ${DEVICE:-cuda:0} \
  --max_iterations 20000 --max_time $budget train.runner.save_interval=25 $resume ${DISTILL_FLAGS:-} ${STEP_GRAPH:+env.sim.step_graph=$STEP_GRAPH} > "$SQUID_LOGS_DIR/distill_$exp.log" 2>&1 &
policies="circle=$(latest_run squid_circle) triangle=$(latest_run squid_triangle) half_circle=$(latest_run squid_half_circle)"
policies="$policies gap=$(latest_run squid_gap) hp=hp:$(latest_run go2_posture)"
for c in $classes; do
  [ "${EXPERTS:-1}" = 1 ] || break
  evaluate_bg experts_$c ${name}_experts_$c --policies $policies --classes $c --trials ${TRIALS:-50} ${EVAL_FLAGS:-}
done
wait
[ "$budget" -gt 0 ] && grep -E "Learning iteration|time budget|exported|Error|error" "$SQUID_LOGS_DIR/distill_$exp.log" | tail -3
[ "${EXPERTS:-1}" = 1 ] && tail -n 2 "$SQUID_LOGS_DIR"/eval_experts_*.log
# then the learned policies that see every class: the student and, once trained (train.sh TASKS=squid_vrl:N), V-RL
learned="student=$(latest_run squid_student)"
[ -n "$(latest_run squid_vrl)" ] && learned="$learned vrl=$(latest_run squid_vrl)"
if [ "${STUDENT:-1}" = 1 ] && [ -n "$(latest_run squid_student)" ]; then
  for c in $classes; do
    evaluate_bg student_$c ${name}_student_$c --policies $learned --classes $c --trials ${TRIALS:-50} ${EVAL_FLAGS:-}
  done
  wait
  tail -n 2 "$SQUID_LOGS_DIR"/eval_student_*.log
fi
cp "$SQUID_LOGS_DIR"/eval_*.log /tmp/results/ 2>/dev/null
# a distillation-only call (EXPERTS=0 STUDENT=0) brings back no results tarball: a call returns at most 8 files
# (nor one left in /tmp/results by an earlier call on the warm machine)
if [ "${EXPERTS:-1}" = 1 ] || [ "${STUDENT:-1}" = 1 ]; then
  [ -n "$(ls -A /tmp/results 2>/dev/null)" ] && tar -C /tmp -czf "$OUT/results.tgz" results
fi
[ "$budget" -gt 0 ] && bring_back "distill_$exp" "$exp"
ls -la "$OUT"
