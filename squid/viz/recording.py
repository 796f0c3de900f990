"""Read a play recording (.rrd) back into numpy arrays with rerun's chunk API: what the frame renderer draws.

The entity paths are those squid.viz.rerun_logger writes: per-env robot primitives and body transforms, env
offsets, contact and trajectory points, height-scan points, raw and augmented depth images, and tunnel meshes.
"""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

_BODY_RE = re.compile(r"^/world/env_(\d+)/robot/([^/]+)$")
_PRIM_RE = re.compile(r"^/world/env_(\d+)/robot/([^/]+)/(box|capsule|sphere|cylinder|ellipsoid)$")
_ENV_RE = re.compile(r"^/world/env_(\d+)$")
_POINTS_RE = re.compile(r"^/world/env_(\d+)/(foot_contacts|body_collisions|base_trajectory|height_scan)$")
_DEPTH_RE = re.compile(r"^/depth/env_(\d+)/(raw|augmented)$")
_CHANNEL_DTYPES = {33: np.float16, 34: np.float32, 35: np.float64, 2: np.uint16, 6: np.uint8}  # rerun ChannelDatatype


@dataclass
class RecordingData:
    """What ``render_frames`` needs from a recording, as numpy arrays keyed by env and body."""

    primitives: dict = field(default_factory=lambda: defaultdict(list))  # (env, body) -> [dict]
    poses: dict = field(default_factory=dict)  # (env, body) -> (steps (T,), pos (T, 3), quat (T, 4))
    offsets: dict = field(default_factory=dict)  # env -> (3,)
    points: dict = field(default_factory=dict)  # (env, kind) -> (steps (T,), list of arrays)
    tunnels: list = field(default_factory=list)  # [(vertices (V, 3), faces (F, 3))]
    images: dict = field(default_factory=dict)  # (env, "raw" | "augmented") -> (steps (T,), list of (H, W))

    @property
    def height_scan(self) -> dict:
        """Return env -> (steps (T,), list of (P, 3) world points) of the logged height scans."""
        return {e: (st, [np.asarray(v, dtype=float).reshape(-1, 3) for v in vals])
                for (e, kind), (st, vals) in self.points.items() if kind == "height_scan"}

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
    image_rows = defaultdict(list)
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
        elif m := _DEPTH_RE.match(p):
            steps, bufs, fmts = _col(b, "step"), _col(b, "DepthImage:buffer"), _col(b, "DepthImage:format")
            if steps is not None and bufs is not None:
                image_rows[(int(m.group(1)), m.group(2))] += [
                    (st, _decode_image(buf[0], fmt[0])) for st, buf, fmt in zip(steps, bufs, fmts)]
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
    for key, rows in image_rows.items():
        rows.sort(key=lambda r: r[0])
        data.images[key] = (np.array([r[0] for r in rows]), [r[1] for r in rows])
    return data


def _decode_image(buffer, fmt: dict) -> np.ndarray:
    """Return a logged DepthImage as an (H, W) array from its byte buffer and rerun ImageFormat."""
    dtype = _CHANNEL_DTYPES.get(int(fmt["channel_datatype"]), np.float32)
    return np.asarray(buffer, dtype=np.uint8).view(dtype).reshape(int(fmt["height"]), int(fmt["width"]))
