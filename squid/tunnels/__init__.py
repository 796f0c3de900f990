"""Procedural tunnel generator (pure geometry: numpy, trimesh, scipy; no simulator import).

The four tunnel classes of the paper, difficulty-parameterised cross-sections (Tables I, II),
courses of rising difficulty, legged_gym-style grids, passability, USD export and mesh import.
Coordinates are metres, z up; a course runs along +x from its entry at the local origin.
"""

from .course import Course, CourseOptions, Labels, make_course, make_fixed_course
from .difficulty import BANDS, DIFFICULTY_MAX, TABLE_II
from .grid import TunnelGrid, grid_of, make_grid
from .pieces import ConvexPiece
from .scenarios import SCENARIOS, Scenario, make_scenario_course, make_scenario_grid
from .profiles import (
    TRIANGLE_EDGE_PER_L,
    TUNNEL_CLASSES,
    CircleProfile,
    GapProfile,
    HalfCircleProfile,
    Profile,
    TriangleProfile,
    make_profile,
)

__all__ = [
    "BANDS", "DIFFICULTY_MAX", "TABLE_II", "TRIANGLE_EDGE_PER_L", "TUNNEL_CLASSES",
    "CircleProfile", "ConvexPiece", "Course", "CourseOptions", "GapProfile", "HalfCircleProfile", "Labels",
    "Profile", "SCENARIOS", "Scenario", "TriangleProfile", "TunnelGrid", "grid_of", "make_course", "make_fixed_course",
    "make_grid", "make_profile", "make_scenario_course", "make_scenario_grid",
]
