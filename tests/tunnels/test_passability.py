"""Passability against closed-form largest boxes, and the report entry point."""

import math

import pytest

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
