"""USD export of a course or a grid (usd-core): inner meshes, optional convex pieces, metadata.

    python -m squid.tunnels.export --tunnel circle --band high --seed 3 --out course.usda

The stage is z up, 1 unit = 1 m. Meshes keep the generator's winding (counter-clockwise seen from
inside the pathway, USD's rightHanded front face), so their front faces look into the tunnel.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from .classes.triangle import TRIANGLE_EDGE_PER_L
from .course import Course, CourseOptions, make_course
from .grid import TunnelGrid, make_grid
from .pieces import ConvexPiece
from .registry import TUNNEL_CLASSES


def _define_mesh(stage, path: str, vertices: np.ndarray, faces: np.ndarray):
    from pxr import Gf, UsdGeom, Vt

    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(vertices, dtype=np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, dtype=np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(np.asarray(faces, dtype=np.int32).ravel()))
    mesh.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)  # flat triangles, as the simulator sees them
    lo, hi = np.min(vertices, axis=0), np.max(vertices, axis=0)
    mesh.CreateExtentAttr([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))])
    return mesh


def _define_piece(stage, path: str, piece: ConvexPiece):
    from pxr import Gf, UsdGeom

    if piece.is_box:
        cube = UsdGeom.Cube.Define(stage, path)
        cube.CreateSizeAttr(2.0)  # unit half extent, scaled per axis below
        x, y, z, w = map(float, piece.quat_xyzw)
        cube.AddTranslateOp().Set(Gf.Vec3d(*map(float, piece.center)))
        cube.AddOrientOp().Set(Gf.Quatf(w, x, y, z))
        cube.AddScaleOp().Set(Gf.Vec3f(*map(float, piece.half_extents)))
        return cube
    hull = piece.to_trimesh()
    return _define_mesh(stage, path, hull.vertices, hull.faces)


def _add_course(stage, root: str, course: Course, offset: np.ndarray, with_pieces: bool) -> None:
    from pxr import UsdGeom

    UsdGeom.Xform.Define(stage, root)
    mesh = _define_mesh(stage, f"{root}/inner_surface", course.mesh.vertices + offset, course.mesh.faces)
    mesh.GetPrim().SetCustomDataByKey("squid:metadata", course.to_json())
    if course.apron is not None:  # the floor past the exit (CourseOptions.exit_apron)
        _define_mesh(stage, f"{root}/exit_apron", course.apron.vertices + offset, course.apron.faces)
    if with_pieces:
        UsdGeom.Scope.Define(stage, f"{root}/pieces")
        for k, piece in enumerate(course.pieces):
            _define_piece(stage, f"{root}/pieces/piece_{k:05d}", piece.translated(offset))


USD_SUFFIXES = (".usd", ".usda", ".usdc")


def export_usd(target: Course | TunnelGrid, path: str, with_pieces: bool = False) -> str:
    """Write a course or grid to a USD file (.usda/.usd), z up, metres; return the path."""
    from pxr import Usd, UsdGeom

    if not isinstance(target, (Course, TunnelGrid)):
        raise ValueError(f"target={type(target).__name__} is not a Course or TunnelGrid")
    path = os.fspath(path)
    if os.path.splitext(path)[1].lower() not in USD_SUFFIXES:
        raise ValueError(f"USD path {path!r} must end in one of {', '.join(USD_SUFFIXES)}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise ValueError(f"cannot write {path!r}: folder {folder!r} is missing or not writable")
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    if isinstance(target, Course):
        _add_course(stage, "/World/course", target, np.zeros(3), with_pieces)
        meta = target.metadata()
    else:
        for i, j, course, origin in target.placed():
            _add_course(stage, f"/World/course_r{i}_c{j}", course, origin - course.entry, with_pieces)
        meta = {"grid": {"rows": target.num_rows, "cols": target.num_cols, "origins": target.origins.tolist(),
                         "class_index": target.class_index.tolist(), "bands": target.bands}}
    stage.GetRootLayer().customLayerData = {"squid": json.dumps(meta)}
    # Written only once everything is built, so a failure leaves no half file behind.
    stage.GetRootLayer().Export(os.fspath(path))
    return os.fspath(path)


def usd_triangle_count(path: str) -> int:
    """Return the number of triangles in the inner-surface meshes of a USD file."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(os.fspath(path))
    count = 0
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh) and prim.GetName() == "inner_surface":
            counts = np.asarray(UsdGeom.Mesh(prim).GetFaceVertexCountsAttr().Get())
            count += int(np.sum(counts - 2))
    return count


def main(argv=None) -> None:
    """Generate a course (or grid) from the command line and write it as USD."""
    parser = argparse.ArgumentParser(description="Export a procedural tunnel course or grid to USD.")
    parser.add_argument("--tunnel", required=True, choices=TUNNEL_CLASSES + ("mixed",))
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--band", choices=("low", "medium", "high"))
    group.add_argument("--difficulty", type=float)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--num_blocks", type=int, default=6)
    parser.add_argument("--grid", type=int, nargs=2, metavar=("ROWS", "COLS"), help="export a grid instead")
    parser.add_argument("--pieces", action="store_true", help="also write the convex wall pieces")
    parser.add_argument("--triangle-edge-per-l", type=float, default=TRIANGLE_EDGE_PER_L,
                        help="triangle edge per unit of Table II's l (default sqrt(3); 1.0: l is the edge)")
    parser.add_argument("--out", required=True, help="output .usda/.usd path")
    args = parser.parse_args(argv)
    options = CourseOptions(triangle_edge_per_l=args.triangle_edge_per_l)
    if args.grid:
        classes = TUNNEL_CLASSES if args.tunnel == "mixed" else args.tunnel
        bands = (args.band,) * args.grid[0] if args.band else None
        target = make_grid(classes, num_rows=args.grid[0], num_cols=args.grid[1], num_blocks=args.num_blocks,
                           seed=args.seed, bands=bands, options=options)
    else:
        if args.tunnel == "mixed":
            parser.error("--tunnel mixed needs --grid ROWS COLS")
        target = make_course(args.tunnel, difficulty=args.difficulty, band=args.band, seed=args.seed,
                             num_blocks=args.num_blocks, options=options)
    export_usd(target, args.out, with_pieces=args.pieces)
    print(f"wrote {args.out}: {usd_triangle_count(args.out)} triangles")


if __name__ == "__main__":
    main()
