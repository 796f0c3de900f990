"""The tunnel grid inside the simulator: static collision geometry, the ray-cast mesh and centerline tensors.

One grid of courses (legged_gym's terrain pattern); each robot is spawned in its own course cell and many
robots can share a course. Physics uses the courses' convex wall panels as boxes (flat ones exact, curved ones
fitted). By default (``collision="window"``) each world owns a few static boxes that a kernel refills with the
panels near its robot every step (``collision_window.py``); ``"boxes"``, ``"pieces"`` (exact hulls) and
``"mesh"`` (the inner triangle mesh) instead add the whole grid once as shapes shared by every world, which is
exact but slows the broad phase by the grid's size (kept for comparisons). Sensing always uses the mesh.
"""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

import newton
from squid.envs.squid.collision_window import PROBE_HEIGHTS, PROBE_SIDE, auto_window_size
from squid.envs.squid.wall_boxes import WALL_BOX_FITS, course_boxes
from squid.tunnels import TUNNEL_CLASSES, CourseOptions, make_grid, make_scenario_grid
from squid.tunnels.difficulty import BANDS, band_of
from squid.tunnels.walkway import walkway

COLLISION_MODES = ("window", "boxes", "pieces", "mesh")


@wp.kernel(enable_backward=False)
def first_hit_kernel(mesh: wp.uint64, origins: wp.array(dtype=wp.vec3), direction: wp.vec3, max_t: float,
                     t_out: wp.array(dtype=float), face_out: wp.array(dtype=int)):
    """Cast ray i from ``origins[i]`` along ``direction``; write the hit distance and face (-1: no hit)."""
    i = wp.tid()
    q = wp.mesh_query_ray(mesh, origins[i], direction, max_t)
    if q.result:
        t_out[i] = q.t
        face_out[i] = q.face
    else:
        t_out[i] = -1.0
        face_out[i] = -1


def course_options(tcfg) -> CourseOptions:
    """Return the CourseOptions of a tunnel config section (checked: a bad field raises, naming its range)."""
    return CourseOptions(wall_thickness=float(tcfg.wall_thickness), passage_max_skew=float(tcfg.passage_max_skew),
                         training_approach=bool(tcfg.training_approach), block_floor=float(tcfg.block_floor)).check()


class TunnelTerrain:
    """Generate the grid once and expose it to Newton (``add_to_builder``), Warp (``mesh``) and torch."""

    def __init__(self, tcfg, device: torch.device):
        classes = tuple(tcfg.tunnel_classes)
        bands = tuple(tcfg.bands) if tcfg.bands else None  # evaluation: rows are Table II bands
        self.bands = bands
        # every field is read from the config as it is: a saved config is applied onto today's config class
        # (squid.runs.config), so a run saved before a field existed takes today's default (runs before 2026-12-17
        # take today's walls)
        options = course_options(tcfg)
        self.wall_boxes = str(tcfg.wall_boxes)
        if self.wall_boxes not in WALL_BOX_FITS:
            raise ValueError(f"tunnel.wall_boxes={self.wall_boxes!r}; allowed: {', '.join(map(repr, WALL_BOX_FITS))}")
        self.scenario = str(tcfg.scenario or "")
        if self.scenario:  # a real-world scenario: one row of its fixed course (tunnel_classes, rows, bands unused)
            self.bands = None
            self.grid = make_scenario_grid(self.scenario, num_cols=int(tcfg.num_cols), num_segments=int(tcfg.num_blocks),
                                           spacing=float(tcfg.spacing), options=options,
                                           approach=bool(tcfg.scenario_approach))
        else:
            self.grid = make_grid(
                classes, num_rows=int(tcfg.num_rows), num_cols=int(tcfg.num_cols), num_blocks=int(tcfg.num_blocks),
                seed=int(tcfg.seed), spacing=float(tcfg.spacing), bands=bands, options=options,
                max_difficulty=dict(tcfg.max_difficulty or {}),
                block_floor_by_class=dict(tcfg.block_floor_by_class or {}),
            )
        self.stance_half_width = float(tcfg.stance_half_width)
        self.collision = tcfg.collision
        self.contact_gap = float(tcfg.contact_gap)
        if self.collision not in COLLISION_MODES:
            raise ValueError(f"tunnel.collision={self.collision!r}; allowed: {', '.join(map(repr, COLLISION_MODES))}")
        self.panel_friction = float(tcfg.panel_friction)
        self.window_size = int(tcfg.window_size)
        if self.window_size < 0:
            raise ValueError(f"tunnel.window_size={self.window_size}; allowed: 0 (sized from the courses) or a "
                             f"positive number of window boxes per world")
        self.window_radius = float(tcfg.window_radius)
        self.num_rows, self.num_cols = self.grid.num_rows, self.grid.num_cols
        self.device = device
        self.mesh_trimesh = self.grid.mesh
        self._ray_meshes: dict[int, wp.Mesh] = {}
        self._build_tensors(int(tcfg.centerline_points))
        self._ray_meshes.clear()
        self._window_panels: dict[str, np.ndarray] | None = None
        self.window_most = None  # the most panels in reach of a probe point ("window" with window_size 0)
        if self.collision == "window" and self.window_size == 0:
            self.window_size, self.window_most = auto_window_size(self.window_panels(), self.window_probes(),
                                                                  self.window_radius)

    def _build_tensors(self, m: int) -> None:
        """Resample every course's centerline to ``m`` points in grid coordinates, with floor and ceiling."""
        r, c = self.num_rows, self.num_cols
        points, tangents, s_all = np.zeros((r, c, m, 3)), np.zeros((r, c, m, 3)), np.zeros((r, c, m))
        floor, ceiling = np.zeros((r, c, m)), np.zeros((r, c, m))
        roll, floor_mid = np.zeros((r, c, m)), np.zeros((r, c, m))
        length, band = np.zeros((r, c)), np.zeros((r, c), dtype=np.int64)
        for i, j, course, origin in self.grid.placed():
            s = np.linspace(0.0, course.length, m)
            _, t = course.centerline.sample(s)
            walk, left, right, ceil = self._walkway(course, s)
            offset = np.asarray(origin) - np.asarray(course.entry)
            points[i, j], tangents[i, j], s_all[i, j] = walk + offset, t, s
            centre = np.interp(s, course.centerline.s, course.floor_height)
            floor[i, j] = np.maximum(centre, np.maximum(left, right)) + offset[2]
            # a floor tilted across the tunnel (rotated triangle) asks for a rolled spawn: feet on both sides
            roll[i, j] = np.clip(np.arctan2(left - right, 2.0 * self.stance_half_width), -0.7, 0.7)
            floor_mid[i, j] = np.maximum(centre, 0.5 * (left + right)) + offset[2]
            ceiling[i, j] = ceil + offset[2]
            length[i, j] = course.length
            if self.bands is not None:
                band[i, j] = BANDS.index(self.bands[i])
            else:
                band[i, j] = BANDS.index(band_of(course.tunnel_class, float(self.grid.difficulty[i, j])))
        as_t = lambda a, dt=torch.float: torch.tensor(a, dtype=dt, device=self.device)  # noqa: E731
        self.cl_points, self.cl_tangents, self.cl_s = as_t(points), as_t(tangents), as_t(s_all)
        self.cl_floor, self.cl_ceiling, self.length = as_t(floor), as_t(ceiling), as_t(length)
        self.cl_roll, self.cl_floor_mid = as_t(roll), as_t(floor_mid)
        self.class_index = as_t(self.grid.class_index, torch.long)
        self.band_index = as_t(band, torch.long)
        self.difficulty = as_t(self.grid.difficulty)

    def spawn_cells(self, spawn_s: float, max_height: float) -> dict[str, torch.Tensor]:
        """Return per-cell spawn tensors (rows, cols, ...): walkway point, tangent, roll, mid-stance floor, height.

        The spawn sits at the resampled walkway point nearest ``spawn_s`` [m]; its height above the mid-stance
        floor is ``max_height`` [m], lowered to leave 0.08 m under the ceiling over that floor.
        """
        k = torch.argmin(torch.abs(self.cl_s - spawn_s), dim=-1, keepdim=True)  # (R, C, 1)
        pick = lambda a: torch.gather(a, 2, k).squeeze(-1)  # noqa: E731
        pick3 = lambda a: torch.gather(a, 2, k.unsqueeze(-1).expand(-1, -1, 1, 3)).squeeze(2)  # noqa: E731
        # room over the mid-stance floor the base stands on, not over the higher foothold: on a floor tilted ~40 deg
        # (a triangle rotated 40-44 deg) the higher foothold lies 0.17 m above the mid-stance floor, and measuring
        # from it spawned the Go2 0.22 m above its floor in the default pose, feet in the floor; it stood there
        # for the whole episode (docs/RESULTS.md, session 16). Level floors have the two equal.
        room = pick(self.cl_ceiling) - pick(self.cl_floor_mid)
        return {"point": pick3(self.cl_points), "tangent": pick3(self.cl_tangents), "roll": pick(self.cl_roll),
                "floor": pick(self.cl_floor_mid), "height": torch.clamp(room - 0.08, max=max_height)}

    def _walkway(self, course, s: np.ndarray):
        """Return the walkway along ``s`` [course frame] (``squid.tunnels.walkway``, cast with Warp)."""
        return walkway(course, s, self.stance_half_width, lambda o, d: self._first_hit(course, o, d))

    def _first_hit(self, course, origins: np.ndarray, direction: float) -> np.ndarray:
        """Return the z of each vertical ray's first hit on an inner face seen from inside (nan otherwise).

        Cast with Warp on the CPU against the course mesh (its BVH is built once per course): trimesh's ray
        queries need rtree and took 18 of the 43 s of a 24-course build.
        """
        key = id(course)
        if key not in self._ray_meshes:
            v = np.asarray(course.mesh.vertices, dtype=np.float32)
            f = np.asarray(course.mesh.faces, dtype=np.int32).ravel()
            self._ray_meshes[key] = wp.Mesh(points=wp.array(v, dtype=wp.vec3, device="cpu"),
                                            indices=wp.array(f, dtype=int, device="cpu"))
        mesh = self._ray_meshes[key]
        n = len(origins)
        t = wp.zeros(n, dtype=float, device="cpu")
        face = wp.zeros(n, dtype=int, device="cpu")
        wp.launch(first_hit_kernel, dim=n, device="cpu",
                  inputs=[mesh.id, wp.array(np.asarray(origins, np.float32), dtype=wp.vec3, device="cpu"),
                          wp.vec3(0.0, 0.0, float(direction)), 1.0e3], outputs=[t, face])
        t, face = t.numpy(), face.numpy()
        out = np.full(n, np.nan)
        hit = face >= 0
        # inner faces point into the pathway: seen from inside, a floor faces up, a ceiling faces down
        facing = np.zeros(n, dtype=bool)
        facing[hit] = course.mesh.face_normals[face[hit], 2] * direction < 0.0
        out[facing] = np.asarray(origins)[facing, 2] + direction * t[facing]
        return out

    def _shape_cfg(self) -> newton.ModelBuilder.ShapeConfig:
        """Return the panels' shape config."""
        # a small contact gap: Newton's default 0.1 m makes every panel within 10 cm of a robot in a narrow
        # tunnel a contact (about 1,000 per robot), which overflows the solver buffers and slows it down
        return newton.ModelBuilder.ShapeConfig(mu=self.panel_friction, gap=self.contact_gap)

    def add_window_shapes(self, robot_builder: newton.ModelBuilder) -> int:
        """Add ``window_size`` static boxes to the template world (``"window"`` mode); return the first's index."""
        first = robot_builder.shape_count
        cfg = self._shape_cfg()
        for k in range(self.window_size):
            f = 0.1 * k  # parked until the first step fills them (see collision_window.py)
            robot_builder.add_shape_box(body=-1, xform=wp.transform((f, f, -50.0 - f), (0.0, 0.0, 0.0, 1.0)),
                                        hx=0.01, hy=0.01, hz=0.01, cfg=cfg, label=f"tunnel_window_{k}")
        return first

    def window_probes(self) -> list[np.ndarray]:
        """Return per cell (row-major) the base positions the auto window size is taken over (Q, 3): every
        resampled walkway point at PROBE_HEIGHTS above the floor, on the walkway and PROBE_SIDE to either side."""
        up = np.array([0.0, 0.0, 1.0])
        probes = []
        for i in range(self.num_rows):
            for j in range(self.num_cols):
                points, tangent = self.cl_points[i, j].cpu().numpy(), self.cl_tangents[i, j].cpu().numpy()
                side = np.cross(up, tangent)
                side /= np.linalg.norm(side, axis=-1, keepdims=True) + 1e-9
                floor = self.cl_floor[i, j].cpu().numpy()
                base = np.concatenate([points[:, :2], floor[:, None]], axis=-1)
                probes.append(np.concatenate([base + dy * side + [0.0, 0.0, dz]
                                              for dz in PROBE_HEIGHTS for dy in (-PROBE_SIDE, 0.0, PROBE_SIDE)]))
        return probes

    def window_panels(self) -> dict[str, np.ndarray]:
        """Return every cell's panels as boxes: ``xform`` (P, 7) xyz + xyzw, ``half`` (P, 3), ``start``/``end``.

        Cells are indexed row-major (``row * num_cols + col``), as ``CollisionWindow.set_cells`` expects.
        """
        if self._window_panels is None:
            self._window_panels = self._build_window_panels()
        return self._window_panels

    def _build_window_panels(self) -> dict[str, np.ndarray]:
        """Compute ``window_panels`` once."""
        xforms, halves = [], []
        start = np.zeros(self.num_rows * self.num_cols, dtype=np.int64)
        end = np.zeros_like(start)
        count = 0
        for i, j, course, origin in self.grid.placed():
            c, q, h = course_boxes(course, origin, self.wall_boxes)
            cell = i * self.num_cols + j
            start[cell], end[cell] = count, count + len(c)
            count += len(c)
            xforms.append(np.concatenate([c, q], axis=1))
            halves.append(h)
        return {"xform": np.concatenate(xforms), "half": np.concatenate(halves), "start": start, "end": end}

    def add_to_builder(self, builder: newton.ModelBuilder) -> int:
        """Add the grid as static global shapes (body -1) to ``builder``; return the number of shapes."""
        cfg = self._shape_cfg()
        if self.collision == "window":
            return 0
        if self.collision == "mesh":
            mesh = self.mesh_trimesh
            builder.add_shape_mesh(
                body=-1, mesh=newton.Mesh(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces).ravel(),
                                          compute_inertia=False, is_solid=False),
                cfg=cfg, label="tunnel_mesh",
            )
            return 1
        if self.collision == "boxes":
            return self._add_boxes(builder, cfg)
        count = 0
        for _, _, course, origin in self.grid.placed():
            offset = np.asarray(origin, dtype=float) - np.asarray(course.entry, dtype=float)
            for piece in course.pieces:
                if piece.is_box:
                    xf = wp.transform(tuple(np.asarray(piece.center) + offset), tuple(piece.quat_xyzw))
                    hx, hy, hz = (float(v) for v in piece.half_extents)
                    builder.add_shape_box(body=-1, xform=xf, hx=hx, hy=hy, hz=hz, cfg=cfg)
                else:
                    hull = piece.to_trimesh()
                    verts = np.asarray(hull.vertices, dtype=np.float32) + offset.astype(np.float32)
                    mesh = newton.Mesh(verts, np.asarray(hull.faces).ravel(), compute_inertia=False)
                    builder.add_shape_convex_hull(body=-1, mesh=mesh, cfg=cfg)
                count += 1
        return count

    def _add_boxes(self, builder: newton.ModelBuilder, cfg) -> int:
        """Add every piece of every course as a global box."""
        centers, quats, halves = [], [], []
        for _, _, course, origin in self.grid.placed():
            c, q, h = course_boxes(course, origin, self.wall_boxes)
            centers.extend(c), quats.extend(q), halves.extend(h)
        for c, q, h in zip(centers, quats, halves):
            builder.add_shape_box(body=-1, xform=wp.transform(tuple(map(float, c)), tuple(map(float, q))),
                                  hx=float(h[0]), hy=float(h[1]), hz=float(h[2]), cfg=cfg)
        return len(centers)

    def warp_mesh(self, device) -> wp.Mesh:
        """Return the merged inner surface as a ``wp.Mesh`` for the height scan and the depth camera."""
        v = np.asarray(self.mesh_trimesh.vertices, dtype=np.float32)
        f = np.asarray(self.mesh_trimesh.faces, dtype=np.int32).ravel()
        return wp.Mesh(points=wp.array(v, dtype=wp.vec3, device=device), indices=wp.array(f, dtype=int, device=device))

    @property
    def class_names(self) -> tuple[str, ...]:
        """Return the tunnel class names indexed by ``class_index``."""
        return TUNNEL_CLASSES


def auto_window_terrain(task: str) -> TunnelTerrain:
    """Build (on the CPU) the terrain of a registered tunnel task's default grid with the window sized from the
    courses (``tunnel.window_size = 0``), as a GPU run of that task builds it."""
    from squid.envs import task_registry  # here: the registry imports the tasks, which import this module

    cfg, _ = task_registry.get_cfgs(task)
    cfg.tunnel.window_size = 0
    return TunnelTerrain(cfg.tunnel, torch.device("cpu"))
