"""Import a user's tunnel mesh (OBJ/STL/PLY) and decompose it into convex pieces with CoACD.

    python -m squid.tunnels.importer scan.obj --out scan.usda [--threshold 0.05]

Give the tunnel as the solid wall (ideally watertight), in metres, z up. CoACD splits it into
near-convex parts, so a simulator that convexifies shapes still sees the hollow pathway. Nothing
is written unless the whole import succeeds.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass

import numpy as np
import trimesh

from .pieces import ConvexPiece

MESH_SUFFIXES = (".obj", ".stl", ".ply")


@dataclass
class ImportedTunnel:
    """A user tunnel: its surface mesh (m) and convex pieces (m)."""

    mesh: trimesh.Trimesh
    pieces: list[ConvexPiece]


def load_tunnel_mesh(path: str) -> trimesh.Trimesh:
    """Load a triangle mesh from an OBJ/STL/PLY file, or raise ValueError saying what is wrong."""
    path = os.fspath(path)
    if not path.lower().endswith(MESH_SUFFIXES):
        raise ValueError(f"path={path!r} is not a mesh file; allowed suffixes: {', '.join(MESH_SUFFIXES)}")
    if not os.path.isfile(path):
        raise ValueError(f"path={path!r} does not exist")
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as err:  # trimesh raises many types for malformed files
        raise ValueError(f"path={path!r} could not be read as a mesh: {err}") from err
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or len(mesh.vertices) < 4:
        raise ValueError(f"path={path!r} holds no triangles (an empty mesh or a point cloud)")
    if not np.all(np.isfinite(mesh.vertices)):
        raise ValueError(f"path={path!r} has non-finite vertex coordinates")
    return mesh


def decompose(mesh: trimesh.Trimesh, threshold: float = 0.05, max_convex_hull: int = -1, seed: int = 0) -> list[ConvexPiece]:
    """Split a mesh into convex pieces with CoACD (``threshold``: concavity tolerance, 0.01..1)."""
    import coacd

    if not 0.01 <= threshold <= 1.0:
        raise ValueError(f"threshold={threshold!r} is outside the allowed range [0.01, 1.0]")
    extents = np.ptp(np.asarray(mesh.vertices), axis=0)
    if extents.min() < 1e-6:
        raise ValueError(f"the mesh is flat (extents {extents.round(6).tolist()} m): a tunnel wall needs volume")
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
                            threshold=threshold, max_convex_hull=max_convex_hull, seed=seed)
    pieces = [ConvexPiece(np.asarray(v, dtype=float)) for v, f in parts if _has_volume(np.asarray(v, dtype=float))]
    if not pieces:
        raise ValueError("CoACD decomposed the mesh into nothing: is it a closed solid with volume?")
    return pieces


def _has_volume(vertices: np.ndarray) -> bool:
    # CoACD returns flat slivers for surfaces without volume; a simulator cannot collide with them.
    if len(vertices) < 4:
        return False
    centered = vertices - vertices.mean(axis=0)
    return bool(np.linalg.svd(centered, compute_uv=False)[-1] > 1e-6)


def import_tunnel(path: str, threshold: float = 0.05, max_convex_hull: int = -1, seed: int = 0) -> ImportedTunnel:
    """Load a user tunnel mesh and decompose it into convex pieces."""
    mesh = load_tunnel_mesh(path)
    return ImportedTunnel(mesh=mesh, pieces=decompose(mesh, threshold, max_convex_hull, seed))


def export_imported_usd(tunnel: ImportedTunnel, path: str) -> str:
    """Write an imported tunnel's mesh and convex pieces to USD (z up, metres)."""
    from pxr import Usd, UsdGeom

    from .export import _define_mesh, _define_piece

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    UsdGeom.Xform.Define(stage, "/World/course")
    _define_mesh(stage, "/World/course/inner_surface", tunnel.mesh.vertices, tunnel.mesh.faces)
    UsdGeom.Scope.Define(stage, "/World/course/pieces")
    for k, piece in enumerate(tunnel.pieces):
        _define_piece(stage, f"/World/course/pieces/piece_{k:05d}", piece)
    stage.GetRootLayer().Export(os.fspath(path))
    return os.fspath(path)


def main(argv=None) -> None:
    """Decompose a user tunnel mesh from the command line and write mesh and pieces as USD."""
    parser = argparse.ArgumentParser(description="Import a tunnel mesh and split it into convex pieces.")
    parser.add_argument("mesh", help="OBJ, STL or PLY file, metres, z up")
    parser.add_argument("--out", required=True, help="output .usda/.usd path")
    parser.add_argument("--threshold", type=float, default=0.05, help="CoACD concavity threshold")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    tunnel = import_tunnel(args.mesh, threshold=args.threshold, seed=args.seed)
    export_imported_usd(tunnel, args.out)
    print(f"wrote {args.out}: {len(tunnel.pieces)} convex pieces from {len(tunnel.mesh.faces)} triangles")


if __name__ == "__main__":
    main()
