"""The collision boxes of the tunnel walls stay out of the pathway that the ray-cast mesh shows.

Reference: the course's trimesh surface (``squid.tunnels.pathway``: a point is in the pathway when a vertical ray
from it crosses the surface an odd number of times; its depth is trimesh's distance to the surface). Before
2026-12-17 the boxes of twisted passage panels, fitted to all eight panel corners, reached up to 7.7 cm into the
pathway of triangle passages, where the triangle experts stalled.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from squid.tunnels.pathway import box_points, depth_in_pathway


def test_a_panel_box_lies_behind_its_twisted_quad():
    """Every inner corner of a twisted panel lies on or in front of the box's inner face, and the box has the
    wall's thickness behind it."""
    from squid.envs.squid.tunnel_terrain import panel_boxes

    quad = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.02], [0.3, 0.2, -0.01], [0.0, 0.2, 0.03]])  # 4 cm twist
    panel = np.concatenate([quad, quad + [0.0, 0.0, -0.1]])[None]  # the wall, 0.1 m thick, lies below (-z)
    c, q, h = panel_boxes(panel)
    rot = Rotation.from_quat(q[0])
    outward = rot.apply([0.0, 0.0, 1.0])
    assert outward[2] < -0.99  # the box's third axis points into the wall
    assert h[0, 2] == pytest.approx(0.05)
    along = (quad - c[0]) @ outward  # the inner face is at -h_z along the outward axis
    assert np.all(along <= -h[0, 2] + 1e-9), "a corner lies behind the inner face: the box stands in the pathway"
    assert along.max() == pytest.approx(-h[0, 2])  # ...at the outermost corner, so the dent is no deeper


@pytest.mark.parametrize("tunnel_class", ["triangle", "gap"])
def test_wall_boxes_stay_out_of_the_pathway(tunnel_class):
    """Twisting and tapering passages (unlike rotations, gap widths and angles next to each other): no box
    point lies more than 1.5 cm inside the pathway (boxes fitted to all eight corners reached 6.0 and 3.5 cm)."""
    from squid.envs.squid.tunnel_terrain import TunnelTerrain
    from squid.tunnels import CourseOptions, make_course

    params = {"triangle": [{"edge": 0.83, "rotation_deg": 68.0}, {"edge": 0.83, "rotation_deg": 12.0},
                           {"edge": 0.75, "rotation_deg": 56.0}],
              "gap": None}[tunnel_class]
    kw = {"block_params": params} if params else {"band": "medium", "seed": 0}
    course = make_course(tunnel_class, options=CourseOptions(wall_thickness=0.1), **kw)
    c, q, h = TunnelTerrain._course_boxes(course, course.entry)
    depth = depth_in_pathway(course.mesh, box_points(c, q, h, 300, np.random.default_rng(0)))
    assert depth.max() < 0.015, f"a wall box reaches {depth.max() * 100:.1f} cm into the pathway"
