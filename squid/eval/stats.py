"""95 % intervals: Wilson score intervals for rates, seeded percentile bootstrap for means."""

from __future__ import annotations

import math

import numpy as np

Z95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Return the Wilson score interval (lo, hi) of a rate ``successes / n``; (nan, nan) when n = 0."""
    if n <= 0:
        return math.nan, math.nan
    if not 0 <= successes <= n:
        raise ValueError(f"successes={successes} outside [0, n={n}]")
    p, z2 = successes / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    # at 0 / n and n / n the bound is the rate itself, exactly: rounding left 10 / 10's upper bound 1e-16 below
    # 1, a negative error bar that matplotlib refuses (a scenario figure failed on it)
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def bootstrap_mean(values, seed: int = 0, resamples: int = 2000, level: float = 0.95) -> tuple[float, float, float]:
    """Return (mean, lo, hi): the mean of the finite values and its percentile-bootstrap interval (seeded).

    NaN values (e.g. completion times of failed trials) are left out; no values give NaNs; one value gives a
    zero-width interval.
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(x.mean())
    if x.size == 1:
        return mean, mean, mean
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(int(resamples), x.size))].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return mean, float(lo), float(hi)


def bootstrap_ratio(num, den, seed: int = 0, resamples: int = 2000, level: float = 0.95) -> tuple[float, float, float]:
    """Return (sum num / sum den, lo, hi): a pooled ratio over trials and its percentile-bootstrap interval.

    Used for per-metre figures (collisions/m, energy/m): pooling weights each trial by its distance, so a trial
    that barely left its spawn does not dominate the cell through a tiny denominator.
    """
    a, b = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    if a.size == 0 or b.sum() <= 0:
        return math.nan, math.nan, math.nan
    ratio = float(a.sum() / b.sum())
    if a.size == 1:
        return ratio, ratio, ratio
    idx = np.random.default_rng(seed).integers(0, a.size, size=(int(resamples), a.size))
    ratios = a[idx].sum(axis=1) / np.maximum(b[idx].sum(axis=1), 1e-12)
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(ratios, [alpha, 1.0 - alpha])
    return ratio, float(lo), float(hi)
