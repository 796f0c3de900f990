"""Passability against closed-form largest boxes, and the report entry point."""

import math

import pytest

import numpy as np

from squid.tunnels import CircleProfile, GapProfile, HalfCircleProfile, TriangleProfile
from squid.tunnels import report
from squid.tunnels.passability import passability

W, H, M = 0.31, 0.22, 0.01
RW, RH = W + 2 * M, H + M


@pytest.mark.parametrize("r", [0.12, 0.18, 0.24])
def test_circle_largest_box(r):
    fit = passability(CircleProfile(radius=r), W, H, M)
    expected = 2 * math.sqrt(max(r * r - (RW / 2) ** 2, 0.0))  # chord height at half-width RW / 2
    assert fit.max_height_at_width == pytest.approx(expected, abs=0.005)
    assert fit.passable == (expected >= RH)


@pytest.mark.parametrize("edge", [0.30, 0.48, 0.70])
def test_triangle_largest_box(edge):
    fit = passability(TriangleProfile(edge=edge), W, H, M)
    expected = max(edge - RW, 0.0) * math.sqrt(3) / 2  # a box standing on the flat floor
    assert fit.max_height_at_width == pytest.approx(expected, abs=0.005)
    assert fit.passable == (expected >= RH)


@pytest.mark.parametrize("z_normal", [1, -1])
def test_half_circle_largest_box_is_flip_symmetric(z_normal):
    r = 0.30
    fit = passability(HalfCircleProfile(radius=r, z_normal=z_normal), W, H, M)
    assert fit.max_height_at_width == pytest.approx(math.sqrt(r * r - (RW / 2) ** 2), abs=0.005)


def test_gap_box_stands_on_the_shelves_not_in_the_trench():
    fit = passability(GapProfile(gap_width=0.40, shelf_angle_deg=10.0), W, H, M)
    assert fit.passable and fit.box_center[1] - RH / 2 >= -1e-9
    assert fit.max_height_at_width == pytest.approx(0.45, abs=0.005)


def test_bad_envelope():
    with pytest.raises(ValueError, match="width=-0.1"):
        passability(CircleProfile(radius=0.2), width=-0.1)


def test_report_cli_prints_every_class_and_band(tmp_path, capsys):
    out = tmp_path / "fig.png"
    report.main(["--out", str(out)])
    text = capsys.readouterr().out
    assert out.stat().st_size > 10_000
    for cls in ("triangle", "circle", "half_circle", "gap"):
        for band in ("low", "medium", "high"):
            assert any(line.startswith(cls) and band in line for line in text.splitlines())
    rows = {(r["class"], r["band"]): r["passable"] for r in report.report_rows()}
    assert rows["circle", "low"] == "yes" and rows["circle", "high"] == "no"


ROTATIONS = np.arange(0.0, 120.0, 7.5)  # the triangle repeats every 120 deg


def _triangle_fits(l, rotation_deg, edge_per_l=math.sqrt(3)):
    return passability(TriangleProfile(l=l, rotation_deg=rotation_deg, edge_per_l=edge_per_l), W, H, M).passable


@pytest.mark.parametrize("l", [0.42, 0.45, 0.48])
def test_triangle_low_band_passes_at_every_rotation(l):
    assert TriangleProfile(l=l).edge == pytest.approx(math.sqrt(3) * l)
    assert all(_triangle_fits(l, th) for th in ROTATIONS)


@pytest.mark.parametrize("l", [0.36, 0.385, 0.42])
def test_triangle_medium_band_passes(l):
    # From l = 0.36 m (edge 0.624 m) up, at every rotation; at the band's hard end l = 0.35 m
    # (edge 0.606 m) only with an edge or a vertex straight down (0 or 60 deg): 4 mm of clearance.
    assert all(_triangle_fits(l, th) for th in ROTATIONS)
    assert _triangle_fits(0.35, 0.0) and _triangle_fits(0.35, 60.0) and not _triangle_fits(0.35, 15.0)


def test_triangle_high_band_is_borderline_and_literal_reading_blocks_all():
    assert _triangle_fits(0.35, 0.0) and not any(_triangle_fits(0.30, th) for th in ROTATIONS)
    # Table II's l read literally as the edge: no triangle of any band admits the envelope.
    assert not any(_triangle_fits(l, th, edge_per_l=1.0) for l in (0.30, 0.42, 0.48) for th in ROTATIONS)
    rows = {r["band"]: r for r in report.report_rows(edge_per_l=1.0) if r["class"] == "triangle"}
    assert [rows[b]["passable"] for b in ("low", "medium", "high")] == ["no", "no", "no"]


def test_report_triangle_rows_follow_sqrt3_l():
    rows = {r["band"]: r for r in report.report_rows() if r["class"] == "triangle"}
    assert [rows[b]["passable"] for b in ("low", "medium", "high")] == ["yes", "partly", "partly"]
    assert rows["low"]["edge_min"] == pytest.approx(0.42 * math.sqrt(3))
    assert rows["high"]["edge_max"] == pytest.approx(0.35 * math.sqrt(3))
