"""The paper's real-world testbed as fixed-parameter courses (issue 8, item 5): named scenarios, nothing sampled.

The testbed (paper, Real-World Deployment) is built of modular 1 m tunnel segments at high difficulty:

- ``real_circle``: a circular tunnel of radius r = 0.20 m;
- ``real_triangle``: an equilateral triangle of **edge 0.60 m** (the physical side length, not the project's
  Table II l: l = 0.60 / sqrt(3) = 0.346 m is recorded beside it) whose base (floor) is inclined by
  **40 deg** about the tunnel axis (``rotation_deg = 40``; the paper's next sentence says "30 deg slope":
  paper-spec.md flags it, we follow the testbed description's 40 deg);
- ``real_gap``: a gap tunnel with a 0.50 m-wide opening between the shelves, shelves level (the paper gives
  no angle), the project's usual 0.35 m shelves, 0.45 m ceiling and 0.20 m trench.

A scenario course is ``num_segments`` identical straight, level 1 m blocks laid end to end (no blending
passages: the segments are the same cross-section), after the band courses' approach (the entry passage at the
class's easiest cross-section and a lead-in tapering into the first segment: the robot walks into the tunnel's
mouth, as the real one walks in from the lab floor) and before an exit passage of the segments' section.
``approach=False`` gives the layout before 2026-12-22 (session 18): the entry passage in the segments' section,
the robot spawned inside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .course import Course, CourseOptions, make_fixed_course
from .grid import TunnelGrid, grid_of

SEGMENT_LENGTH = 1.0  # [m] the testbed's modular segments


@dataclass(frozen=True)
class Scenario:
    """A named fixed course: tunnel class, one segment's profile parameters, default segment count."""

    name: str
    tunnel_class: str
    params: dict = field(hash=False)
    num_segments: int = 3
    description: str = ""


SCENARIOS = {
    s.name: s
    for s in (
        Scenario("real_circle", "circle", {"radius": 0.20}, description="circle r = 0.20 m"),
        Scenario("real_triangle", "triangle", {"edge": 0.60, "rotation_deg": 40.0},
                 description="equilateral triangle, edge 0.60 m, floor inclined 40 deg"),
        Scenario("real_gap", "gap", {"gap_width": 0.50, "shelf_angle_deg": 0.0},
                 description="gap 0.50 m wide, level shelves"),
    )
}


def get_scenario(name: str) -> Scenario:
    """Return the scenario called ``name``, or raise ValueError listing the known ones."""
    if name not in SCENARIOS:
        raise ValueError(f"scenario={name!r} is unknown; allowed: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


def scenario_options(options: CourseOptions | None = None) -> CourseOptions:
    """Return ``options`` (or the defaults) with the testbed's 1 m segments."""
    opt = options or CourseOptions()
    return CourseOptions(**{**opt.__dict__, "block_length": SEGMENT_LENGTH})


def make_scenario_course(name: str, num_segments: int | None = None, options: CourseOptions | None = None,
                         approach: bool = True) -> Course:
    """Return the scenario's course: ``num_segments`` (default: the scenario's) identical 1 m segments.

    ``approach`` (default) puts the band courses' approach before the first segment: the entry at the class's
    easiest cross-section and a lead-in tapering into the tunnel's mouth, as the real robot walks into the
    testbed from the lab floor; False spawns the robot inside the first segment's section (the layout before
    2026-12-22, session 18).
    """
    sc = get_scenario(name)
    n = sc.num_segments if num_segments is None else num_segments
    if not isinstance(n, int) or not 1 <= n <= 64:
        raise ValueError(f"num_segments={n!r} is outside the allowed range [1, 64]")
    return make_fixed_course(sc.tunnel_class, [dict(sc.params)] * n, joined=True, options=scenario_options(options),
                             approach=approach)


def make_scenario_grid(name: str, num_cols: int = 1, num_segments: int | None = None, spacing: float = 1.0,
                       options: CourseOptions | None = None, approach: bool = True) -> TunnelGrid:
    """Return a 1 x ``num_cols`` grid of the scenario's course (identical copies: nothing is sampled)."""
    if not isinstance(num_cols, int) or not 1 <= num_cols <= 1000:
        raise ValueError(f"num_cols={num_cols!r} is outside the allowed range [1, 1000]")
    course = make_scenario_course(name, num_segments, options, approach=approach)
    return grid_of([[course] * num_cols], spacing)
