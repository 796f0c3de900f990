"""Shared references for the tunnel tests: trimesh ray casts from a course's centerline."""

import numpy as np
import pytest

from squid.tunnels import make_course


def cast(mesh, origins, directions):
    """Return hit points (N, 3) (NaN where a ray escapes) and the hit faces (N,) (-1 where none)."""
    origins = np.atleast_2d(origins).astype(float)
    directions = np.atleast_2d(directions).astype(float)
    directions = np.broadcast_to(directions, origins.shape) if len(directions) == 1 else directions
    origins = np.broadcast_to(origins, directions.shape)
    locations, index_ray, index_tri = mesh.ray.intersects_location(origins, directions, multiple_hits=False)
    points = np.full(origins.shape, np.nan)
    faces = np.full(len(origins), -1)
    if len(index_ray):
        points[index_ray] = locations
        faces[index_ray] = index_tri
    return points, faces


def block_frame(course, k):
    """Return the mid-block floor-datum point and the (lateral, up) unit vectors of block k."""
    block = course.params[k]
    s_mid = 0.5 * (block["s_start"] + block["s_end"])
    point, _ = course.centerline.sample(s_mid)
    j = int(np.argmin(np.abs(course.centerline.s - block["s_start"])))
    return point[0], course.centerline.lateral[j], course.centerline.up[j]


@pytest.fixture(scope="session")
def courses():
    """Return one course per class and band (seed 3), built once for the session."""
    out = {}
    for cls in ("triangle", "circle", "half_circle", "gap"):
        for band in ("low", "medium", "high"):
            out[cls, band] = make_course(cls, band=band, seed=3)
    return out


@pytest.fixture
def rays():
    """Return the ray-cast and block-frame helpers."""
    return cast, block_frame
