"""How a policy's evaluation trials end: per trial, the ending step and reason, and for every trial that did not
succeed (time-outs too) the body that took the largest force and the base's pose in the step before (floor and
ceiling clearance over the centreline, roll, pitch; positive pitch = nose down). The trials are the protocol's
(same layout, seed, commands and courses): every band is simulated, as evaluate.py does, because a band's
courses and each env's draws depend on the whole layout (a grid of one band holds other courses); the table
shows the requested band.

    python benchmarks/failure_poses.py logs/squid_triangle/<run> --tunnel_class triangle --band low --trials 50 --seed 0
    python benchmarks/failure_poses.py logs/squid_student/<run> --scenario real_gap --trials 10 --trace real_gap:0

``--trace medium:4`` also prints, every ``--trace_every`` steps of the first ``--trace_steps``, the first trial on
that band's course: what the policy is told (commanded forward speed, yaw rate) and what it does (forward
velocity, base clearance, roll, pitch, action size, feet in contact, progress), to see how a stall begins.
"""

import argparse
import math
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="run folder of a tunnel policy")
    p.add_argument("--tunnel_class", default="triangle")
    p.add_argument("--band", default="low", choices=("low", "medium", "high", "all"))
    p.add_argument("--trials", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="cpu")
    p.add_argument("--scenario", default="", help="a real-world scenario (e.g. real_gap) instead of the class's bands")
    p.add_argument("--trace", default="", help="BAND:COURSE, e.g. medium:4: a per-step table of its first trial")
    p.add_argument("--trace_steps", type=int, default=150)
    p.add_argument("--trace_every", type=int, default=5)
    p.add_argument("overrides", nargs="*", help="env.<path>=value for every trial, e.g. env.tunnel.scenario_approach=False")
    a = p.parse_intermixed_args()
    from squid.eval.policies import load_policy_run, make_kind
    from squid.eval.protocol import Protocol, build_env, eval_env_cfg, make_layout, start_trials

    run = load_policy_run(a.run)
    prot = Protocol(classes=[a.tunnel_class], trials=a.trials, seed=a.seed, device=a.device,
                    overrides=list(a.overrides))  # every band
    if a.scenario:  # as evaluate.py --scenarios runs it: its class, its fixed course, one "band" named after it
        from squid.eval.scenarios import scenario_protocol

        prot = scenario_protocol(prot, a.scenario)
        a.tunnel_class, a.band = prot.classes[0], "all"
    kind, lay = make_kind(run), make_layout(a.trials, prot.bands, a.seed, prot.max_variants)
    n = len(lay.row)
    env = build_env(kind.eval_task(), eval_env_cfg(run, kind, a.tunnel_class, lay, prot, n))
    start_trials(env, lay.row, lay.col, lay.speed, a.seed)
    actor, obs = kind.build(env), env.get_observations()
    labels = env.scene.shape_body_labels
    end, why, pose = np.full(n, -1), [""] * n, [""] * n
    traced, trace = trace_index(a.trace, lay), []
    with torch.inference_mode():
        for k in range(int(env.max_episode_length) + 1):
            floor, ceil, g = env.floor_clearance.clone(), env.ceiling_clearance.clone(), env.projected_gravity.clone()
            best = env.progress.clone()
            act = actor(obs)
            if traced is not None and k < a.trace_steps and k % a.trace_every == 0:
                trace.append(trace_row(env, traced, k, act))
            obs, _, dones, _ = env.step(act)
            force = torch.linalg.vector_norm(env.contact_forces, dim=-1) * env.body_term_shapes
            for i in torch.nonzero(dones & torch.as_tensor(end < 0, device=dones.device)).flatten().tolist():
                end[i] = k
                why[i] = ",".join(r for r, v in env.termination_reasons.items() if bool(v[i])) or \
                    ("success" if bool(env.success_buf[i]) else "timeout")
                j = int(torch.argmax(force[i]))
                roll, pitch = roll_pitch_deg(g[i])
                pose[i] = (f"{labels[j]} | {float(force[i, j]):.0f} | {float(floor[i]):.3f} | {float(ceil[i]):.3f} | "
                           f"{roll:.0f} | {pitch:.0f} | {float(best[i]):.2f}")
            if (end >= 0).all():
                break
    shown = [i for i in range(n) if a.band == "all" or lay.bands[lay.row[i]] == a.band]
    print(f"{run.checkpoint}: {a.scenario or a.tunnel_class} {a.band}, {len(shown)} trials, seed {a.seed}")
    print("| band | trial | course | end step | ended by | body | force [N] | floor clr [m] | ceiling clr [m] | roll [deg] "
          "| pitch [deg] | progress [m] |")
    print("|---|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|")
    for i in shown:
        # time-outs too: a Go2 standing still at the entry with a body pressed on a wall below the termination
        # force is jammed, one without any such contact chose to stand
        detail = pose[i] if why[i] != "success" else "| | | | | |"
        print(f"| {lay.bands[lay.row[i]]} | {lay.trial[i]} | {lay.col[i]} | {end[i]} | {why[i]} | {detail} |")
    if traced is not None:
        print(f"\ntrace of trial {lay.trial[traced]} ({a.trace}), ended at step {end[traced]} by {why[traced]}")
        print("| step | cmd vx [m/s] | cmd yaw [rad/s] | vx [m/s] | floor clr [m] | roll [deg] | pitch [deg] "
              "| abs action mean | feet down | progress [m] |")
        print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        print("\n".join(trace))


def roll_pitch_deg(g: torch.Tensor) -> tuple[float, float]:
    """Return the base's roll and pitch [deg] (positive pitch = nose down) from its projected gravity ``g`` (3,)."""
    roll = math.degrees(math.atan2(float(g[1]), -float(g[2])))
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, float(g[0])))))
    return roll, pitch


def trace_index(spec: str, lay) -> int | None:
    """Return the env index of the first trial on ``BAND:COURSE`` (None for an empty spec)."""
    if not spec:
        return None
    band, col = spec.split(":")
    hits = [i for i in range(len(lay.row)) if lay.bands[lay.row[i]] == band and lay.col[i] == int(col)]
    if not hits:
        raise SystemExit(f"--trace {spec}: no trial on band {band!r} course {col} (bands {sorted(set(lay.bands))})")
    return hits[0]


def trace_row(env, i: int, k: int, act: torch.Tensor) -> str:
    """One row of the trace table for env ``i`` before step ``k`` (``act``: the actions about to be applied)."""
    roll, pitch = roll_pitch_deg(env.projected_gravity[i])
    return (f"| {k} | {float(env.commands[i, 0]):.2f} | {float(env.commands[i, 2]):.2f} | "
            f"{float(env.base_lin_vel[i, 0]):.2f} | {float(env.floor_clearance[i]):.3f} | {roll:.0f} | {pitch:.0f} | "
            f"{float(act[i].abs().mean()):.2f} | {int(env.foot_contact[i].sum())} | {float(env.progress[i]):.2f} |")


if __name__ == "__main__":
    main()
