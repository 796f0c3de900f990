"""plot_training joins the scalars of a resumed run's folders by iteration and draws several runs together."""

import os
import sys

import matplotlib.image as plt_image
import pytest
from torch.utils.tensorboard import SummaryWriter

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "squid", "scripts"))
from plot_training import _parse_curve, final_metrics, load_scalars, plot_curves  # noqa: E402


def _write(run_dir, steps, value):
    w = SummaryWriter(log_dir=str(run_dir))
    for s in steps:
        w.add_scalar("Train/mean_reward", value(s), s)
    w.close()


def test_resumed_folders_join_by_iteration_and_later_runs_win(tmp_path):
    first, second = tmp_path / "2026-01-01_00-00-00", tmp_path / "2026-01-01_01-00-00"
    _write(first, range(0, 6), lambda s: float(s))
    _write(second, range(5, 10), lambda s: 100.0 + s)  # resumed at 5: its value of 5 replaces the first's
    series = load_scalars([str(first), str(second)])["Train/mean_reward"]
    assert [s for s, _ in series] == list(range(10))
    assert dict(series)[4] == 4.0 and dict(series)[5] == 105.0 and dict(series)[9] == 109.0


def test_curves_of_several_runs_make_one_png(tmp_path):
    for name, slope in (("a", 1.0), ("b", -1.0)):  # crossing lines: neither hides the other
        _write(tmp_path / name / "run", range(3), lambda s, k=slope: k * s)
    out = plot_curves({"a": [str(tmp_path / "a" / "run")], "b": [str(tmp_path / "b" / "run")]},
                      str(tmp_path / "fig.png"), ["Train/mean_reward", "Episode/not_logged"])
    image = plt_image.imread(out)[..., :3]
    assert image.shape[:2] == (330, 462), "one panel (4.2 x 3.0 in at 110 dpi): a tag no run logged gets none"
    for colour in ((0x1F, 0x77, 0xB4), (0xFF, 0x7F, 0x0E)):  # matplotlib's first two line colours: both curves
        assert (abs(image * 255 - colour).max(axis=-1) < 30).sum() > 20, f"no line drawn in colour {colour}"
    label, dirs = _parse_curve(f"a={tmp_path}/a/*")
    assert label == "a" and dirs == [str(tmp_path / "a" / "run")]
    with pytest.raises(Exception, match="LABEL=GLOB"):
        _parse_curve(f"c={tmp_path}/nothing/*")
    with pytest.raises(ValueError, match="available"):
        plot_curves({"a": [str(tmp_path / "a" / "run")]}, str(tmp_path / "x.png"), ["Nope/tag"])


def test_final_metrics_name_the_last_iteration_and_values(tmp_path):
    _write(tmp_path / "r1", range(4), lambda s: float(s))
    _write(tmp_path / "r2", range(3, 8), lambda s: 10.0 * s)
    w = SummaryWriter(log_dir=str(tmp_path / "r2"))
    w.add_scalar("Train/mean_reward/time", 1.0, 400)  # rsl-rl's wall-time series step in seconds
    w.close()
    m = final_metrics([str(tmp_path / "r1"), str(tmp_path / "r2")])
    assert m["iteration"] == 7 and m["runs"] == ["r1", "r2"] and m["last"]["Train/mean_reward"] == 70.0


def test_monitor_panels_draw_student_and_teacher_per_class(tmp_path):
    from plot_training import plot_monitors

    run = tmp_path / "student"
    w = SummaryWriter(log_dir=str(run))
    for it in range(5):
        for name in ("circle", "gap"):
            w.add_scalar(f"DAgger/{name}/student_success", 0.1 * it, it)
            w.add_scalar(f"DAgger/{name}/teacher_success", 0.9, it)
    w.close()
    image = plt_image.imread(plot_monitors([str(run)], str(tmp_path / "m.png")))[..., :3]
    assert image.shape[:2] == (319, 748), "one panel per class (3.4 x 2.9 in at 110 dpi)"
    for colour in ((0x1F, 0x77, 0xB4), (0xFF, 0x7F, 0x0E)):  # teacher, student
        assert (abs(image * 255 - colour).max(axis=-1) < 30).sum() > 20, f"no line drawn in colour {colour}"
    _write(tmp_path / "ppo", range(3), float)
    with pytest.raises(ValueError, match="monitor_fraction"):
        plot_monitors([str(tmp_path / "ppo")], str(tmp_path / "x.png"))
