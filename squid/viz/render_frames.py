"""Render frames of a play recording (.rrd) to PNG with matplotlib: no GPU, no OpenGL, no rerun viewer.

The recording is read back with rerun's chunk API, so the picture shows exactly what was logged: each
robot's collision primitives placed by their per-step body transforms, the base trajectory up to the frame,
foot contacts and body collisions, the height-scan points, the depth images, and any static tunnel meshes.

With a tunnel in the recording the view follows the robot: the mesh is cropped to a box around it and drawn
semi-transparent, the robot is always drawn over it (no depth sorting between them, so walls never hide it),
and the camera sits behind and above the robot looking along its heading into the tunnel.

    python -m squid.viz.render_frames logs/go2_flat/<run>/play_model_499.rrd --out docs/figures/play.png
    python -m squid.viz.render_frames play.rrd --out sensors.png --sensors      # depth raw/augmented + scan
"""

from __future__ import annotations

import argparse

import numpy as np

from squid.viz.geometry import quat_multiply, quat_rotate
from squid.viz.recording import RecordingData, read_recording  # noqa: F401  (read_recording: public here too)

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


def _draw_body(ax, prims, pos, quat, zorder: float = 3.0):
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
                ax.add_collection3d(Poly3DCollection(faces, facecolor=color, edgecolor=(0, 0, 0, 0.3), lw=0.3,
                                                     zorder=zorder))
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
                                antialiased=False, zorder=zorder)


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


def base_pose(data: RecordingData, env: int, step: int) -> tuple[np.ndarray, float]:
    """Return (world position (3,), yaw [rad]) of an env's base at ``step`` (display offset included)."""
    key = (env, "base") if (env, "base") in data.poses else next(k for k in data.poses if k[0] == env)
    pos, q = _pose_at(data.poses[key], step)
    yaw = float(np.arctan2(2.0 * (q[3] * q[2] + q[0] * q[1]), 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2)))
    return pos + data.offsets.get(env, np.zeros(3)), yaw


def _split_long_edges(tris: np.ndarray, max_edge: float, max_rounds: int = 12) -> np.ndarray:
    """Return triangles (F, 3, 3) split at the midpoint of their longest edge until every edge is <= ``max_edge``."""
    done = []
    for _ in range(max_rounds):
        edges = np.linalg.norm(tris - np.roll(tris, -1, axis=1), axis=-1)  # edge k runs from vertex k to k + 1
        long = edges.max(axis=1) > max_edge
        done.append(tris[~long])
        tris = tris[long]
        if not len(tris):
            break
        k = edges[long].argmax(axis=1)
        a = tris[np.arange(len(tris)), k]
        b = tris[np.arange(len(tris)), (k + 1) % 3]
        c = tris[np.arange(len(tris)), (k + 2) % 3]
        m = 0.5 * (a + b)
        tris = np.concatenate([np.stack([a, m, c], 1), np.stack([m, b, c], 1)])
    return np.concatenate(done + [tris])


def _tunnel_faces(data: RecordingData, lo: np.ndarray, hi: np.ndarray, max_faces: int,
                  max_edge: float = 0.12) -> np.ndarray:
    """Return the tunnel triangles (F, 3, 3) inside the box [lo, hi] (x, y), split fine enough to crop cleanly."""
    tris = []
    for verts, faces in data.tunnels:
        t = verts[faces]
        near = np.all((t[..., :2].max(axis=1) >= lo[:2]) & (t[..., :2].min(axis=1) <= hi[:2]), axis=1)
        t = _split_long_edges(t[near], max_edge)
        c = t.mean(axis=1)
        tris.append(t[np.all((c[:, :2] >= lo[:2]) & (c[:, :2] <= hi[:2]), axis=1)])
    tris = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
    return tris[:: max(1, int(np.ceil(len(tris) / max_faces)))]


def draw_frame(ax, data: RecordingData, step: int, envs=None, max_tunnel_faces: int = 6000, follow: bool | None = None,
               view_half: float = 0.8, show_scan: bool = True, tunnel_alpha: float = 0.25) -> None:
    """Draw one frame (robots, trajectories, contacts, height scan, tunnels) of a recording into a 3D axis.

    ``follow`` (default: when the recording has a tunnel) centres a ``2 * view_half`` box on the first env's
    base and crops the tunnel mesh to it; the tunnel is drawn first and the robots over it (``computed_zorder``
    off), so a semi-transparent wall never hides the robot.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    envs = data.envs if envs is None else envs
    follow = bool(data.tunnels) if follow is None else follow
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for e in envs:
        off = data.offsets.get(e, np.zeros(3))
        for (env, body), poses in data.poses.items():
            if env == e:
                pos = _pose_at(poses, step)[0] + off
                lo, hi = np.minimum(lo, pos), np.maximum(hi, pos)
    if not np.isfinite(lo).all():
        lo, hi = np.zeros(3), np.zeros(3)
    if follow:  # centred a little ahead of the robot, so the view shows the tunnel it walks into
        center, yaw = base_pose(data, envs[0], step)
        center = center + 0.25 * float(view_half) * np.array([np.cos(yaw), np.sin(yaw), 0.0])
        half = float(view_half)
    else:
        center, half = 0.5 * (lo + hi), max(0.5 * float((hi - lo)[:2].max()) + 0.35, 0.5)
    box_lo, box_hi = center - half, center + half
    ax.computed_zorder = False  # painter's order as drawn: tunnel, then robots, then points
    tris = _tunnel_faces(data, box_lo, box_hi, max_tunnel_faces) if data.tunnels else np.zeros((0, 3, 3))
    if len(tris):  # Lambert-shaded by face normal (floor, walls and ceiling read apart), no edges
        n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        light = np.abs(n @ np.array([0.3, 0.5, 0.81]))[:, None]
        rgb = np.array([0.62, 0.5, 0.32]) * (0.45 + 0.55 * light)
        colors = np.concatenate([rgb, np.full((len(tris), 1), tunnel_alpha)], axis=1)
        ax.add_collection3d(Poly3DCollection(tris, facecolors=colors, edgecolor="none", lw=0.0, zorder=1))
    for e in envs:
        off = data.offsets.get(e, np.zeros(3))
        for (env, body), poses in data.poses.items():
            if env != e or (env, body) not in data.primitives:
                continue
            pos, quat = _pose_at(poses, step)
            _draw_body(ax, data.primitives[(env, body)], pos + off, quat, zorder=3)
        for strip in _points_at(data, e, "base_trajectory", step):
            st = np.asarray(strip) + off
            if follow:
                st = st[np.all((st[:, :2] >= box_lo[:2]) & (st[:, :2] <= box_hi[:2]), axis=1)]
            if len(st) > 1:
                ax.plot(st[:, 0], st[:, 1], st[:, 2], color=(0.9, 0.47, 0.12), lw=1.2, zorder=4)
        kinds = [("foot_contacts", (0.15, 0.75, 0.25), 12), ("body_collisions", (0.9, 0.1, 0.1), 14)]
        if show_scan:
            kinds.insert(0, ("height_scan", (0.2, 0.45, 0.9), 4))
        for kind, color, size in kinds:
            pts = np.asarray(_points_at(data, e, kind, step), dtype=float).reshape(-1, 3) + off
            if follow and kind == "height_scan":  # rays that missed (read max_dist below the base) are not drawn
                pts = pts[pts[:, 2] > float(np.min(lo[2])) - 0.6]
            if len(pts):
                ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], color=color, s=size, depthshade=False, zorder=5)
    if follow:
        z_lo = float(lo[2]) - 0.1
        top = z_lo + 2.0 * half if not len(tris) else max(float(tris[..., 2].max()), float(hi[2]) + 0.2)
        ax.set_zlim(z_lo, top)
        ax.set_box_aspect((1.0, 1.0, (top - z_lo) / (2 * half)))
        ax.set_zticks([round(z_lo, 1), round(top, 1)])
    else:
        top = max(0.5, float(hi[2]) + 0.2, *(float(v[:, 2].max()) for v, _ in data.tunnels))
        ax.set_zlim(0.0, top)
        ax.set_box_aspect((1.0, 1.0, top / (2 * half)))
        ax.set_zticks([0.0, round(top, 1)])
    ax.set_xlim(box_lo[0], box_hi[0])
    ax.set_ylim(box_lo[1], box_hi[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def view_into_tunnel(ax, data: RecordingData, step: int, env: int = 0, elev: float = 28.0, side: float = 35.0) -> None:
    """Put the camera behind and above the env's robot, ``side`` degrees off its heading, looking forward."""
    _, yaw = base_pose(data, env, step)
    ax.view_init(elev=elev, azim=float(np.degrees(yaw)) + 180.0 - side)


def render_frames(path: str, out: str, steps=None, num_frames: int = 3, envs=None, title: str | None = None,
                  elev: float = 25.0, azim: float = -60.0, dpi: int = 110) -> str:
    """Render ``num_frames`` evenly spaced frames (or the given ``steps``) of a recording side by side to PNG.

    With a tunnel in the recording each frame follows the first env's robot and looks into the tunnel
    (``view_into_tunnel``); ``elev``/``azim`` then only apply to recordings without a tunnel.
    """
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
        if data.tunnels:
            view_into_tunnel(ax, data, step, (envs or data.envs)[0])
        ax.set_title(f"step {step}", fontsize=10)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def render_panels(panels: list[tuple[str, str]], out: str, step: int | None = None, env: int = 0,
                  title: str | None = None, caption: str | None = None, view_half: float = 0.6, dpi: int = 110,
                  cols: int | None = None) -> str:
    """Render one frame of each recording ((rrd path, panel title) pairs) as a grid of panels to PNG.

    ``step`` None takes each recording's last frame. Each panel follows env ``env``'s robot into its tunnel.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = cols or len(panels)
    rows = int(np.ceil(len(panels) / cols))
    fig = plt.figure(figsize=(4.4 * cols, 4.2 * rows + (0.5 if caption else 0.0)))
    for k, (path, name) in enumerate(panels):
        data = read_recording(path)
        at = int(data.steps[-1]) if step is None else int(step)
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        draw_frame(ax, data, at, [env], view_half=view_half)
        view_into_tunnel(ax, data, at, env)
        ax.set_title(f"{name} (step {at})", fontsize=10)
    return _finish(fig, out, title, caption, dpi, bottom=0.07, top=0.95)


def render_sensors(path: str, out: str, step: int | None = None, env: int = 0, title: str | None = None,
                   caption: str | None = None, view_half: float = 0.6, dpi: int = 110) -> str:
    """Render an env's raw depth [m], augmented depth (policy unit) and 3D height scan at one step to PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read_recording(path)
    if (env, "raw") not in data.images:
        raise ValueError(f"{path} has no depth images of env {env}: play with env.depth.enable=True")
    at = int(data.steps[-1]) if step is None else int(step)

    def image_at(kind):
        steps, imgs = data.images[(env, kind)]
        return imgs[max(int(np.searchsorted(steps, at, side="right")) - 1, 0)]

    fig = plt.figure(figsize=(14.0, 4.4 + (0.4 if caption else 0.0)))
    raw = image_at("raw")
    ax = fig.add_subplot(1, 3, 1)
    im = ax.imshow(raw, cmap="viridis", vmin=0.0, vmax=max(float(raw.max()), 1e-3))
    fig.colorbar(im, ax=ax, fraction=0.035, label="depth [m]")
    ax.set_title(f"raw depth, {raw.shape[1]}x{raw.shape[0]} [m]", fontsize=10)
    ax.set_xticks([]), ax.set_yticks([])
    ax = fig.add_subplot(1, 3, 2)
    if (env, "augmented") in data.images:
        aug = image_at("augmented")
        im = ax.imshow(aug, cmap="viridis", vmin=0.0, vmax=1.0)
        fig.colorbar(im, ax=ax, fraction=0.035, label="normalised depth")
        ax.set_title("augmented depth the policy sees (noise, dropouts; [0, 1])", fontsize=10)
    ax.set_xticks([]), ax.set_yticks([])
    ax = fig.add_subplot(1, 3, 3, projection="3d")
    draw_frame(ax, data, at, [env], view_half=view_half, tunnel_alpha=0.18)
    view_into_tunnel(ax, data, at, env, elev=35.0, side=50.0)
    n = len(data.height_scan.get(env, (None, [[]]))[1][-1])
    ax.set_title(f"height scan ({n} points, blue) under the robot", fontsize=10)
    return _finish(fig, out, title, caption, dpi, bottom=0.1, top=0.94)


def main(argv=None) -> None:
    """Command line: ``python -m squid.viz.render_frames REC.rrd --out F.png [--steps 0 100 200]``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rrd")
    p.add_argument("--out", required=True)
    p.add_argument("--steps", type=int, nargs="*", default=None)
    p.add_argument("--frames", type=int, default=3)
    p.add_argument("--envs", type=int, nargs="*", default=None)
    p.add_argument("--title", default=None)
    p.add_argument("--sensors", action="store_true", help="render depth raw/augmented and the height scan instead")
    a = p.parse_args(argv)
    if a.sensors:
        print(render_sensors(a.rrd, a.out, (a.steps or [None])[0], (a.envs or [0])[0], a.title))
        return
    print(render_frames(a.rrd, a.out, a.steps, a.frames, a.envs, a.title))


if __name__ == "__main__":
    main()


def _finish(fig, out: str, title: str | None, caption: str | None, dpi: int, bottom: float, top: float) -> str:
    """Add the optional title and caption, leaving ``bottom``/``top`` figure fractions for them; save, close."""
    import matplotlib.pyplot as plt

    if title:
        fig.suptitle(title, fontsize=11)
    if caption:
        fig.text(0.5, 0.01, caption, ha="center", va="bottom", fontsize=8.5, wrap=True)
    fig.tight_layout(rect=(0, bottom if caption else 0, 1, top if title else 1))
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
