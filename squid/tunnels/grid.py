"""A legged_gym-style terrain grid of courses: rows are difficulty levels, columns variants.

Row i (along +x) holds difficulty level i; column j (along +y) holds a variant, cycling over
the requested tunnel classes when several are mixed. Each course's env origin is its entry,
with the entry floor at z = 0. Units are metres.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import trimesh

from . import difficulty as dif
from .course import Course, CourseOptions, make_course
from .pieces import ConvexPiece
from .registry import TUNNEL_CLASSES, check_tunnel_class, profile_type


@dataclass
class TunnelGrid:
    """Courses (rows x cols), their origins (rows, cols, 3) m, class indices and difficulty levels."""

    courses: list[list[Course]]
    origins: np.ndarray
    class_index: np.ndarray  # (rows, cols) index into TUNNEL_CLASSES
    difficulty_level: np.ndarray  # (rows, cols) row index: 0 is easiest
    difficulty: np.ndarray  # (rows, cols) the row's Table I difficulty, NaN for band rows
    bands: tuple[str, ...] | None

    @property
    def num_rows(self) -> int:
        """Return the number of difficulty levels."""
        return self.origins.shape[0]

    @property
    def num_cols(self) -> int:
        """Return the number of variants per level."""
        return self.origins.shape[1]

    def placed(self):
        """Yield (row, col, course, origin) for every course."""
        for i in range(self.num_rows):
            for j in range(self.num_cols):
                yield i, j, self.courses[i][j], self.origins[i, j]

    @property
    def mesh(self) -> trimesh.Trimesh:
        """Return every course's sensing surface (inner surface and exit apron) merged, in grid coordinates."""
        meshes = []
        for _, _, course, origin in self.placed():
            m = course.sensing_mesh.copy()
            m.apply_translation(origin - course.entry)
            meshes.append(m)
        return trimesh.util.concatenate(meshes)

    @property
    def pieces(self) -> list[ConvexPiece]:
        """Return all convex pieces in grid coordinates."""
        return [p.translated(origin - course.entry) for _, _, course, origin in self.placed() for p in course.pieces]


def make_grid(
    tunnel_classes: str | tuple[str, ...] = TUNNEL_CLASSES,
    num_rows: int = 5,
    num_cols: int = 4,
    num_blocks: int = 6,
    seed: int = 0,
    bands: tuple[str, ...] | None = None,
    spacing: float = 1.0,
    options: CourseOptions | None = None,
    max_difficulty: dict[str, float] | None = None,
    block_floor_by_class: dict[str, float] | None = None,
) -> TunnelGrid:
    """Generate a grid of courses: row i at difficulty d_top i / (rows - 1), or at ``bands[i]``.

    Columns cycle over ``tunnel_classes``; ``spacing`` (m) is the free space between courses. ``d_top`` is the
    class's ``DIFFICULTY_MAX`` or, when ``max_difficulty`` names the class, that value: lower (training: stop
    the curriculum where the articulated passability study finds the sections impassable) or, for a class with
    sections past Table II (``Profile.d_beyond``: the gap), up to that.
    ``block_floor_by_class`` gives a class its own ``CourseOptions.block_floor`` (a mixed grid whose triangle
    columns rise as the triangle expert's own grid does, while the other classes keep ``options``' floor).
    """
    classes = (tunnel_classes,) if isinstance(tunnel_classes, str) else tuple(tunnel_classes)
    if not classes:
        raise ValueError("tunnel_classes is empty; allowed: " + ", ".join(TUNNEL_CLASSES))
    for c in classes:
        check_tunnel_class(c)
    if bands is not None:
        bands = tuple(dif.check_band(b) for b in bands)
        num_rows = len(bands)
    for name, value in (("num_rows", num_rows), ("num_cols", num_cols)):
        if not isinstance(value, (int, np.integer)) or not 1 <= value <= 1000:
            raise ValueError(f"{name}={value!r} is outside the allowed range [1, 1000]")
    if not isinstance(spacing, (int, float, np.number)) or not np.isfinite(spacing) or not 0.0 <= spacing <= 100.0:
        raise ValueError(f"spacing={spacing!r} m is outside the allowed range [0, 100] (overlapping or non-finite "
                         "courses)")
    top = dict(dif.DIFFICULTY_MAX)
    for cls, d_top in (max_difficulty or {}).items():
        check_tunnel_class(cls)
        limit = profile_type(cls).d_train_max()
        if not isinstance(d_top, (int, float)) or not 0.0 < d_top <= limit:
            raise ValueError(f"max_difficulty[{cls!r}]={d_top!r} is outside (0, {limit}]")
        top[cls] = float(d_top)
    base = (options or CourseOptions()).check()
    class_options = {c: base for c in classes}
    for cls, floor in (block_floor_by_class or {}).items():
        check_tunnel_class(cls)
        if not isinstance(floor, (int, float)):
            raise ValueError(f"block_floor_by_class[{cls!r}]={floor!r} is not a number")
        try:
            class_options[cls] = replace(base, block_floor=float(floor)).check()
        except ValueError as err:
            raise ValueError(f"block_floor_by_class[{cls!r}]: {err}") from None
    courses, class_index, difficulty = [], np.zeros((num_rows, num_cols), int), np.full((num_rows, num_cols), np.nan)
    for i in range(num_rows):
        row = []
        for j in range(num_cols):
            cls = classes[j % len(classes)]
            course_seed = int(np.random.SeedSequence([seed, i, j]).generate_state(1)[0])
            if bands is None:
                d = top[cls] * (i / (num_rows - 1) if num_rows > 1 else 1.0)
                row.append(make_course(cls, difficulty=d, seed=course_seed, num_blocks=num_blocks,
                                       options=class_options[cls]))
                difficulty[i, j] = d
            else:
                row.append(make_course(cls, band=bands[i], seed=course_seed, num_blocks=num_blocks,
                                       options=class_options[cls]))
            class_index[i, j] = TUNNEL_CLASSES.index(cls)
        courses.append(row)
    origins = _layout(courses, spacing)
    level = np.repeat(np.arange(num_rows)[:, None], num_cols, axis=1)
    return TunnelGrid(courses, origins, class_index, level, difficulty, bands)


def grid_of(courses: list[list[Course]], spacing: float = 1.0) -> TunnelGrid:
    """Lay out given courses (rows x cols, e.g. fixed-parameter ones) as a grid, ``spacing`` (m) apart.

    Row i is difficulty level i; a cell's difficulty is its course's hardest block (Table I scale).
    """
    if not courses or not courses[0] or any(len(row) != len(courses[0]) for row in courses):
        raise ValueError("courses must be a non-empty rectangular list of rows of courses")
    rows, cols = len(courses), len(courses[0])
    class_index = np.array([[c.class_index for c in row] for row in courses], dtype=int)
    difficulty = np.array([[max(b["difficulty"] for b in c.params) for c in row] for row in courses], dtype=float)
    level = np.repeat(np.arange(rows)[:, None], cols, axis=1)
    return TunnelGrid([list(r) for r in courses], _layout(courses, spacing), class_index, level, difficulty, None)


def _layout(courses, spacing) -> np.ndarray:
    """Place entries so that no two courses' wall bounds overlap (x by row, y by column)."""
    lo = np.array([[_bounds(c)[0] for c in row] for row in courses])  # (rows, cols, 3) relative to entry
    hi = np.array([[_bounds(c)[1] for c in row] for row in courses])
    row_pitch = float((hi[..., 0] - lo[..., 0]).max()) + spacing
    col_pitch = float((hi[..., 1].max() - lo[..., 1].min())) + spacing
    rows, cols = lo.shape[:2]
    origins = np.zeros((rows, cols, 3))
    origins[..., 0] = (np.arange(rows) * row_pitch)[:, None] - lo[..., 0].min()
    origins[..., 1] = (np.arange(cols) * col_pitch)[None, :] - lo[..., 1].min()
    return origins


def _bounds(course: Course):
    """Return the course's (min, max) corners (m) relative to its entry: its walls and its exit apron."""
    aprons = [course.apron.vertices] if course.apron is not None else []
    v = np.concatenate([p.vertices for p in course.pieces] + aprons) - course.entry
    return v.min(axis=0), v.max(axis=0)
