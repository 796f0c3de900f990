#!/usr/bin/env bash
# Device step 2..: train the four tunnel experts and HP's go2_posture controller side by side on one GPU
# (one process each: the env step is launch-bound, so concurrent processes fill the GPU), each for BUDGET s
# of wall time, then bring back the newest checkpoints. RESUME=1 continues each from its newest run.
set -u
source tools/device/common.sh
budget=${1:-520}
if [ "${PRE_BENCH:-0}" = 1 ]; then  # one clean throughput row first (it also compiles the kernels the runs use)
  timeout ${BENCH_TIMEOUT:-240} python3 benchmarks/env_throughput.py --task squid_circle --num_envs 4096 --device cuda:0 \
    --steps 30 --ppo_iterations 2 2>&1 | grep --line-buffered -E '^\||on NVIDIA|Error|Traceback' | tee "$OUT/bench.txt"
fi
tasks=${TASKS:-"squid_circle:4096 squid_triangle:2048 squid_half_circle:2048 squid_gap:2048 go2_posture:2048"}
for tn in $tasks; do
  task=${tn%%:*}; n=${tn##*:}
  flags=""
  if [ "${RESUME:-0}" = 1 ] && [ -n "$(latest_run $task)" ]; then flags="--resume --load_run $(basename $(latest_run $task))"; fi
  # squid_experts (every expert in one process) resumes each class's latest run itself
  # (squid_experts_<ablation> likewise: Table IV's ablation experts, runs in logs/squid_<class>_<ablation>/)
  # (a first leg of an ablation has no runs yet: it starts fresh)
  case $task in squid_experts*) flags=""; [ "${RESUME:-0}" = 1 ] && [ -n "$(latest_run squid_triangle${task#squid_experts})" ] \
    && flags="--resume";; esac
  # tunnel tasks: TUNNEL_FLAGS on top of a resumed run's saved config (its window of 256 boxes before 2026-12-17;
  # 0 sizes the window from the courses: triangle 192, gap 208, half-circle 192, circle 240 since the walls of 2026-12-17;
  # its 4 course variants per row before 2026-12-18: the task configs' num_cols since, docs/DESIGN.md deviation 13;
  # these literals copy TunnelRobotCfg / MixedCfg / ExpertsCfg .tunnel.num_cols, so keep them in step)
  # (Table IV's no-procedural-generation ablation keeps one column per class: 1, squid_experts_...: 4)
  cols=16; case $task in squid_experts_no_procedural_generation) cols=4;; *_no_procedural_generation) cols=1;;
    squid_experts*) cols=64;; squid_vrl) cols=32;; esac
  # (and the curriculum tops of 2026-12-24: the gap to 0.50 m, the circle to r 0.16 m, docs/DESIGN.md deviations 19
  # and 11; runs saved before lack them)
  tops='env.tunnel.max_difficulty={"circle":1.6,"triangle":1.65,"gap":2.0}'
  case $task in squid_*) flags="$flags ${TUNNEL_FLAGS-env.tunnel.window_size=0 env.tunnel.num_cols=$cols $tops}";; esac
  # one task's own flags on top: FLAGS_<task>, e.g. FLAGS_squid_triangle="env.tunnel.block_floor=0.85"
  task_flags="FLAGS_$task"; flags="$flags ${!task_flags:-}"
  # STEP_GRAPH=False: the torch side of the step eager (tools/device/short_lease.sh, when the CUDA test fails)
  flags="$flags ${STEP_GRAPH:+env.sim.step_graph=$STEP_GRAPH}"
  # UPDATE_GRAPH=True: squid.rl.ppo_update's graph update (short_lease.sh, when its CUDA test passes); always given,
  # since runs saved on 2026-12-24 before the graph went off by default resume with update_graph=True
  flags="$flags train.runner.update_graph=${UPDATE_GRAPH:-False}"
  # the hard limit (default: budget + 200 s, at most 570 s) keeps the call inside the 600 s a call may run when a
  # cold build runs long; a checkpoint every 50 iterations means a killed run still brings something back
  timeout -s INT ${HARD_LIMIT:-$(( budget + 200 < 570 ? budget + 200 : 570 ))} python3 squid/scripts/train.py --task=$task --num_envs $n \
    --device ${DEVICE:-cuda:0} --max_iterations 20000 --max_time $budget train.runner.save_interval=50 $flags > "$SQUID_LOGS_DIR/train_${task}_$(date +%H%M%S).log" 2>&1 &
done
wait
for f in "$SQUID_LOGS_DIR"/train_*.log; do echo "== $f"; grep -E "Learning iteration|time budget|Error|error" "$f" | tail -2; done
# squid_experts* brings its four class checkpoints back in one tar (bring_back_tar), the other tasks one file each
bring_back train $(for tn in $tasks; do t=${tn%%:*}; case $t in squid_experts*) ;; *) echo $t;; esac; done)
for tn in $tasks; do t=${tn%%:*}; case $t in squid_experts*) s=${t#squid_experts}
  bring_back_tar "$t" squid_triangle$s squid_circle$s squid_half_circle$s squid_gap$s;; esac; done
[ "${SAVE_CACHE:-1}" = 1 ] && save_kernel_cache  # SAVE_CACHE=0 when a later step of the call needs the file slot
ls -la "$OUT"
