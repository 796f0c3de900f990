"""How does an expert do on the rows of its own training grid? Run it under the evaluation protocol (deterministic
actor, no observation noise, no pushes, the protocol's speeds and seeds) on chosen curriculum rows of the grid its
run trains on (its saved tunnel config: block floor, approach, rows, course variants), and print per row the
success, failure and time-out rates, the courses' mean block size and where the failed trials ended.

Why: the training log's ``tunnel/<class>/high/success`` averages every row whose top difficulty lies in the band,
and the rows below the top are mostly easier than the evaluation's band courses (2026-12-22: the triangle's 0.92
in training against 38 % in the evaluation; rows 4 / 5 of its grid 100 / 42 % here).

    python benchmarks/training_rows.py logs/squid_triangle/2026-12-22_04-46-43 --rows 4 5 --trials 40 --seed 0
    python benchmarks/training_rows.py logs/squid_student/2026-12-22_06-45-50 --tunnel_class gap --rows 3 4 5
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def row_table(run_path: str, rows: list[int], trials: int, seed: int, device: str = "cpu",
              tunnel_class: str | None = None, overrides: list[str] | None = None) -> list[dict]:
    """Return one dict per row: success / failed / timeout rates, the mean of the blocks' main parameter
    (``size_key``, ``size``), failed trials' end sections.

    A run whose grid holds several classes (the student, V-RL) needs ``tunnel_class``: the trials then run on
    that class's columns of the run's own grid (the courses it trained on, not a one-class grid's)."""
    from squid.eval.policies import load_policy_run, make_kind
    from squid.eval.protocol import Protocol, build_env, eval_env_cfg, make_layout, run_episodes, start_trials
    from squid.eval.sections import trial_sections
    from squid.tunnels.registry import MAIN_PARAMETER

    run = load_policy_run(run_path, None)
    kind = make_kind(run)
    saved = run.config["env_cfg"]["tunnel"]
    classes = list(saved["tunnel_classes"])
    if tunnel_class is None and len(classes) != 1:
        raise ValueError(f"{run_path} trains on {classes}: name one with --tunnel_class")
    cls = tunnel_class or classes[0]
    if cls not in classes:
        raise ValueError(f"tunnel_class={cls!r} is not in the run's grid; allowed: {', '.join(classes)}")
    num_rows, num_cols = int(saved["num_rows"]), int(saved["num_cols"])
    own_cols = np.array([j for j in range(num_cols) if classes[j % len(classes)] == cls])  # columns cycle classes
    bad = [r for r in rows if not 0 <= r < num_rows]
    if bad:
        raise ValueError(f"rows {bad} are outside the run's grid, rows 0..{num_rows - 1}")
    protocol = Protocol(classes=[cls], bands=["high"], trials=trials, seed=seed, device=device,
                        overrides=list(overrides or []))  # env.<path>=value, applied as evaluate.py's
    layout = make_layout(trials, ["low"] * len(rows), seed, len(own_cols))  # one layout row per grid row asked
    cfg = eval_env_cfg(run, kind, cls, layout, protocol, len(layout.row))
    t = cfg.tunnel  # the evaluation's tunnel section with the run's training grid put back
    for key in ("tunnel_classes", "num_rows", "num_cols", "num_blocks", "block_floor", "block_floor_by_class",
                "training_approach", "max_difficulty", "seed"):
        if key in saved:
            setattr(t, key, saved[key])
    t.bands = []
    env = build_env(kind.eval_task(), cfg)
    grid_rows, grid_cols = np.asarray(rows)[layout.row], own_cols[layout.col]
    start_trials(env, grid_rows, grid_cols, layout.speed, seed)
    rec = run_episodes(env, kind.build(env))
    courses = env.terrain.grid.courses
    ends = trial_sections(courses, grid_rows, grid_cols, rec["progress"])
    size_key = MAIN_PARAMETER[cls]  # the block parameter Table I's difficulty reads
    out = []
    for r in rows:
        m = grid_rows == r
        lost = ends[m & ~rec["success"]]
        names, counts = np.unique(lost, return_counts=True)
        sizes = [b[size_key] for j in own_cols for b in courses[r][j].params]
        by_col = {int(j): (int(rec["success"][m & (grid_cols == j)].sum()), int((m & (grid_cols == j)).sum()))
                  for j in np.unique(grid_cols[m])}  # course variant (grid column) -> (passed, trials)
        out.append({"row": r, "difficulty": float(env.terrain.grid.difficulty[r, own_cols[0]]), "trials": int(m.sum()),
                    "success": float(rec["success"][m].mean()), "failed": float(rec["failed"][m].mean()),
                    "timeout": float(rec["timeout"][m].mean()), "size_key": size_key, "size": float(np.mean(sizes)),
                    "ends": dict(zip(names.tolist(), counts.tolist())), "by_col": by_col})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="an expert's run folder or model_<it>.pt")
    ap.add_argument("--rows", type=int, nargs="+", default=[4, 5])
    ap.add_argument("--trials", type=int, default=40, help="trials per row (over the row's course variants)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--tunnel_class", default=None, help="the class's columns of a several-class run's grid")
    ap.add_argument("overrides", nargs="*", help="env.<path>=value on top of the protocol (e.g. env.noise.add_noise=True)")
    a = ap.parse_intermixed_args()  # overrides may follow the options
    rows = row_table(a.run, a.rows, a.trials, a.seed, a.device, a.tunnel_class, a.overrides)
    print(f"| row | d | trials | success | failed | time-out | mean block {rows[0]['size_key']} [m] | failed trials ended in "
          "| passed per grid column |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ends = ", ".join(f"{k} {v}" for k, v in r["ends"].items()) or "-"
        print(f"| {r['row']} | {r['difficulty']:.2f} | {r['trials']} | {100 * r['success']:.0f} % | "
              f"{100 * r['failed']:.0f} % | {100 * r['timeout']:.0f} % | {r['size']:.3f} | {ends} | "
              + " ".join(f"{j}:{p}/{n}" for j, (p, n) in r["by_col"].items()) + " |")


if __name__ == "__main__":
    main()
