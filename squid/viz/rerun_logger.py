"""Log a playing env to rerun: static scene, robot primitives per step, contacts, sensors and scalars.

Everything rerun lives here. The logger reads the env by duck typing, so later envs add panels by exposing
attributes, without changes here:

* ``env.tunnel_mesh`` / ``env.tunnel_meshes`` (trimesh): logged once, static, under ``world/tunnel``.
* ``env.depth_camera`` (a ``DepthCamera``) or ``env.depth_raw`` (N, H, W) [m]: the raw depth image; an
  observation group ``"depth"`` is the augmented image the policy sees.
* ``env.height_scan_points`` (N, P, 3) world points [m], or ``env.height_scanner`` (a ``HeightScanner``):
  the height scan as 3D points.
* ``env.termination_reasons`` (dict of (N,) bool) and ``env.success_buf`` (N,) bool: per-step events.

Entity paths (``<i>`` is the env index; ``ENTITY_PATHS`` lists the ones every env gets):

* ``world/ground``, ``world/tunnel/<k>`` (static); ``world/env_<i>`` (static display offset)
* ``world/env_<i>/robot/<body>`` (Transform3D per step), ``.../<body>/{box,capsule,sphere,cylinder,ellipsoid}``
  (static primitives in the body frame)
* ``world/env_<i>/base_trajectory`` (LineStrips3D), ``.../foot_contacts``, ``.../body_collisions``,
  ``.../height_scan`` (Points3D)
* ``depth/env_<i>/raw`` (DepthImage [m]), ``depth/env_<i>/augmented`` (DepthImage in the policy's unit: TunnelRobot
  gives it normalised to [0, 1] over the camera's range)
* ``scalars/env_<i>/velocity/{lin_x,lin_y,yaw_rate}`` ([command, actual]), ``scalars/env_<i>/reward/<term>``,
  ``scalars/env_<i>/reward/total``, ``scalars/env_<i>/torques`` (one series per joint, N m),
  ``scalars/env_<i>/energy/{step,episode}`` [J], ``scalars/env_<i>/events`` (reset, time_out, reasons)
* ``events`` (TextLog of every reset with its reason)

Timelines: ``step`` (policy steps, one frame per ``log_step``) and ``sim_time`` [s].
"""

from __future__ import annotations

import os

import numpy as np
import rerun as rr
import torch

from squid.viz.geometry import (
    GEO_BOX, GEO_CAPSULE, GEO_CYLINDER, GEO_ELLIPSOID, GEO_SPHERE, PRIMITIVE_NAMES, RobotGeometry, body_poses,
    quat_rotate, robot_geometry_from_scene, shape_world_positions, tunnel_meshes, view_offsets,
)

# Entity paths every env <i> gets (format with i=...); tests read a recording back against these.
ENTITY_PATHS = (
    "world/env_{i}/robot/base",
    "world/env_{i}/base_trajectory",
    "world/env_{i}/foot_contacts",
    "world/env_{i}/body_collisions",
    "scalars/env_{i}/velocity/lin_x",
    "scalars/env_{i}/velocity/lin_y",
    "scalars/env_{i}/velocity/yaw_rate",
    "scalars/env_{i}/reward/total",
    "scalars/env_{i}/torques",
    "scalars/env_{i}/energy/step",
    "scalars/env_{i}/energy/episode",
    "scalars/env_{i}/events",
)
STEP_TIMELINE = "step"

_BODY_COLORS = (("foot", (40, 40, 40)), ("calf", (120, 120, 120)), ("thigh", (165, 165, 165)),
                ("hip", (210, 210, 210)), ("head", (70, 130, 180)), ("base", (70, 130, 180)))
_TUNNEL_COLOR = (200, 170, 120, 110)


def body_color(name: str) -> tuple[int, int, int]:
    """Return the display colour of a body from its name (feet dark, legs grey, base blue)."""
    low = name.lower()
    return next((c for key, c in _BODY_COLORS if key in low), (180, 180, 180))


def open_recording(app_id: str, save: str | None = None, spawn: bool = False, serve: bool = False):
    """Return (recording, info) streaming to an .rrd file and/or a spawned viewer, or to a served web viewer.

    ``info`` holds ``rrd`` (the file or None) and ``url`` (the web viewer's address or None). Nothing starts a
    viewer or a server unless asked (Newton's ``ViewerRerun`` always does, see docs/PLAY.md). ``serve`` keeps
    the data in this process's gRPC server, so it cannot be combined with ``save`` (a second sink would
    replace the server's).
    """
    if serve and save is not None:
        raise ValueError("--serve keeps the recording in this process; use --save or --spawn to also write a file")
    rec = rr.RecordingStream(app_id)
    info = {"rrd": None if save is None else str(save), "url": None}
    if serve:
        uri = rec.serve_grpc()
        rr.serve_web_viewer(connect_to=uri, open_browser=False)
        info["url"], info["grpc"] = f"http://localhost:9090/?url={uri}", uri
        return rec, info
    sinks = []
    if spawn:
        rec.spawn(connect=False)
        sinks.append(rr.GrpcSink())
    if save is not None:
        sinks.append(rr.FileSink(str(save)))
    if sinks:
        rec.set_sinks(*sinks)
    return rec, info


class RerunPlayLogger:
    """Log one env's play to a rerun recording: ``log_static()`` once, then ``log_step(...)`` per policy step.

    Args:
        env: a ``LeggedRobot`` (or subclass) after construction.
        rec: the ``rr.RecordingStream`` to write to (see ``open_recording``).
        detail_envs: how many envs (from 0) get scalars, depth images and height scans; all get 3D bodies.
        flush_every: steps between sends of the buffered body transforms and scalars. They go out as
            columns (``send_columns``), about 50x cheaper than one ``log`` call per entity and step; a live
            viewer then lags by this many steps.
    """

    def __init__(self, env, rec: rr.RecordingStream, detail_envs: int = 4, flush_every: int = 25):
        self.env, self.rec = env, rec
        self.num_envs = int(env.num_envs)
        self.detail_envs = min(int(detail_envs), self.num_envs)
        self.geometry: RobotGeometry = robot_geometry_from_scene(env.scene)
        self.bodies = self.geometry.bodies_with_shapes
        self.offsets = view_offsets(env)
        self.trails: list[list[list[np.ndarray]]] = [[[]] for _ in range(self.num_envs)]
        self.step = 0
        self.flush_every = max(1, int(flush_every))
        self._steps: list[int] = []
        self._columns: dict[str, tuple[str, list[np.ndarray]]] = {}

    # ------------------------------------------------------------------------------------------ static
    def log_static(self) -> None:
        """Log the axes, the ground, the tunnel meshes, the display offsets and every robot's primitives."""
        rec, g = self.rec, self.geometry
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        half = float(np.abs(self.offsets[:, :2]).max(initial=0.0)) + 5.0
        rec.log("world/ground", rr.Boxes3D(centers=[[0.0, 0.0, -0.005]], half_sizes=[[half, half, 0.005]],
                                           colors=[(90, 110, 90)], fill_mode="solid"), static=True)
        for k, mesh in enumerate(tunnel_meshes(self.env)):
            rec.log(f"world/tunnel/{k}", rr.Mesh3D(
                vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
                triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
                vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
                albedo_factor=_TUNNEL_COLOR), static=True)
        for i in range(self.num_envs):
            rec.log(f"world/env_{i}", rr.Transform3D(translation=self.offsets[i]), static=True)
            for b in self.bodies:
                self._log_body_primitives(f"world/env_{i}/robot/{g.body_names[b]}", b)
        dof_names = list(getattr(self.env.scene, "dof_names", []))
        for i in range(self.detail_envs):
            for axis in ("lin_x", "lin_y", "yaw_rate"):
                rec.log(f"scalars/env_{i}/velocity/{axis}", rr.SeriesLines(names=["command", "actual"]), static=True)
            if dof_names:
                rec.log(f"scalars/env_{i}/torques", rr.SeriesLines(names=dof_names), static=True)
            rec.log(f"scalars/env_{i}/events", rr.SeriesPoints(names=self._event_names()), static=True)

    def _log_body_primitives(self, path: str, body: int) -> None:
        """Log the primitives of one body, grouped by type, in the body frame (static)."""
        g = self.geometry
        color = body_color(g.body_names[body])
        for geo, name in PRIMITIVE_NAMES.items():
            rows = np.flatnonzero((g.shape_body == body) & (g.shape_type == geo))
            if not len(rows):
                continue
            pos, quat, scale = g.shape_pos[rows], g.shape_quat[rows], g.shape_scale[rows]
            colors = [color] * len(rows)
            if geo == GEO_BOX:
                arch = rr.Boxes3D(centers=pos, half_sizes=scale, quaternions=quat, colors=colors, fill_mode="solid")
            elif geo == GEO_SPHERE:
                arch = rr.Ellipsoids3D(centers=pos, half_sizes=np.repeat(scale[:, :1], 3, axis=1), colors=colors,
                                       fill_mode="solid")
            elif geo == GEO_ELLIPSOID:
                arch = rr.Ellipsoids3D(centers=pos, half_sizes=scale, quaternions=quat, colors=colors,
                                       fill_mode="solid")
            elif geo == GEO_CAPSULE:
                # rerun's capsule runs from its origin along +Z; Newton's is centred on its frame
                start = pos - quat_rotate(quat, np.stack([np.zeros(len(rows)), np.zeros(len(rows)), scale[:, 1]], 1))
                arch = rr.Capsules3D(lengths=2.0 * scale[:, 1], radii=scale[:, 0], translations=start,
                                     quaternions=quat, colors=colors)
            else:  # GEO_CYLINDER, centred in both conventions
                arch = rr.Cylinders3D(lengths=2.0 * scale[:, 1], radii=scale[:, 0], centers=pos, quaternions=quat,
                                      colors=colors, fill_mode="solid")
            self.rec.log(f"{path}/{name}", arch, static=True)

    def _event_names(self) -> list[str]:
        """Return the event series names: reset, time_out, each termination reason, and success if tracked."""
        names = ["reset", "time_out"] + [f"termination_{r}" for r in getattr(self.env, "termination_reasons", {})]
        return names + (["success"] if hasattr(self.env, "success_buf") else [])

    # ------------------------------------------------------------------------------------------ per step
    def log_step(self, obs, rewards: torch.Tensor, dones: torch.Tensor, extras: dict,
                 reward_terms: dict[str, torch.Tensor] | None = None) -> None:
        """Log the state after one ``env.step`` (its outputs passed in) as frame ``self.step``, then advance."""
        env, rec = self.env, self.rec
        rec.set_time(STEP_TIMELINE, sequence=self.step)
        rec.set_time("sim_time", duration=self.step * float(env.step_dt))
        poses = body_poses(env.scene)
        done = _np(dones).astype(bool)
        self._log_bodies(poses, done)
        self._log_contacts(poses)
        self._log_height_scan()
        self._log_depth(obs)
        self._log_scalars(rewards, done, extras, reward_terms or {})
        self._steps.append(self.step)
        self.step += 1
        if len(self._steps) >= self.flush_every:
            self.flush()

    def _buffer(self, path: str, kind: str, row) -> None:
        """Keep one step's value of a fixed-width entity (``"transform"`` or ``"scalars"``) for ``flush``."""
        self._columns.setdefault(path, (kind, []))[1].append(np.asarray(row, dtype=np.float64).ravel())

    def flush(self) -> None:
        """Send the buffered transforms and scalars as columns on the ``step`` and ``sim_time`` timelines."""
        if not self._steps:
            return
        steps = np.asarray(self._steps)
        indexes = [rr.TimeColumn(STEP_TIMELINE, sequence=steps),
                   rr.TimeColumn("sim_time", duration=steps * float(self.env.step_dt))]
        for path, (kind, rows) in self._columns.items():
            a = np.stack(rows)
            if kind == "transform":
                cols = rr.Transform3D.columns(translation=a[:, :3], quaternion=a[:, 3:7])
            else:
                cols = rr.Scalars.columns(scalars=a.ravel()).partition([a.shape[1]] * len(a))
            self.rec.send_columns(path, indexes=indexes, columns=cols)
        self._steps, self._columns = [], {}

    def close(self) -> None:
        """Flush what is buffered and close the recording's sinks (an .rrd gets its footer)."""
        self.flush()
        self.rec.flush()
        self.rec.disconnect()

    def _log_bodies(self, poses: np.ndarray, done: np.ndarray) -> None:
        """Log every shaped body's pose and the base trajectory (a new strip after each reset)."""
        g = self.geometry
        for i in range(self.num_envs):
            for b in self.bodies:
                self._buffer(f"world/env_{i}/robot/{g.body_names[b]}", "transform", poses[i, b])
            if done[i]:
                self.trails[i].append([])  # the robot was teleported back: do not join the two episodes
            self.trails[i][-1].append(poses[i, 0, :3].copy())
            strips = [np.asarray(s) for s in self.trails[i] if len(s) > 1]
            self.rec.log(f"world/env_{i}/base_trajectory",
                         rr.LineStrips3D(strips, colors=[(230, 120, 30)], radii=0.006))

    def _log_contacts(self, poses: np.ndarray) -> None:
        """Log feet in contact and other robot shapes in contact (walls, ground) as points at their origins."""
        env, g = self.env, self.geometry
        in_contact = _np(env.shape_in_contact).astype(bool)  # (N, S) over the robot's shapes
        pos = shape_world_positions(g, poses)
        for i in range(self.num_envs):
            feet = pos[i, in_contact[i] & g.shape_is_foot]
            other = pos[i, in_contact[i] & ~g.shape_is_foot]
            self.rec.log(f"world/env_{i}/foot_contacts", rr.Points3D(feet, colors=[(40, 200, 60)], radii=0.02))
            self.rec.log(f"world/env_{i}/body_collisions", rr.Points3D(other, colors=[(230, 30, 30)], radii=0.03))

    def _log_height_scan(self) -> None:
        """Log the height scan as world points, when the env has one."""
        pts = height_scan_world_points(self.env)
        if pts is None:
            return
        for i in range(self.detail_envs):
            self.rec.log(f"world/env_{i}/height_scan", rr.Points3D(pts[i], colors=[(60, 140, 230)], radii=0.008))

    def _log_depth(self, obs) -> None:
        """Log the raw depth image [m] and the augmented one the policy sees, when the env renders depth."""
        raw, aug = depth_images(self.env, obs)
        cam = getattr(self.env, "depth_camera", None)
        far = float(getattr(cam, "max_range", 0.0)) or (float(raw.max()) if raw is not None else 1.0)
        for i in range(self.detail_envs):
            if raw is not None:
                self.rec.log(f"depth/env_{i}/raw", rr.DepthImage(raw[i], meter=1.0, depth_range=(0.0, far)))
            if aug is not None:  # in the policy's unit: TunnelRobot normalises it to [0, 1] over the camera range
                self.rec.log(f"depth/env_{i}/augmented", rr.DepthImage(aug[i], meter=1.0, depth_range=(0.0, 1.0)))

    def _log_scalars(self, rewards, done: np.ndarray, extras: dict, reward_terms: dict) -> None:
        """Log commanded vs actual velocity, reward terms, torques, energy and reset events."""
        env, rec = self.env, self.rec
        cmd, v, w = _np(env.commands), _np(env.base_lin_vel), _np(env.base_ang_vel)
        tau, step_energy = _np(env.torques), _np(env.abs_torque_dt).sum(-1)
        episode_energy, rew = _np(env.energy_buf), _np(rewards)
        time_out = _np(extras.get("time_outs", np.zeros(self.num_envs))).astype(bool)
        reasons = {k: _np(f).astype(bool) for k, f in getattr(env, "termination_reasons", {}).items()}
        success = _np(env.success_buf).astype(bool) if hasattr(env, "success_buf") else None
        terms = {k: _np(t) for k, t in reward_terms.items()}
        for i in range(self.num_envs):
            if done[i]:
                why = [k for k, f in reasons.items() if f[i]] + (["time_out"] if time_out[i] else [])
                why += ["success"] if success is not None and success[i] else []
                rec.log("events", rr.TextLog(f"env {i} reset at step {self.step}: {', '.join(why) or 'reset'}",
                                             level="WARN" if any(k in reasons for k in why) else "INFO"))
        for i in range(self.detail_envs):
            base, put = f"scalars/env_{i}", self._buffer
            put(f"{base}/velocity/lin_x", "scalars", [cmd[i, 0], v[i, 0]])
            put(f"{base}/velocity/lin_y", "scalars", [cmd[i, 1], v[i, 1]])
            put(f"{base}/velocity/yaw_rate", "scalars", [cmd[i, 2], w[i, 2]])
            put(f"{base}/reward/total", "scalars", [rew[i]])
            for name, value in terms.items():
                put(f"{base}/reward/{name}", "scalars", [value[i]])
            put(f"{base}/torques", "scalars", tau[i])
            put(f"{base}/energy/step", "scalars", [step_energy[i]])
            put(f"{base}/energy/episode", "scalars", [episode_energy[i]])
            events = [float(done[i]), float(time_out[i])] + [float(f[i]) for f in reasons.values()]
            put(f"{base}/events", "scalars", events + ([float(success[i])] if success is not None else []))


def height_scan_world_points(env) -> np.ndarray | None:
    """Return the env's height scan as world points (N, L*P, 3) [m], or None if it has no height scan."""
    pts = getattr(env, "height_scan_points", None)
    if pts is not None:
        return _np(pts).reshape(env.num_envs, -1, 3)
    scanner = getattr(env, "height_scanner", None)
    if scanner is None:
        return None
    h = _np(scanner.heights_torch).reshape(env.num_envs, len(scanner.layers), scanner.num_points)
    base = _np(env.base_pos)
    q = _np(env.base_quat)
    yaw = np.arctan2(2.0 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]), 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2))
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px, py = scanner.points_base[None, :, 0], scanner.points_base[None, :, 1]
    x, y = base[:, :1] + c * px - s * py, base[:, 1:2] + s * px + c * py  # (N, P)
    out = [np.stack([x, y, base[:, 2:3] + h[:, k]], axis=-1) for k in range(h.shape[1])]
    return np.concatenate(out, axis=1)


def depth_images(env, obs) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Return (raw [m], augmented) depth images (N, H, W) of the env and its ``"depth"`` observation, or Nones."""
    raw = getattr(env, "depth_raw", None)
    cam = getattr(env, "depth_camera", None)
    if raw is None and cam is not None:
        raw = cam.depth_torch
    aug = obs.get("depth", None) if hasattr(obs, "get") else None
    hw = (cam.height, cam.width) if cam is not None else None
    raw = _image(raw, env.num_envs, hw)
    aug = _image(aug, env.num_envs, hw or (raw.shape[1:] if raw is not None else None))
    return raw, aug


def _image(x, n: int, hw) -> np.ndarray | None:
    """Return a depth batch as (N, H, W) float32, unflattening with ``hw`` when needed."""
    if x is None:
        return None
    a = _np(x).astype(np.float32)
    if a.ndim == 2:
        if hw is None:
            return None  # a flat vector of unknown image size
        a = a.reshape(n, *hw)
    return a.reshape(n, a.shape[-2], a.shape[-1])


def _np(x) -> np.ndarray:
    """Return a host numpy copy of a tensor, array or scalar."""
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy()
    return np.asarray(x)


def how_to_open(result: dict) -> str:
    """Return the lines telling how to open what a play wrote (recording, viewer URL, exported policies)."""
    lines = [f"[play] run {result['run']} ({os.path.basename(result['checkpoint'])}), {result.get('steps', 0)} steps"]
    if result.get("rrd"):
        lines.append(f"[play] recording: {result['rrd']}\n[play]   open it with:  rerun {result['rrd']}")
        lines.append("[play]   or in a browser: rerun --web-viewer " + str(result["rrd"]))
    if result.get("url"):
        lines.append(f"[play] web viewer: {result['url']}  (native viewer: rerun --connect {result.get('grpc', '')})")
    for kind in ("jit", "onnx"):
        if result.get(kind):
            err = result.get("export_error", {}).get(kind)
            lines.append(f"[play] exported {kind}: {result[kind]} (max |diff| vs PyTorch {err:.1e})")
    return "\n".join(lines)
