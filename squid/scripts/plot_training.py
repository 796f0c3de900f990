"""Plot learning curves from tensorboard events into a PNG.

    python squid/scripts/plot_training.py logs/go2_flat/<run> --out docs/figures/go2_flat_curves.png
    python squid/scripts/plot_training.py logs/squid_circle/<run1> logs/squid_circle/<run2> --out circle.png \
        --metrics_out logs/squid_circle/<run2>/metrics.json
    python squid/scripts/plot_training.py --curve circle=logs/squid_circle/* --curve gap=logs/squid_gap/* \
        --tags Train/mean_reward --out experts.png
    python squid/scripts/plot_training.py logs/squid_student/<run> --monitors --out student_vs_teacher.png

Run folders given together are one training resumed across folders (``--resume`` starts a new folder): their
scalars are joined by iteration. ``--curve LABEL=GLOB`` draws several such trainings into the same panels.
"""

import argparse
import glob
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

DEFAULT_TAGS = ["Train/mean_reward", "Episode/tracking_lin_vel", "Episode/tracking_ang_vel", "Perf/total_fps"]


def load_scalars(run_dirs: list[str]) -> dict[str, list[tuple[int, float]]]:
    """Return tag -> [(iteration, value)] over every events file of ``run_dirs``; later runs win on a repeat."""
    files = [f for d in run_dirs for f in sorted(glob.glob(os.path.join(d, "events.out.tfevents.*")))]
    if not files:
        raise FileNotFoundError(f"no tensorboard events in {', '.join(run_dirs)}")
    series: dict[str, dict[int, float]] = {}
    for f in files:
        acc = EventAccumulator(f, size_guidance={"scalars": 0})
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            series.setdefault(tag, {}).update({e.step: e.value for e in acc.Scalars(tag)})
    return {tag: sorted(s.items()) for tag, s in series.items()}


def final_metrics(run_dirs: list[str]) -> dict:
    """Return the last value of every scalar and the last iteration of a (resumed) run, for metrics.json."""
    series = load_scalars(run_dirs)
    last = {tag: s[-1][1] for tag, s in series.items()}
    steps = [s[-1][0] for tag, s in series.items() if not tag.endswith("/time")]  # "/time" tags step in seconds
    return {"iteration": max(steps), "runs": [os.path.basename(os.path.normpath(d))
            for d in run_dirs], "last": last}


def plot_curves(curves: dict[str, list[str]], out: str, tags: list[str], title: str | None = None) -> str:
    """Write a grid with one panel per tag and one line per curve (label -> run folders) to ``out``."""
    data = {label: load_scalars(dirs) for label, dirs in curves.items()}
    present = [t for t in tags if any(t in d for d in data.values())]
    if not present:
        available = sorted({t for d in data.values() for t in d})
        raise ValueError(f"none of {tags} in the runs; available: {available}")
    cols = min(3, len(present))
    rows = (len(present) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax, tag in zip(axes.flat, present):
        for label, d in data.items():
            if tag in d:
                steps, values = zip(*d[tag])
                ax.plot(steps, values, lw=1.2, label=label if len(data) > 1 else None)
        ax.set_title(tag, fontsize=9)
        ax.set_xlabel("iteration", fontsize=8)
        ax.grid(alpha=0.3)
        if len(data) > 1:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(present):]:
        ax.axis("off")
    fig.suptitle(title or ", ".join(curves), fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_run(run_dir: str | list[str], out: str, tags: list[str], title: str | None = None) -> str:
    """Plot one training (a run folder, or the folders of a resumed run) into ``out``; return it."""
    dirs = [run_dir] if isinstance(run_dir, str) else list(run_dir)
    return plot_curves({os.path.relpath(dirs[-1]): dirs}, out, tags, title or os.path.relpath(dirs[-1]))


def plot_monitors(run_dirs: list[str], out: str, title: str | None = None) -> str:
    """Draw the DAgger monitor envs' success per tunnel class (``DAgger/<class>/{student,teacher}_success``): one
    panel per class, the student against its teacher over the iterations (a resumed student: its folders in order)."""
    series = load_scalars(run_dirs)
    classes = sorted({t.split("/")[1] for t in series if t.startswith("DAgger/") and t.endswith("_success")})
    if not classes:
        raise ValueError(f"no DAgger/<class>/student_success scalars in {', '.join(run_dirs)} "
                         f"(students distilled with runner.monitor_fraction > 0 log them)")
    fig, axes = plt.subplots(1, len(classes), figsize=(3.4 * len(classes), 2.9), squeeze=False)
    for ax, name in zip(axes.flat, classes):
        for who, style in (("teacher", "--"), ("student", "-")):
            tag = f"DAgger/{name}/{who}_success"
            if tag in series:
                steps, values = zip(*series[tag])
                ax.plot(steps, values, style, lw=1.3, label=who)
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("DAgger iteration", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes.flat[0].set_ylabel("success (last 10 iterations)", fontsize=8)
    fig.suptitle(title or f"student against teacher: {os.path.relpath(run_dirs[-1])}", fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _parse_curve(text: str) -> tuple[str, list[str]]:
    label, sep, pattern = text.partition("=")
    dirs = sorted(d for d in glob.glob(pattern) if os.path.isdir(d))
    if not sep or not dirs:
        raise argparse.ArgumentTypeError(f"--curve {text!r}: expected LABEL=GLOB matching run folders")
    return label, dirs


if __name__ == "__main__":
    p = argparse.ArgumentParser(description="Plot learning curves of one run (or a resumed chain) or several.")
    p.add_argument("run_dirs", nargs="*", help="run folders of one training, in order")
    p.add_argument("--curve", action="append", type=_parse_curve, default=[], help="LABEL=GLOB of run folders")
    p.add_argument("--out", required=True)
    p.add_argument("--tags", nargs="+", default=DEFAULT_TAGS)
    p.add_argument("--title", default=None)
    p.add_argument("--metrics_out", default=None, help="also write the final values of the run folders as JSON")
    p.add_argument("--monitors", action="store_true",
                   help="a student's run folders: its success per class against its teacher's (DAgger monitor envs)")
    a = p.parse_args()
    if bool(a.run_dirs) == bool(a.curve):
        p.error("give run folders or --curve LABEL=GLOB (one of the two)")
    if a.monitors:
        print(plot_monitors(a.run_dirs, a.out, a.title))
    elif a.curve:
        print(plot_curves(dict(a.curve), a.out, a.tags, a.title))
    else:
        print(plot_run(a.run_dirs, a.out, a.tags, a.title))
        if a.metrics_out:
            with open(a.metrics_out, "w") as f:
                json.dump(final_metrics(a.run_dirs), f, indent=1, sort_keys=True)
            print(a.metrics_out)
