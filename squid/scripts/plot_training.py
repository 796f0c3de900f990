"""Plot a run's learning curves from its tensorboard events into a PNG.

    python squid/scripts/plot_training.py logs/go2_flat/<run> --out docs/figures/go2_flat_curves.png
"""

import argparse
import glob
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

DEFAULT_TAGS = ["Train/mean_reward", "Episode/tracking_lin_vel", "Episode/tracking_ang_vel", "Perf/total_fps"]


def plot_run(run_dir: str, out: str, tags: list[str], title: str | None = None) -> str:
    """Write a grid of the run's scalar curves (one panel per tag present) to ``out``; return it."""
    events = sorted(glob.glob(os.path.join(run_dir, "events.out.tfevents.*")))
    if not events:
        raise FileNotFoundError(f"no tensorboard events in {run_dir}")
    acc = EventAccumulator(events[-1], size_guidance={"scalars": 0})
    acc.Reload()
    present = [t for t in tags if t in acc.Tags()["scalars"]]
    if not present:
        raise ValueError(f"none of {tags} in {run_dir}; available: {sorted(acc.Tags()['scalars'])}")
    cols = min(3, len(present))
    rows = (len(present) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax, tag in zip(axes.flat, present):
        ev = acc.Scalars(tag)
        ax.plot([e.step for e in ev], [e.value for e in ev], lw=1.2)
        ax.set_title(tag, fontsize=9)
        ax.set_xlabel("iteration", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(present):]:
        ax.axis("off")
    fig.suptitle(title or os.path.relpath(run_dir), fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


if __name__ == "__main__":
    p = argparse.ArgumentParser(description="Plot a run's learning curves.")
    p.add_argument("run_dir")
    p.add_argument("--out", required=True)
    p.add_argument("--tags", nargs="+", default=DEFAULT_TAGS)
    p.add_argument("--title", default=None)
    a = p.parse_args()
    print(plot_run(a.run_dir, a.out, a.tags, a.title))
