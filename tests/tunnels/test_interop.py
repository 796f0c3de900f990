"""USD round trip (pxr reads back the same triangles) and CoACD import of a small mesh."""

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from squid.tunnels import make_course, make_grid
from squid.tunnels import export, importer


def test_usd_round_trip_course(tmp_path):
    from pxr import Usd, UsdGeom

    course = make_course("circle", band="high", seed=3, num_blocks=3)
    path = tmp_path / "course.usda"
    export.export_usd(course, path, with_pieces=True)
    stage = Usd.Stage.Open(str(path))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/course/inner_surface"))
    points = np.asarray(mesh.GetPointsAttr().Get())
    indices = np.asarray(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
    assert len(indices) == len(course.mesh.faces)
    np.testing.assert_allclose(points, course.mesh.vertices, atol=1e-6)  # float32 in USD
    np.testing.assert_array_equal(indices, course.mesh.faces)
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    prims = [p for p in stage.Traverse() if p.GetParent().GetName() == "pieces"]
    assert len(prims) == len(course.pieces)
    # A box comes back as a size-2 cube whose transform puts its corners on the panel's corners.
    signs = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    checked = 0
    for prim, piece in zip(prims, course.pieces):
        if piece.is_box:
            assert prim.IsA(UsdGeom.Cube)
            matrix = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default()))
            corners = (signs @ matrix)[:, :3]  # USD matrices act on row vectors
            d = np.linalg.norm(corners[:, None] - piece.vertices[None], axis=-1)
            assert d.min(axis=1).max() < 1e-5
            checked += 1
    assert checked > 0


def test_usd_round_trip_grid_and_cli(tmp_path, capsys):
    grid = make_grid(("triangle", "gap"), num_rows=2, num_cols=2, num_blocks=2)
    path = tmp_path / "grid.usda"
    export.export_usd(grid, path)
    assert export.usd_triangle_count(path) == sum(len(c.mesh.faces) for _, _, c, _ in grid.placed())
    from pxr import Usd
    stage = Usd.Stage.Open(str(path))
    aprons = [p for p in stage.Traverse() if p.GetName() == "exit_apron"]
    assert len(aprons) == 4  # one floor apron per course
    out = tmp_path / "cli.usda"
    export.main(["--tunnel", "circle", "--band", "high", "--seed", "3", "--num_blocks", "2", "--out", str(out)])
    assert f"{len(make_course('circle', band='high', seed=3, num_blocks=2).mesh.faces)} triangles" in capsys.readouterr().out


@pytest.mark.parametrize("edge_per_l", [None, 1.0])
def test_usd_triangle_metadata_records_l_and_edge(tmp_path, edge_per_l):
    import json

    from pxr import Usd, UsdGeom

    out = tmp_path / "triangle.usda"
    args = ["--tunnel", "triangle", "--band", "medium", "--seed", "2", "--num_blocks", "2", "--out", str(out)]
    export.main(args + ([] if edge_per_l is None else ["--triangle-edge-per-l", str(edge_per_l)]))
    stage = Usd.Stage.Open(str(out))
    prim = UsdGeom.Mesh(stage.GetPrimAtPath("/World/course/inner_surface")).GetPrim()
    blocks = json.loads(prim.GetCustomDataByKey("squid:metadata"))["blocks"]
    ratio = np.sqrt(3) if edge_per_l is None else edge_per_l
    for block in blocks:
        assert 0.35 <= block["l"] <= 0.42
        assert block["edge"] == pytest.approx(ratio * block["l"])
    # The mesh is at least as wide as the narrowest triangle is tall in any direction: edge sqrt(3) / 2.
    width = np.ptp(np.asarray(UsdGeom.Mesh(prim).GetPointsAttr().Get())[:, 1])
    assert width >= min(b["edge"] for b in blocks) / np.sqrt(3) * 1.5 - 1e-6


def test_coacd_import_keeps_the_pathway_hollow(tmp_path):
    # A thick-walled tube 1 m long along z: the pathway is the bore of radius 0.2 m.
    tube = trimesh.creation.annulus(r_min=0.2, r_max=0.3, height=1.0, sections=24)
    path = tmp_path / "tube.obj"
    tube.export(path)
    tunnel = importer.import_tunnel(path, threshold=0.1)
    assert len(tunnel.pieces) >= 3
    for p in tunnel.pieces:
        assert trimesh.convex.convex_hull(p.vertices).is_convex

    def inside(points):
        hit = np.zeros(len(points), bool)
        for p in tunnel.pieces:
            eq = ConvexHull(p.vertices).equations
            hit |= np.all(points @ eq[:, :3].T + eq[:, 3] <= 1e-6, axis=1)
        return hit

    axis = np.stack([np.zeros(5), np.zeros(5), np.linspace(-0.4, 0.4, 5)], 1)
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    wall = np.stack([0.25 * np.cos(angles), 0.25 * np.sin(angles), np.zeros(12)], 1)
    assert not inside(axis).any()
    assert inside(wall).mean() > 0.9
    out = tmp_path / "tube.usda"
    importer.main([str(path), "--out", str(out), "--threshold", "0.1"])
    assert export.usd_triangle_count(out) == len(tunnel.mesh.faces)


def test_bad_user_meshes_raise_and_write_nothing(tmp_path, monkeypatch):
    out = tmp_path / "never.usda"
    (tmp_path / "notes.txt").write_text("not a mesh")
    (tmp_path / "empty.obj").write_text("# nothing here\n")
    (tmp_path / "points.ply").write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                         "property float y\nproperty float z\nend_header\n0 0 0\n")
    for name, pattern in (("notes.txt", "not a mesh file"), ("missing.stl", "does not exist"),
                          ("empty.obj", "no triangles|could not be read"),
                          ("points.ply", "no triangles|could not be read")):
        with pytest.raises(ValueError, match=pattern):
            importer.main([str(tmp_path / name), "--out", str(out)])
        assert not out.exists()
    flat = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], faces=[[0, 1, 2], [1, 3, 2]])
    with pytest.raises(ValueError, match="flat"):
        importer.decompose(flat)
    tube = tmp_path / "tube.stl"
    trimesh.creation.annulus(r_min=0.2, r_max=0.3, height=1.0, sections=12).export(tube)
    import coacd

    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **k: [])  # a decomposition that yields nothing
    with pytest.raises(ValueError, match="into nothing"):
        importer.main([str(tube), "--out", str(out)])
    assert not out.exists()
    with pytest.raises(ValueError, match=r"threshold=5.*\[0\.01, 1\.0\]"):
        importer.decompose(trimesh.creation.box(), threshold=5)


def test_usd_export_refuses_a_bad_suffix_or_folder_and_writes_nothing(tmp_path):
    course = make_course("circle", difficulty=0.5, seed=0)
    with pytest.raises(ValueError, match=r"must end in one of \.usd, \.usda, \.usdc"):
        export.export_usd(course, str(tmp_path / "course.obj"))
    with pytest.raises(ValueError, match="missing or not writable"):
        export.export_usd(course, str(tmp_path / "no_such_folder" / "course.usda"))
    assert list(tmp_path.iterdir()) == []
