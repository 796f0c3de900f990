"""Passability: the largest box of the Go2's crouched envelope that fits a cross-section.

The envelope is a box, width across the thighs by crouched height (docs/TUNNELS.md gives the
sources): Go2 width at thighs 0.3085 m, calves 0.310 m (shared/docs/go2-facts.md, 4d), rounded to
0.31 m; crouched height 0.22 m (trunk top with the base lowered to about 0.16 m). ``margin`` is
added on both sides and above. Geometry only: whether the policy can crawl through is training's
question, and impassable cases stay in the evaluation (they score 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path
from scipy import ndimage

from .profiles import Profile

GO2_CROUCH_WIDTH = 0.31  # m, across the thighs and calves
GO2_CROUCH_HEIGHT = 0.22  # m, floor to trunk top, crouched
GO2_STAND_HEIGHT = 0.40  # m, standing (real robot 0.70 x 0.31 x 0.40)
DEFAULT_MARGIN = 0.01  # m on each side and above
RESOLUTION = 0.002  # m per raster cell


@dataclass
class Passability:
    """Fit of the envelope box in one cross-section (m): clearances, the fitted box, the verdict."""

    required_width: float
    required_height: float
    max_height_at_width: float  # tallest box of the required width that fits (0 if none)
    max_width_at_height: float  # widest box of the required height that fits (0 if none)
    box_center: tuple[float, float] | None  # (u, v) of a fitting box, None if none fits
    passable: bool

    @property
    def height_clearance(self) -> float:
        """Return the spare height (m) over the envelope at the required width; negative if blocked."""
        return self.max_height_at_width - self.required_height

    @property
    def width_clearance(self) -> float:
        """Return the spare width (m) over the envelope at the required height; negative if blocked."""
        return self.max_width_at_height - self.required_width


def _raster(polygon: np.ndarray, resolution: float):
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    us = np.arange(lo[0] + resolution / 2, hi[0], resolution)
    vs = np.arange(lo[1] + resolution / 2, hi[1], resolution)
    uu, vv = np.meshgrid(us, vs)  # rows are v, columns are u
    free = Path(polygon).contains_points(np.stack([uu.ravel(), vv.ravel()], 1)).reshape(uu.shape)
    return free, us, vs


def _fits(free, width_cells, height_cells):
    """Return the mask of box lower-left cells where a box of the given cells fits."""
    if width_cells > free.shape[1] or height_cells > free.shape[0]:
        return np.zeros_like(free)
    # A box fits where every cell under it is free: erosion by the box, anchored at its corner.
    eroded = ndimage.minimum_filter(free.astype(np.uint8), size=(height_cells, width_cells),
                                    origin=(-(height_cells // 2), -(width_cells // 2)), mode="constant")
    eroded[free.shape[0] - height_cells + 1:, :] = 0
    eroded[:, free.shape[1] - width_cells + 1:] = 0
    return eroded.astype(bool)


def _largest(free, fixed_cells, along_height: bool) -> int:
    lo, hi = 0, free.shape[0] if along_height else free.shape[1]
    while lo < hi:  # largest n such that a box (fixed x n) fits, by bisection
        mid = (lo + hi + 1) // 2
        ok = _fits(free, fixed_cells, mid) if along_height else _fits(free, mid, fixed_cells)
        lo, hi = (mid, hi) if ok.any() else (lo, mid - 1)
    return lo


def passability(
    profile: Profile,
    width: float = GO2_CROUCH_WIDTH,
    height: float = GO2_CROUCH_HEIGHT,
    margin: float = DEFAULT_MARGIN,
    resolution: float = RESOLUTION,
) -> Passability:
    """Fit the envelope box (width + 2 margin) x (height + margin), in metres, into ``profile``."""
    if min(width, height) <= 0 or margin < 0:
        raise ValueError(f"width={width!r}, height={height!r} must be > 0 and margin={margin!r} >= 0")
    free, us, vs = _raster(profile.polygon(), resolution)
    if profile.body_floor is not None:
        # The class's floor for bodies (the gap: the shelves' inner edges); a box below it is a fall, not a way through.
        free &= (vs >= profile.body_floor)[:, None]
    req_w, req_h = width + 2 * margin, height + margin
    w_cells, h_cells = int(np.ceil(req_w / resolution)), int(np.ceil(req_h / resolution))
    max_h = _largest(free, w_cells, along_height=True) * resolution
    max_w = _largest(free, h_cells, along_height=False) * resolution
    where = _fits(free, w_cells, h_cells)
    center = None
    if where.any():
        # Of all fitting places, the most central, then the one whose bottom is nearest the floor
        # datum v = 0 (for the gap: level with the shelves' inner edges, not down in the trench).
        rows, cols = np.nonzero(where)
        central = np.round(np.abs(us[cols] - resolution / 2 + req_w / 2), 2)
        best = np.lexsort((np.abs(vs[rows] - resolution / 2), central))[0]
        center = (float(us[cols[best]] - resolution / 2 + req_w / 2), float(vs[rows[best]] - resolution / 2 + req_h / 2))
    return Passability(req_w, req_h, max_h, max_w, center, center is not None)
