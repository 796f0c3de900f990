"""Wilson and bootstrap intervals on known counts and values."""

import math

import numpy as np
import pytest

from squid.eval.stats import bootstrap_mean, bootstrap_ratio, wilson


def test_wilson_matches_a_hand_computation():
    # 35 successes of 50, z = 1.96: p = 0.7, z^2 = 3.8416
    # centre = (0.7 + 3.8416 / 100) / (1 + 3.8416 / 50) = 0.738416 / 1.076832 = 0.685730
    # half = 1.96 / 1.076832 * sqrt(0.21 / 50 + 3.8416 / 10000) = 1.820154 * 0.067706 = 0.123236
    lo, hi = wilson(35, 50, z=1.96)
    assert lo == pytest.approx(0.685730 - 0.123236, abs=1e-5)  # 0.5625
    assert hi == pytest.approx(0.685730 + 0.123236, abs=1e-5)  # 0.8090


def test_wilson_edges():
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)  # the textbook 0/10 upper bound
    lo, hi = wilson(10, 10)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(1 - 0.2775, abs=1e-4)
    for n in (7, 10, 30, 150, 600):  # exact, not within rounding: error bars of p - lo and hi - p stay >= 0
        assert wilson(n, n)[1] == 1.0 and wilson(0, n)[0] == 0.0, n
    assert all(math.isnan(v) for v in wilson(0, 0))
    with pytest.raises(ValueError):
        wilson(3, 2)


def test_bootstrap_mean_is_seeded_and_covers_the_mean():
    x = np.random.default_rng(1).normal(2.0, 1.0, size=50)
    a, b = bootstrap_mean(x, seed=3), bootstrap_mean(x, seed=3)
    assert a == b
    mean, lo, hi = a
    assert mean == pytest.approx(x.mean())
    assert lo < mean < hi
    se = x.std(ddof=1) / np.sqrt(50)
    assert hi - lo == pytest.approx(2 * 1.96 * se, rel=0.2)  # close to the normal interval


def test_bootstrap_ignores_nans_and_handles_small_samples():
    assert bootstrap_mean([np.nan, 2.0, np.nan]) == (2.0, 2.0, 2.0)
    assert all(math.isnan(v) for v in bootstrap_mean([np.nan]))
    assert bootstrap_mean([1.0, 1.0, 1.0])[1:] == (1.0, 1.0)


def test_bootstrap_ratio_pools_over_trials():
    ratio, lo, hi = bootstrap_ratio([10.0, 0.0, 2.0], [5.0, 0.1, 1.0], seed=0)
    assert ratio == pytest.approx(12.0 / 6.1)
    assert lo <= ratio <= hi
