"""Passability report: per class and band, the Go2 envelope's clearance, plus the cross-section figure.

    python -m squid.tunnels.report [--margin 0.01] [--out docs/figures/tunnel_cross_sections.png]
                                   [--triangle-edge-per-l 1.7320508]   # 1.0: Table II's l read as the edge
    python -m squid.tunnels.report --articulated [--out docs/figures/articulated_postures.png]
        # static articulated passability (articulated.py, articulated_report.py): share of each band passable
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from .classes.triangle import TRIANGLE_EDGE_PER_L
from .options import CourseOptions
from .passability import DEFAULT_MARGIN, GO2_CROUCH_HEIGHT, GO2_CROUCH_WIDTH, passability
from .profiles import BANDS
from .registry import TUNNEL_CLASSES, profile_type


def _options(edge_per_l: float) -> CourseOptions:
    # The classes read their own options: the triangle turns Table II's l into an edge through edge_per_l.
    return CourseOptions(triangle_edge_per_l=edge_per_l).check()


def band_profiles(tunnel_class: str, band: str, edge_per_l: float = TRIANGLE_EDGE_PER_L) -> list:
    """Return the cross-sections at the corners of a Table II band (the class's ``corner_axes``: e.g. both flips)."""
    cls = profile_type(tunnel_class)
    axes = cls.corner_axes(band)
    names, options = list(axes), _options(edge_per_l)
    return [cls.from_params(dict(zip(names, values)), options) for values in itertools.product(*axes.values())]


def band_passability(tunnel_class: str, band: str, margin: float = DEFAULT_MARGIN,
                     edge_per_l: float = TRIANGLE_EDGE_PER_L) -> dict:
    """Return the worst and best height clearance (m) over a band and whether a Go2 passes.

    The class may add columns (``report_extras``): the triangle the edge range (m) the band's l range becomes
    (``edge_min``, ``edge_max``).
    """
    profiles = band_profiles(tunnel_class, band, edge_per_l)
    fits = [passability(p, margin=margin) for p in profiles]
    clear = np.array([f.height_clearance for f in fits])
    ok = np.array([f.passable for f in fits])
    verdict = "yes" if ok.all() else ("no" if not ok.any() else "partly")
    row = {"class": tunnel_class, "band": band, "clearance_min": float(clear.min()),
           "clearance_max": float(clear.max()), "passable": verdict}
    row.update(profile_type(tunnel_class).report_extras(profiles))
    return row


def report_rows(margin: float = DEFAULT_MARGIN, edge_per_l: float = TRIANGLE_EDGE_PER_L) -> list[dict]:
    """Return the passability of every class and band."""
    return [band_passability(c, b, margin, edge_per_l) for c in TUNNEL_CLASSES for b in BANDS]


def representative_profile(tunnel_class: str, band: str, edge_per_l: float = TRIANGLE_EDGE_PER_L):
    """Return the cross-section at the middle of a band (the class's ``band_middle``)."""
    return profile_type(tunnel_class).band_middle(band, _options(edge_per_l))


def _plot_course(ax_plan, ax_side, tunnel_class: str, edge_per_l: float = TRIANGLE_EDGE_PER_L) -> None:
    """Draw a training course (d from 0 to d_max) in plan (x, y) and side elevation (s, z)."""
    from matplotlib.patches import Rectangle

    from .course import CourseOptions, make_course

    course = make_course(tunnel_class, seed=1, options=CourseOptions(triangle_edge_per_l=edge_per_l))
    cl, rings = course.centerline, course.rings
    lateral_extent = np.einsum("mkc,mc->mk", rings - cl.points[:, None], cl.lateral)
    left = cl.points + lateral_extent.max(axis=1)[:, None] * cl.lateral
    right = cl.points + lateral_extent.min(axis=1)[:, None] * cl.lateral
    ax_plan.fill(np.r_[left[:, 0], right[::-1, 0]], np.r_[left[:, 1], right[::-1, 1]], color="0.85", ec="k", lw=0.6)
    ax_plan.plot(cl.points[:, 0], cl.points[:, 1], color="tab:pink", lw=1.2)
    ax_plan.set_aspect("equal")
    ax_plan.set_title(f"{tunnel_class} course, d 0..max: plan (m)", fontsize=7.5)
    low, high = course.floor_height.min() - 0.1, course.ceiling_height.max() + 0.1
    ax_side.add_patch(Rectangle((0, low), course.length, high - low, color="0.55"))  # the solid
    ax_side.fill_between(cl.s, course.floor_height, course.ceiling_height, color="white", ec="k", lw=0.6)
    for block in course.params:
        ax_side.axvspan(block["s_start"], block["s_end"], ymin=0.0, ymax=0.04, color="tab:blue",
                        alpha=0.2 + 0.8 * block["difficulty"] / max(b["difficulty"] for b in course.params))
    ax_side.set_xlim(0, course.length)
    ax_side.set_ylim(low, high)
    ax_side.set_title("floor, ceiling z vs s (m); blue: blocks", fontsize=7.5)
    for ax in (ax_plan, ax_side):
        ax.tick_params(labelsize=6)


def plot_cross_sections(path: str, margin: float = DEFAULT_MARGIN, edge_per_l: float = TRIANGLE_EDGE_PER_L) -> None:
    """Write a PNG of every class's cross-sections at low/medium/high with the Go2 envelope drawn in."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon, Rectangle

    fig = plt.figure(figsize=(13, 2.875 * len(TUNNEL_CLASSES)))  # 11.5 in for the four classes
    grid = fig.add_gridspec(len(TUNNEL_CLASSES), len(BANDS) + 2, width_ratios=[1] * len(BANDS) + [1.2, 1.2])
    for r, cls in enumerate(TUNNEL_CLASSES):
        _plot_course(fig.add_subplot(grid[r, len(BANDS)]), fig.add_subplot(grid[r, len(BANDS) + 1]), cls, edge_per_l)
    for (r, cls), (c, band) in itertools.product(enumerate(TUNNEL_CLASSES), enumerate(BANDS)):
        ax = fig.add_subplot(grid[r, c])
        profile = representative_profile(cls, band, edge_per_l)
        poly = profile.polygon()
        fit = passability(profile, margin=margin)
        lo, hi = poly.min(0) - 0.08, poly.max(0) + 0.08
        ax.add_patch(Rectangle(lo, *(hi - lo), color="0.55"))  # the solid the pathway is carved from
        ax.add_patch(Polygon(poly, closed=True, facecolor="white", edgecolor="k", lw=1.2))
        w, h = fit.required_width, fit.required_height
        if fit.passable:
            u, v = fit.box_center
            ax.add_patch(Rectangle((u - w / 2, v - h / 2), w, h, fill=False, ec="tab:green", lw=2))
        else:
            ax.add_patch(Rectangle((-w / 2, 0.0), w, h, fill=False, ec="tab:red", lw=2, ls="--"))
        text = ", ".join(f"{k}={v:.2f}" if isinstance(v, float) else f"{k}={v}" for k, v in profile.params().items()
                         if k not in profile.constant_params)
        ax.set_title(f"{cls} / {band}\n{text}\nclearance {fit.height_clearance:+.3f} m", fontsize=7.5)
        ax.set_xlim(-0.65, 0.65)
        ax.set_ylim(-0.3, 0.9)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    fig.suptitle(f"Tunnel cross-sections (Table II band midpoints), Go2 crouched envelope "
                 f"{GO2_CROUCH_WIDTH:.2f} x {GO2_CROUCH_HEIGHT:.2f} m + {margin:.2f} m margin\n"
                 f"triangle edge = {edge_per_l:.3f} l (Table II's l: centroid to vertex); "
                 "green: fits, red dashed: blocked; units m, v = 0 is the floor datum", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    """Print the passability table and write the cross-section figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--margin", type=float, default=DEFAULT_MARGIN, help="envelope margin (m)")
    parser.add_argument("--out", default=None, help="PNG path (default docs/figures/tunnel_cross_sections.png, "
                        "with --articulated docs/figures/articulated_postures.png)")
    parser.add_argument("--articulated", action="store_true",
                        help="static articulated passability (hip roll, folded legs) instead of the envelope box")
    parser.add_argument("--triangle-edge-per-l", type=float, default=TRIANGLE_EDGE_PER_L,
                        help="triangle edge per unit of Table II's l (default sqrt(3); 1.0: l is the edge)")
    args = parser.parse_args(argv)
    ratio = args.triangle_edge_per_l
    if args.articulated:
        from .articulated_report import articulated_report

        articulated_report(args.margin, ratio, args.out or "docs/figures/articulated_postures.png")
        return
    args.out = args.out or "docs/figures/tunnel_cross_sections.png"
    print(f"Go2 crouched envelope {GO2_CROUCH_WIDTH} m wide x {GO2_CROUCH_HEIGHT} m tall, margin {args.margin} m; "
          f"triangle edge = {ratio:.4f} * l")
    print(f"{'class':<12}{'band':<8}{'clearance min..max (m)':>24}  passable")
    for row in report_rows(args.margin, ratio):
        note = profile_type(row["class"]).report_note(row)
        print(f"{row['class']:<12}{row['band']:<8}{row['clearance_min']:>+11.3f} ..{row['clearance_max']:>+8.3f}     "
              f"  {row['passable']:<7}{note}")
    plot_cross_sections(args.out, args.margin, ratio)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
