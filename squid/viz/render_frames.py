"""Render frames of a play recording (.rrd) to PNG with matplotlib: no GPU, no OpenGL, no rerun viewer.

The recording is read back with rerun's chunk API, so the picture shows exactly what was logged: each
robot's collision primitives placed by their per-step body transforms, the base trajectory up to the frame,
foot contacts and body collisions, and any static tunnel meshes.

    python -m squid.viz.render_frames logs/go2_flat/<run>/play_model_499.rrd --out docs/figures/play.png
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from squid.viz.geometry import quat_multiply, quat_rotate

_BODY_RE = re.compile(r"^/world/env_(\d+)/robot/([^/]+)$")
_PRIM_RE = re.compile(r"^/world/env_(\d+)/robot/([^/]+)/(box|capsule|sphere|cylinder|ellipsoid)$")
_ENV_RE = re.compile(r"^/world/env_(\d+)$")
_POINTS_RE = re.compile(r"^/world/env_(\d+)/(foot_contacts|body_collisions|base_trajectory)$")


@dataclass
class RecordingData:
    """What ``render_frames`` needs from a recording, as numpy arrays keyed by env and body."""

    primitives: dict = field(default_factory=lambda: defaultdict(list))  # (env, body) -> [dict]
    poses: dict = field(default_factory=dict)  # (env, body) -> (steps (T,), pos (T, 3), quat (T, 4))
    offsets: dict = field(default_factory=dict)  # env -> (3,)
    points: dict = field(default_factory=dict)  # (env, kind) -> (steps (T,), list of arrays)
    tunnels: list = field(default_factory=list)  # [(vertices (V, 3), faces (F, 3))]

    @property
    def steps(self) -> np.ndarray:
        """Return the logged step indices (from env 0's base)."""
        key = (0, "base") if (0, "base") in self.poses else next(iter(self.poses))
        return self.poses[key][0]

    @property
    def envs(self) -> list[int]:
        """Return the env indices that have robots in the recording."""
        return sorted({e for e, _ in self.poses})


def _col(batch, name: str):
    """Return a record-batch column as a Python list, or None if the batch lacks it."""
    return batch.column(name).to_pylist() if name in batch.schema.names else None


def read_recording(path: str) -> RecordingData:
    """Read the robot primitives, body poses, offsets, contacts, trajectories and tunnels of a play .rrd."""
    from rerun.chunk import RrdReader

    data = RecordingData()
    pose_rows = defaultdict(list)
    point_rows = defaultdict(list)
    for chunk in RrdReader(path).stream().collect().stream():
        p, b = chunk.entity_path, chunk.to_record_batch()
        if m := _PRIM_RE.match(p):
            kind = m.group(3)
            arch = {"box": "Boxes3D", "sphere": "Ellipsoids3D", "ellipsoid": "Ellipsoids3D",
                    "capsule": "Capsules3D", "cylinder": "Cylinders3D"}[kind]
            cols = {k: _col(b, f"{arch}:{k}") for k in
                    ("centers", "half_sizes", "quaternions", "lengths", "radii", "translations", "colors")}
            cols = {k: (np.asarray(v[-1]) if v and v[-1] is not None else None) for k, v in cols.items()}
            data.primitives[(int(m.group(1)), m.group(2))].append({"kind": kind, **cols})
        elif m := _BODY_RE.match(p):
            steps, pos, quat = _col(b, "step"), _col(b, "Transform3D:translation"), _col(b, "Transform3D:quaternion")
            if steps is not None and pos is not None:
                pose_rows[(int(m.group(1)), m.group(2))] += [(s, t[0], q[0]) for s, t, q in zip(steps, pos, quat)]
        elif m := _ENV_RE.match(p):
            data.offsets[int(m.group(1))] = np.asarray(_col(b, "Transform3D:translation")[-1][0])
        elif m := _POINTS_RE.match(p):
            name = "LineStrips3D:strips" if m.group(2) == "base_trajectory" else "Points3D:positions"
            steps, values = _col(b, "step"), _col(b, name)
            if steps is not None and values is not None:
                point_rows[(int(m.group(1)), m.group(2))] += list(zip(steps, values))
        elif p.startswith("/world/tunnel/"):
            v, f = _col(b, "Mesh3D:vertex_positions"), _col(b, "Mesh3D:triangle_indices")
            data.tunnels.append((np.asarray(v[-1]), np.asarray(f[-1])))
    for key, rows in pose_rows.items():
        rows.sort(key=lambda r: r[0])
        data.poses[key] = (np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                           np.array([r[2] for r in rows]))
    for key, rows in point_rows.items():
        rows.sort(key=lambda r: r[0])
        data.points[key] = (np.array([r[0] for r in rows]), [r[1] or [] for r in rows])
    return data


# ---------------------------------------------------------------------------------------------- drawing
def _ellipsoid(center, half, quat, n=10):
    """Return (x, y, z) surface grids of an ellipsoid in its parent frame."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2 + 1))
    pts = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1) * half
    return quat_rotate(np.broadcast_to(quat, pts.shape[:-1] + (4,)), pts) + center


def _cylinder(base, length, radius, quat, n=10):
    """Return surface grids of a cylinder from ``base`` along the local +Z by ``length``."""
    u, h = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.array([0.0, length]))
    pts = np.stack([radius * np.cos(u), radius * np.sin(u), h], -1)
    return quat_rotate(np.broadcast_to(quat, pts.shape[:-1] + (4,)), pts) + base


def _box_faces(center, half, quat):
    """Return the 6 faces (6, 4, 3) of a box in its parent frame."""
    s = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]])
    corners = quat_rotate(np.broadcast_to(quat, (8, 4)), s * half) + center
    return corners[[[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 3, 7, 4]]]


def _to_world(pts, pos, quat):
    """Apply a body pose (pos (3,), quat (4,) xyzw) to points (..., 3)."""
    return quat_rotate(np.broadcast_to(quat, pts.shape[:-1] + (4,)), pts) + pos


def _rgb(packed) -> tuple:
    """Return an (r, g, b) tuple in [0, 1] from rerun's packed 0xRRGGBBAA colour."""
    c = int(np.asarray(packed).ravel()[0]) if packed is not None else 0xB4B4B4FF
    return ((c >> 24) & 255) / 255.0, ((c >> 16) & 255) / 255.0, ((c >> 8) & 255) / 255.0


def _draw_body(ax, prims, pos, quat):
    """Draw one body's primitives at a world pose."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    for prim in prims:
        color = _rgb(prim["colors"])
        k = prim["kind"]
        n = len(prim["lengths"] if k in ("capsule", "cylinder") else prim["half_sizes"])
        for j in range(n):
            q_local = prim["quaternions"][j] if prim["quaternions"] is not None else np.array([0, 0, 0, 1.0])
            q = quat_multiply(quat, q_local)
            if k == "box":
                faces = _box_faces(_to_world(prim["centers"][j], pos, quat), prim["half_sizes"][j], q)
                ax.add_collection3d(Poly3DCollection(faces, facecolor=color, edgecolor=(0, 0, 0, 0.3), lw=0.3))
                continue
            if k in ("sphere", "ellipsoid"):
                grids = [_ellipsoid(_to_world(prim["centers"][j], pos, quat), prim["half_sizes"][j], q)]
            else:
                r, length = float(prim["radii"][j]), float(prim["lengths"][j])
                if k == "capsule":
                    base = _to_world(prim["translations"][j], pos, quat)
                    top = base + quat_rotate(q, np.array([0.0, 0.0, length]))
                    grids = [_cylinder(base, length, r, q), _ellipsoid(base, np.full(3, r), q),
                             _ellipsoid(top, np.full(3, r), q)]
                else:
                    center = _to_world(prim["centers"][j], pos, quat)
                    base = center - quat_rotate(q, np.array([0.0, 0.0, 0.5 * length]))
                    grids = [_cylinder(base, length, r, q)]
            for g in grids:
                ax.plot_surface(g[..., 0], g[..., 1], g[..., 2], color=color, shade=True, linewidth=0,
                                antialiased=False)


def _pose_at(poses, step):
    """Return (pos, quat) of a body at the last logged step <= ``step``."""
    steps, pos, quat = poses
    i = max(int(np.searchsorted(steps, step, side="right")) - 1, 0)
    return pos[i], quat[i]


def _points_at(data, env, kind, step):
    """Return the logged value of a points/strips entity at the last step <= ``step`` (or [])."""
    if (env, kind) not in data.points:
        return []
    steps, values = data.points[(env, kind)]
    i = int(np.searchsorted(steps, step, side="right")) - 1
    return values[i] if i >= 0 else []


def draw_frame(ax, data: RecordingData, step: int, envs=None, max_tunnel_faces: int = 6000) -> None:
    """Draw one frame (robots, trajectories, contacts, tunnels) of a recording into a 3D matplotlib axis."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    envs = data.envs if envs is None else envs
    for verts, faces in data.tunnels:
        faces = faces[:: max(1, len(faces) // max_tunnel_faces)]
        ax.add_collection3d(Poly3DCollection(verts[faces], facecolor=(0.78, 0.67, 0.47, 0.18),
                                             edgecolor=(0.4, 0.35, 0.25, 0.08), lw=0.2))
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for e in envs:
        off = data.offsets.get(e, np.zeros(3))
        for (env, body), poses in data.poses.items():
            if env != e or (env, body) not in data.primitives:
                continue
            pos, quat = _pose_at(poses, step)
            _draw_body(ax, data.primitives[(env, body)], pos + off, quat)
            lo, hi = np.minimum(lo, pos + off), np.maximum(hi, pos + off)
        for strip in _points_at(data, e, "base_trajectory", step):
            s = np.asarray(strip) + off
            ax.plot(s[:, 0], s[:, 1], s[:, 2], color=(0.9, 0.47, 0.12), lw=1.2)
        for kind, color in (("foot_contacts", (0.15, 0.75, 0.25)), ("body_collisions", (0.9, 0.1, 0.1))):
            pts = np.asarray(_points_at(data, e, kind, step), dtype=float).reshape(-1, 3) + off
            if len(pts):
                ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], color=color, s=12, depthshade=False)
    if not np.isfinite(lo).all():
        lo, hi = np.zeros(3), np.zeros(3)
    center, half = 0.5 * (lo + hi), max(0.5 * float((hi - lo)[:2].max()) + 0.35, 0.5)
    top = max(0.5, float(hi[2]) + 0.2, *(float(v[:, 2].max()) for v, _ in data.tunnels))
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(0.0, top)
    ax.set_box_aspect((1.0, 1.0, top / (2 * half)))
    ax.set_zticks([0.0, round(top, 1)])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def render_frames(path: str, out: str, steps=None, num_frames: int = 3, envs=None, title: str | None = None,
                  elev: float = 25.0, azim: float = -60.0, dpi: int = 110) -> str:
    """Render ``num_frames`` evenly spaced frames (or the given ``steps``) of a recording side by side to PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read_recording(path)
    all_steps = data.steps
    if steps is None:
        steps = [int(all_steps[int(round(k))]) for k in np.linspace(0, len(all_steps) - 1, num_frames)]
    fig = plt.figure(figsize=(5.0 * len(steps), 4.6))
    for k, step in enumerate(steps):
        ax = fig.add_subplot(1, len(steps), k + 1, projection="3d")
        ax.view_init(elev=elev, azim=azim)
        draw_frame(ax, data, step, envs)
        ax.set_title(f"step {step}", fontsize=10)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def main(argv=None) -> None:
    """Command line: ``python -m squid.viz.render_frames REC.rrd --out F.png [--steps 0 100 200]``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rrd")
    p.add_argument("--out", required=True)
    p.add_argument("--steps", type=int, nargs="*", default=None)
    p.add_argument("--frames", type=int, default=3)
    p.add_argument("--envs", type=int, nargs="*", default=None)
    p.add_argument("--title", default=None)
    a = p.parse_args(argv)
    print(render_frames(a.rrd, a.out, a.steps, a.frames, a.envs, a.title))


if __name__ == "__main__":
    main()
