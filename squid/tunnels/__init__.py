"""Procedural tunnel generator (pure geometry: numpy, trimesh, scipy; no simulator import).

The paper's four tunnel classes (one module each in ``classes/``, listed in ``registry.py``), their
difficulty-parameterised cross-sections (Tables I, II), courses of rising difficulty, legged_gym-style
grids, passability, USD export and mesh import. Coordinates are metres, z up; a course runs along +x
from its entry at the local origin.
"""

from .classes.circle import CircleProfile
from .classes.gap import GapProfile
from .classes.half_circle import HalfCircleProfile
from .classes.triangle import TRIANGLE_EDGE_PER_L, TriangleProfile
from .course import Course, Labels, make_course, make_fixed_course
from .difficulty import BANDS, DIFFICULTY_MAX, TABLE_II
from .grid import TunnelGrid, grid_of, make_grid
from .options import CourseOptions
from .pieces import ConvexPiece
from .profiles import Profile
from .registry import TUNNEL_CLASSES, make_profile, profile_type, register, unregister
from .scenarios import SCENARIOS, Scenario, make_scenario_course, make_scenario_grid

__all__ = [
    "BANDS", "DIFFICULTY_MAX", "TABLE_II", "TRIANGLE_EDGE_PER_L", "TUNNEL_CLASSES",
    "CircleProfile", "ConvexPiece", "Course", "CourseOptions", "GapProfile", "HalfCircleProfile", "Labels",
    "Profile", "SCENARIOS", "Scenario", "TriangleProfile", "TunnelGrid", "grid_of", "make_course", "make_fixed_course",
    "make_grid", "make_profile", "make_scenario_course", "make_scenario_grid", "profile_type", "register",
    "unregister",
]
