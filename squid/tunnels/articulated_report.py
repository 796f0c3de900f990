"""Articulated passability report: share of each Table II band passable, each class's study, the posture figure.

    python -m squid.tunnels.report --articulated [--margin 0.01] [--out docs/figures/articulated_postures.png]

Each class supplies its band samples (``Profile.articulated_samples``) and its study (``articulated_study``:
the smallest passable sections by bisection, or the high band's hardest corner), so the report loops over the
registered classes.
"""

from __future__ import annotations

import itertools
import time

from scipy.spatial import ConvexHull

from .articulated import FOOT_CONTACT_TOL, MIN_FEET_IN_CONTACT, SEARCH_BASE_ROLLS, articulated_passability
from .classes.triangle import TRIANGLE_EDGE_PER_L
from .options import CourseOptions
from .passability import DEFAULT_MARGIN
from .postures import forward_kinematics, load_go2, posture_library, shape_outline
from .profiles import BANDS
from .registry import TUNNEL_CLASSES, profile_type

BAND_SAMPLES = 11  # samples of the main parameter per band


def articulated_band_profiles(tunnel_class: str, band: str, edge_per_l: float | None = None) -> list:
    """Return the class's BAND_SAMPLES sections across a Table II band (triangle x rotations, half-circle x flips)."""
    options = CourseOptions(triangle_edge_per_l=TRIANGLE_EDGE_PER_L if edge_per_l is None else edge_per_l).check()
    return profile_type(tunnel_class).articulated_samples(band, BAND_SAMPLES, options)


def plot_postures(path: str, sections: list, margin: float = DEFAULT_MARGIN) -> None:
    """Write a PNG: each section with the passing posture's silhouette (shape hulls) and feet drawn in."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    model = load_go2()
    fig, axes = plt.subplots(2, (len(sections) + 1) // 2, figsize=(4 * ((len(sections) + 1) // 2), 8))
    for ax, (title, profile) in zip(axes.ravel(), sections):
        poly = profile.polygon()
        fit = articulated_passability(profile, margin)
        ax.add_patch(Polygon(poly, closed=True, facecolor="white", edgecolor="k", lw=1.2))
        if fit.passable:
            frames = forward_kinematics(model, fit.posture)
            for shape in model.shapes:
                pts = shape_outline(shape, frames[shape.link])
                foot = shape.link.endswith("_foot")
                ax.add_patch(Polygon(pts[ConvexHull(pts).vertices], closed=True, alpha=0.5 if foot else 0.35,
                                     facecolor="tab:orange" if foot else "tab:blue", edgecolor="none"))
            p = fit.posture
            text = (f"front hip/thigh/calf {p.front[0]:+.2f}/{p.front[1]:.2f}/{p.front[2]:.2f}\n"
                    f"rear {p.rear[0]:+.2f}/{p.rear[1]:.2f}/{p.rear[2]:.2f} rad; roll {p.base_roll:+.1f} rad, "
                    f"h {p.base_height:.3f} m\nclearance {fit.clearance:.3f} m, {fit.feet_in_contact} feet down")
        else:
            text = "no passing posture"
        params = ", ".join(f"{k}={v:.3f}" for k, v in profile.params().items() if k not in profile.constant_params)
        ax.set_title(f"{title}\n{params}\n{text}", fontsize=7)
        lo, hi = poly.min(0) - 0.05, poly.max(0) + 0.05
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[len(sections):]:
        ax.axis("off")
    fig.suptitle("Go2 static articulated passability: folded posture (URDF collision shapes projected on the "
                 f"cross-section, feet orange) in the smallest passable section found; margin {margin} m; (u, v) m",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def articulated_report(margin: float = DEFAULT_MARGIN, edge_per_l: float | None = None,
                       out: str = "docs/figures/articulated_postures.png") -> dict:
    """Print the share of each class x band passable and each class's study (smallest passable sections); plot them.

    Returns the rows and every class's study results (circle_radius, triangle_edge_flat, ... by key).
    """
    options = CourseOptions(triangle_edge_per_l=TRIANGLE_EDGE_PER_L if edge_per_l is None else edge_per_l).check()
    t0 = time.perf_counter()
    print(f"Static articulated passability (no gait): {len(posture_library().postures)} postures x "
          f"{len(SEARCH_BASE_ROLLS)} base rolls x lateral offsets; margin {margin} m, >= {MIN_FEET_IN_CONTACT} feet "
          f"within {FOOT_CONTACT_TOL} m of the boundary")
    print(f"{'class':<12}{'band':<8}{'samples':>8}{'passable':>10}{'share':>8}")
    rows, n = [], 0
    for cls, band in itertools.product(TUNNEL_CLASSES, BANDS):
        fits = [articulated_passability(p, margin) for p in articulated_band_profiles(cls, band, edge_per_l)]
        n += len(fits)
        passed = sum(f.passable for f in fits)
        rows.append({"class": cls, "band": band, "samples": len(fits), "passable": passed, "share": passed / len(fits)})
        print(f"{cls:<12}{band:<8}{len(fits):>8}{passed:>10}{passed / len(fits):>8.0%}")
    print(f"({n} sections in {time.perf_counter() - t0:.1f} s: {(time.perf_counter() - t0) / n:.3f} s per section)")
    results, sections = {"rows": rows}, []
    for cls in TUNNEL_CLASSES:
        lines, class_sections, class_results = profile_type(cls).articulated_study(margin, options)
        for line in lines:
            print(line)
        sections += class_sections
        results.update(class_results)
    plot_postures(out, sections, margin)
    print(f"wrote {out}")
    return results
