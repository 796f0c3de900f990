"""The paper's evaluation figures as PNG: success vs difficulty (Fig. 5), radar per band (Fig. 6), ablations (Table IV)."""

from __future__ import annotations

import math
import os

import numpy as np

from squid.tunnels import BANDS

RADAR_AXES = (("time_per_segment", "completion time"), ("collisions_per_m", "collision freq."),
              ("energy_per_m", "energy"))


def _plt():
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt

    return plt


def _policies(rows) -> list[str]:
    return list(dict.fromkeys(r["policy"] for r in rows))


def success_vs_difficulty(rows: list[dict], out_dir: str) -> dict[str, str]:
    """Plot success rate (Wilson 95 % bars) against band, one panel per class, one line per policy."""
    plt = _plt()
    classes = list(dict.fromkeys(r["tunnel_class"] for r in rows))
    fig, axes = plt.subplots(1, len(classes), figsize=(3.6 * len(classes), 3.2), squeeze=False, sharey=True)
    for ax, cls in zip(axes[0], classes):
        for p in _policies(rows):
            sel = [r for r in rows if r["policy"] == p and r["tunnel_class"] == cls]
            sel.sort(key=lambda r: BANDS.index(r["band"]))
            x = [BANDS.index(r["band"]) for r in sel]
            y = np.array([r["success"] for r in sel]) * 100
            err = np.array([[r["success"] - r["success_lo"], r["success_hi"] - r["success"]] for r in sel]).T * 100
            ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=p)
        ax.set_xticks(range(len(BANDS)), BANDS)
        ax.set_title(cls)
        ax.set_ylim(-5, 105)
        ax.set_xlabel("difficulty")
    axes[0][0].set_ylabel("success rate [%]")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(out_dir, "success_vs_difficulty.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {"fig_success": path}


def inverted_scores(values: dict[str, float]) -> dict[str, float]:
    """Return best / value per policy (1 = best, larger is better; NaN where the value is missing)."""
    finite = [v for v in values.values() if v is not None and math.isfinite(v) and v > 0]
    best = min(finite) if finite else math.nan
    return {p: (best / v if v is not None and math.isfinite(v) and v > 0 else math.nan) for p, v in values.items()}


def _finite_mean(values) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def radar(rows: list[dict], out_dir: str) -> dict[str, str]:
    """Plot one radar per band of completion time, collisions/m and energy/m (class means), inverted: best / value."""
    plt = _plt()
    bands = [b for b in BANDS if any(r["band"] == b for r in rows)]
    angles = np.linspace(0, 2 * np.pi, len(RADAR_AXES), endpoint=False)
    fig, axes = plt.subplots(1, len(bands), figsize=(3.6 * len(bands), 3.6), subplot_kw={"polar": True}, squeeze=False)
    for ax, band in zip(axes[0], bands):
        scores = {}
        for key, _ in RADAR_AXES:
            means = {p: _finite_mean([r[key] for r in rows if r["policy"] == p and r["band"] == band])
                     for p in _policies(rows)}
            scores[key] = inverted_scores(means)
        for p in _policies(rows):
            v = [np.nan_to_num(scores[k][p]) for k, _ in RADAR_AXES]
            ax.plot(np.append(angles, angles[0]), v + v[:1], marker="o", label=p)
            ax.fill(np.append(angles, angles[0]), v + v[:1], alpha=0.1)
        ax.set_xticks(angles, [name for _, name in RADAR_AXES], fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.set_rlabel_position(60)  # keep the radial ticks off the axis labels
        ax.tick_params(axis="y", labelsize=6)
        ax.set_title(band)
    axes[0][-1].legend(fontsize=7, loc="upper right", bbox_to_anchor=(1.3, 1.15))
    fig.tight_layout()
    path = os.path.join(out_dir, "radar.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {"fig_radar": path}


def ablation_bars(pooled: list[dict], ablations: list[str], out_dir: str) -> dict[str, str]:
    """Plot success over all cells (Wilson 95 % bars) of the reference policy and each ablation (Table IV-like)."""
    plt = _plt()
    ref = [p for p in pooled if p["policy"] not in ablations][:1]
    bars = ref + [p for p in pooled if p["policy"] in ablations]
    fig, ax = plt.subplots(figsize=(1.4 * len(bars) + 1.5, 3.2))
    y = np.array([b["success"] for b in bars]) * 100
    err = np.array([[b["success"] - b["success_lo"], b["success_hi"] - b["success"]] for b in bars]).T * 100
    ax.bar(range(len(bars)), y, yerr=err, capsize=4, color=["C3"] + ["C0"] * (len(bars) - 1))
    ax.set_xticks(range(len(bars)), [b["policy"] for b in bars], rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(0, 105)
    fig.tight_layout()
    path = os.path.join(out_dir, "ablations.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {"fig_ablations": path}
