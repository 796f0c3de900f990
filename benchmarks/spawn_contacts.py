"""Do trials begin in contact? Spawn every evaluation trial (the protocol's layout, courses and seed), hold the
default joint pose for one policy step, and count per class x band the trials that a reset-causing failure ends
there (contact: a base or head force above the termination threshold; tilt), with the body that took the force.
Policy-independent: the action is zero (the default pose), so it measures the spawn, not a policy.

    python benchmarks/spawn_contacts.py --classes circle half_circle triangle gap --trials 10 --seed 0
    python benchmarks/spawn_contacts.py --entry_length 0.5   # the entry of before 2026-12-20
"""

import argparse
import os
import sys
from collections import Counter

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def spawn_failures(tunnel_class: str, bands: list[str], trials: int, seed: int, device: str):
    """Return per band (failed at the first step, trials, Counter of the bodies with the largest force)."""
    from squid.eval.policies import make_kind
    from squid.eval.protocol import FAILURE_REASONS, Protocol, build_env, eval_env_cfg, make_layout, start_trials
    from squid.runs.run import Run
    from squid.envs import task_registry
    from squid.utils.config import class_to_dict

    task = "squid_" + tunnel_class
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    run = Run(run_dir="", checkpoint=None, label="spawn", config={"task": task, "env_cfg": class_to_dict(env_cfg),
                                                                      "train_cfg": class_to_dict(train_cfg)})
    proto = Protocol(classes=[tunnel_class], bands=bands, trials=trials, seed=seed, device=device)
    lay = make_layout(trials, bands, seed, proto.max_variants)
    env = build_env(task, eval_env_cfg(run, make_kind(run), tunnel_class, lay, proto, len(lay.row)))
    start_trials(env, lay.row, lay.col, lay.speed, seed)
    labels = env.scene.shape_body_labels
    with torch.inference_mode():
        _, _, dones, _ = env.step(torch.zeros(env.num_envs, env.num_actions, device=env.device))
        failed = torch.zeros_like(dones, dtype=torch.bool)
        for r in FAILURE_REASONS:  # the reasons the evaluation counts as a failure
            failed |= env.termination_reasons[r].bool()
        force = torch.linalg.vector_norm(env.contact_forces, dim=-1) * env.body_term_shapes
    out = {}
    for b, band in enumerate(bands):
        sel = torch.as_tensor(lay.row == b, device=failed.device)
        bodies = Counter()
        for i in torch.nonzero(failed & sel).flatten().tolist():
            j = int(torch.argmax(force[i]))
            bodies[labels[j]] += 1
        out[band] = (int((failed & sel).sum()), int(sel.sum()), bodies)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--classes", nargs="+", default=["circle", "half_circle", "triangle", "gap"])
    p.add_argument("--bands", nargs="+", default=["low", "medium", "high"])
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="cpu")
    p.add_argument("--entry_length", type=float, default=None, help="[m] CourseOptions.entry_length (default: today's)")
    a = p.parse_args()
    if a.entry_length is not None:  # every course the envs build takes this entry (their options come from here)
        import dataclasses
        from squid.envs.squid import tunnel_terrain
        own = tunnel_terrain.course_options
        tunnel_terrain.course_options = lambda tcfg: dataclasses.replace(own(tcfg), entry_length=a.entry_length).check()
    print("| class | band | trials ended at the first step | body with the largest force (count) |")
    print("|---|---|---|---|")
    for cls in a.classes:
        for band, (k, n, bodies) in spawn_failures(cls, a.bands, a.trials, a.seed, a.device).items():
            where = ", ".join(f"{name} {c}" for name, c in bodies.most_common()) or "–"
            print(f"| {cls} | {band} | {k} / {n} | {where} |", flush=True)


if __name__ == "__main__":
    main()
