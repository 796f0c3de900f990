"""Terrain grid layout, merged outputs, and the package's import rules."""

import ast
import pathlib

import numpy as np
import pytest

from squid.tunnels import DIFFICULTY_MAX, TUNNEL_CLASSES, CourseOptions, make_course, make_grid

ROWS, COLS, BLOCKS = 3, 4, 2


@pytest.fixture(scope="module")
def grid():
    return make_grid(TUNNEL_CLASSES, num_rows=ROWS, num_cols=COLS, num_blocks=BLOCKS, seed=5)


def test_grid_shapes_classes_and_difficulty(grid):
    assert grid.origins.shape == (ROWS, COLS, 3)
    np.testing.assert_array_equal(grid.class_index[0], [0, 1, 2, 3])  # columns cycle over the classes
    np.testing.assert_array_equal(grid.difficulty_level[:, 0], np.arange(ROWS))
    for j, cls in enumerate(TUNNEL_CLASSES):
        np.testing.assert_allclose(grid.difficulty[:, j], np.linspace(0, DIFFICULTY_MAX[cls], ROWS))
        assert all(grid.courses[i][j].tunnel_class == cls for i in range(ROWS))


def test_origins_are_entries_on_the_floor(grid):
    for _, _, course, origin in grid.placed():
        assert origin[2] == 0.0 and course.entry[2] == 0.0
    first = grid.pieces[: len(grid.courses[0][0].pieces)]
    np.testing.assert_allclose(first[0].vertices - grid.courses[0][0].pieces[0].vertices, np.broadcast_to(
        grid.origins[0, 0] - grid.courses[0][0].entry, first[0].vertices.shape))


def test_merged_mesh_and_pieces_and_no_overlap(grid):
    # the sensing mesh: each inner surface and its exit apron (two triangles)
    assert len(grid.mesh.faces) == sum(len(c.mesh.faces) + 2 for _, _, c, _ in grid.placed())
    assert len(grid.pieces) == sum(len(c.pieces) for _, _, c, _ in grid.placed())
    boxes = []
    for _, _, course, origin in grid.placed():  # walls and aprons: no apron reaches under another course
        v = np.concatenate([p.vertices for p in course.pieces] + [course.apron.vertices]) - course.entry + origin
        boxes.append((v.min(0), v.max(0)))
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            (lo1, hi1), (lo2, hi2) = boxes[a], boxes[b]
            assert np.any(hi1[:2] < lo2[:2]) or np.any(hi2[:2] < lo1[:2]), "two courses overlap"


def test_band_rows_and_bad_input():
    grid = make_grid("gap", num_cols=2, num_blocks=1, bands=("low", "high"))
    assert grid.origins.shape == (2, 2, 3) and grid.bands == ("low", "high")
    assert all(c.band == "high" for c in grid.courses[1])
    with pytest.raises(ValueError, match="'hexagon'"):
        make_grid("hexagon")
    with pytest.raises(ValueError, match=r"num_rows=0.*\[1, 1000\]"):
        make_grid("circle", num_rows=0)
    with pytest.raises(ValueError, match="'extreme'"):
        make_grid("circle", bands=("extreme",))


def test_tunnels_never_import_the_simulator():
    root = pathlib.Path(__file__).resolve().parents[2] / "squid" / "tunnels"
    for path in root.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                for name in names:
                    top = name.split(".")[0]
                    assert top not in ("torch", "warp", "newton"), f"{path.name} imports {name}"
                    if top in ("pxr", "coacd"):  # heavy optional interop: only inside functions
                        assert node.col_offset > 0, f"{path.name} imports {name} at module level"


@pytest.mark.parametrize("spacing", [-5.0, float("nan"), float("inf")])
def test_grid_refuses_a_negative_or_nonfinite_spacing(spacing):
    with pytest.raises(ValueError, match="spacing="):
        make_grid(("circle",), num_rows=1, num_cols=2, spacing=spacing)


def test_block_floor_by_class_sets_one_class_floor_only():
    base = CourseOptions(block_floor=0.5)
    grid = make_grid(("triangle", "circle"), num_rows=3, num_cols=2, num_blocks=3, seed=0, options=base,
                     block_floor_by_class={"triangle": 0.85})
    plain = make_grid(("triangle", "circle"), num_rows=3, num_cols=2, num_blocks=3, seed=0, options=base)
    for i in range(3):
        d = grid.difficulty[i, 0]
        seed = int(np.random.SeedSequence([0, i, 0]).generate_state(1)[0])
        own = make_course("triangle", difficulty=d, seed=seed, num_blocks=3, options=CourseOptions(block_floor=0.85))
        assert grid.courses[i][0].params == own.params  # the triangle column on its own floor
        assert grid.courses[i][1].params == plain.courses[i][1].params  # the circle column untouched
    assert grid.courses[2][0].params != plain.courses[2][0].params
    with pytest.raises(ValueError, match=r"block_floor_by_class\['triangle'\]: CourseOptions.block_floor=0.95"):
        make_grid(("triangle",), num_rows=2, num_cols=1, block_floor_by_class={"triangle": 0.95})
    with pytest.raises(ValueError, match="squircle"):
        make_grid(("triangle",), num_rows=2, num_cols=1, block_floor_by_class={"squircle": 0.5})


def test_max_difficulty_caps_the_top_row_of_a_class_only():
    grid = make_grid(("circle", "gap"), num_rows=3, num_cols=2, num_blocks=2, seed=0, max_difficulty={"circle": 1.4})
    np.testing.assert_allclose(grid.difficulty[:, 0], [0.0, 0.7, 1.4])  # circle column
    np.testing.assert_allclose(grid.difficulty[:, 1], [0.0, DIFFICULTY_MAX["gap"] / 2, DIFFICULTY_MAX["gap"]])
    radii = [b["radius"] for b in grid.courses[2][0].params]
    assert min(radii) >= 0.24 - 0.05 * 1.4 - 1e-9  # no block harder than the cap
    with pytest.raises(ValueError, match=r"max_difficulty\['circle'\]=3.0"):
        make_grid(("circle",), num_rows=2, num_cols=1, max_difficulty={"circle": 3.0})


def test_max_difficulty_raises_the_gap_past_table_ii_up_to_0_5_m():
    grid = make_grid(("gap",), num_rows=3, num_cols=1, num_blocks=3, seed=0, max_difficulty={"gap": 2.0})
    np.testing.assert_allclose(grid.difficulty[:, 0], [0.0, 1.0, 2.0])
    assert max(b["gap_width"] for b in grid.courses[2][0].params) <= 0.50 + 1e-9
    with pytest.raises(ValueError, match=r"max_difficulty\['gap'\]=2.1 is outside \(0, 2.0\]"):
        make_grid(("gap",), num_rows=2, num_cols=1, max_difficulty={"gap": 2.1})
