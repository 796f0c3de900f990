"""``CourseOptions``: the lengths, counts and limits of course generation, and the classes' own readings.

Its own module because the tunnel classes' hooks read it (the triangle: ``triangle_edge_per_l``) and
difficulty.py builds it, while course.py, which uses it most, imports both.
"""

from __future__ import annotations

from dataclasses import dataclass

from .classes.triangle import TRIANGLE_EDGE_PER_L
from .pieces import WALL_THICKNESS


@dataclass
class CourseOptions:
    """Lengths (m), segment counts, slope and turn limits (deg), wall thickness (m) and triangle size reading."""

    block_length: float = 1.0  # the paper's real testbed uses 1 m segments
    passage_length: float = 0.4
    passage_segments: int = 2  # the fewest; a twisting or tapering passage gets more (passage_max_skew)
    # [m] passages and lead-ins/outs are cut into as many segments (up to passage_segments_max) as keep every
    # wall quad this close to a parallelogram (pieces.quad_skew): the collision box of a twisted or tapered
    # quad misses its surface or overhangs its edges by about the skew, and an overhang is a lip in the pathway
    passage_max_skew: float = 0.06
    passage_segments_max: int = 16
    # [m] the entry holds the whole standing Go2 at the spawn (TunnelRobotCfg.tunnel.spawn_s = 0.4 m, head front
    # 0.34 m ahead of the base): with 0.5 m the head began inside a band course's lead-in taper, and the first step
    # ended 6 of 10 circle medium trials and every high one by a head contact (benchmarks/spawn_contacts.py)
    entry_length: float = 0.8
    exit_length: float = 0.5
    # [m] the floor goes on this far past the exit, level, as a real tunnel stands on the lab floor: the sensing
    # mesh only (height scan, depth, the "mesh" collision mode; episodes end at length - exit_margin, before a
    # foot gets there). Without it the height scan's front rows read misses (-1 m) over the last 0.6 m: 6 of
    # the half-circle expert's 12 high-band time-outs (seed 1) stood still there (docs/DESIGN.md, deviation 16)
    exit_apron: float = 0.7
    apron_half_width: float = 0.6  # [m] each side of the centerline (the height scan reaches 0.4 m)
    lead_length: float = 0.4
    slope_max_deg: float = 8.0  # |pitch| of a block
    turn_max_deg: float = 15.0  # |yaw change| in one passage
    wall_thickness: float = WALL_THICKNESS
    base_angles: int = 12  # extra ring rays so blends between unlike sections stay smooth
    # Triangle edge per unit of the paper's l: sqrt(3) reads l as centroid-to-vertex (classes/triangle.py
    # says why); 1.0 reads l literally as the edge (then no triangle admits the Go2 envelope).
    triangle_edge_per_l: float = TRIANGLE_EDGE_PER_L
    # Band (evaluation) courses: entry and lead-in at the class's easiest cross-section, blending into the
    # first band block (Profile.approach says why); False starts inside block 1's cross-section.
    band_approach: bool = True
    # Training (difficulty) courses: True gives them the same approach as band courses (entry and lead-in at
    # the easiest cross-section, tapering into block 1), so the curriculum's rows teach the taper that every
    # band course begins with; block_floor f makes their blocks rise from f d to d instead of from 0 to d
    # (block k uniformly in d (f + (1 - f)(k + U)/n)). Off by default (the courses of before 2026-12-18).
    training_approach: bool = False
    block_floor: float = 0.0

    def check(self) -> "CourseOptions":
        """Return self, or raise ValueError naming the first field outside its allowed range."""
        limits = {"block_length": (0.1, 10.0), "passage_length": (0.05, 10.0), "passage_segments": (1, 32),
                  "passage_max_skew": (1e-4, 1.0), "passage_segments_max": (1, 64),
                  "entry_length": (0.05, 10.0), "exit_length": (0.05, 10.0), "lead_length": (0.05, 10.0),
                  "exit_apron": (0.0, 10.0), "apron_half_width": (0.05, 5.0),
                  "slope_max_deg": (0.0, 30.0),
                  "turn_max_deg": (0.0, 90.0), "wall_thickness": (0.001, 1.0), "base_angles": (0, 360),
                  "triangle_edge_per_l": (0.5, 2.0), "block_floor": (0.0, 0.9)}
        for name, (lo, hi) in limits.items():
            value = getattr(self, name)
            if not lo <= value <= hi:
                raise ValueError(f"CourseOptions.{name}={value!r} is outside the allowed range [{lo}, {hi}]")
        return self
