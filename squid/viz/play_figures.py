"""Make docs/figures/play_tunnels.png and play_depth.png from play recordings of the tunnel classes.

    for c in triangle circle half_circle gap; do
      SQUID_LOGS_DIR=/tmp/figlogs python squid/scripts/play.py --task=squid_$c --num_envs 1 --steps 60 \\
          --device cpu --save /tmp/figrrd/$c.rrd env.depth.enable=True
    done
    python -m squid.viz.play_figures /tmp/figrrd --out docs/figures

(see docs/PLAY.md for how the 10-iteration policies behind the committed figures were trained).
"""

from __future__ import annotations

import argparse
import os

from squid.tunnels import TUNNEL_CLASSES
from squid.viz.render_frames import render_panels, render_sensors

SMOKE_NOTE = ("Policies: 10-iteration CPU smoke experts (4 envs), i.e. untrained; the figure shows the tunnel "
              "geometry and the sensing, not locomotion skill.")


def make_figures(rrd_dir: str, out_dir: str, step: int | None = None, depth_class: str = "triangle") -> list[str]:
    """Render the per-class panel figure and the depth/height-scan figure; return their paths."""
    os.makedirs(out_dir, exist_ok=True)
    panels = [(os.path.join(rrd_dir, f"{c}.rrd"), c) for c in TUNNEL_CLASSES
              if os.path.isfile(os.path.join(rrd_dir, f"{c}.rrd"))]
    if not panels:
        raise FileNotFoundError(f"no <class>.rrd recordings in {rrd_dir}")
    tunnels = render_panels(
        panels, os.path.join(out_dir, "play_tunnels.png"), step=step, cols=2,
        title="The Go2 inside each tunnel class (play recordings, tunnel drawn semi-transparent)",
        caption=SMOKE_NOTE + " Blue: height scan; green: feet in contact; red: other robot shapes in contact; "
                "orange: base trajectory.")
    depth = render_sensors(
        os.path.join(rrd_dir, f"{depth_class}.rrd"), os.path.join(out_dir, "play_depth.png"), step=step,
        title=f"What the robot senses in a {depth_class.replace('_', '-')} tunnel (env 0)",
        caption="Depth: 64x48, 87 deg HFOV, 3 m range, 10 deg down; augmented = env-side noise, pixel and patch "
                "dropout, normalised to [0, 1]. Height scan: 12 x 9 floor rays around the base. " + SMOKE_NOTE)
    return [tunnels, depth]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rrd_dir", help="folder with <class>.rrd recordings (triangle.rrd, circle.rrd, half_circle.rrd, ...)")
    p.add_argument("--out", default="docs/figures")
    p.add_argument("--step", type=int, default=None, help="frame to draw (default: each recording's last)")
    p.add_argument("--depth_class", default="triangle", choices=TUNNEL_CLASSES)
    a = p.parse_args(argv)
    for path in make_figures(a.rrd_dir, a.out, a.step, a.depth_class):
        print(path)


if __name__ == "__main__":
    main()
