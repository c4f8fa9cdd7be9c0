"""Statistics of replicate heaps, shared by every study: one heap is one sample.

Replicate seeds are derived from the replicate index alone (``post.heap.case_seeds``), so two
configurations run with the same seeds start from the same packings: their results are paired
samples and are compared through per-seed differences. A claim of "no effect" is made only by
two one-sided tests (TOST) against a stated margin; otherwise the effect is "not resolved below"
the largest magnitude its 90 % interval still allows.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

__all__ = ["mean_ci95", "Equivalence", "tost_paired", "paired_ratio"]


def mean_ci95(values) -> tuple[float, float]:
    """Mean and half-width of its 95 % confidence interval (Student t; NaN for one value)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n < 2:
        return float(values.mean()), math.nan
    return float(values.mean()), float(stats.t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n))


@dataclass(frozen=True)
class Equivalence:
    """Paired equivalence test of ``b - a`` against ``(-margin, +margin)`` at level ``alpha``.

    ``ci_low``/``ci_high`` is the (1 - 2 alpha) interval of the mean difference (90 % for alpha =
    0.05): TOST rejects both one-sided nulls exactly when it lies inside the margins.
    ``verdict`` is ``equivalent`` (p_tost < alpha), ``different`` (the interval lies wholly
    outside the margins) or ``not resolved`` (the interval straddles a margin; ``resolved_below``
    is then the smallest margin the data would have passed).
    """

    n: int
    mean_a: float
    mean_b: float
    mean_difference: float
    sd_difference: float
    ci_low: float
    ci_high: float
    margin: float
    alpha: float
    p_lower: float
    p_upper: float
    p_tost: float
    verdict: str
    resolved_below: float

    def to_dict(self) -> dict:
        return asdict(self)


def tost_paired(a, b, margin: float, alpha: float = 0.05) -> Equivalence:
    """TOST on the paired differences ``b - a`` (arrays of equal length, one entry per seed).

    Raises ``ValueError`` on fewer than two pairs, unequal lengths, NaN, or a non-positive
    margin. Differences with zero spread (e.g. a count that is 0 in every heap) give a point
    interval: equivalent if the common difference lies inside the margins.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired samples need equal one-dimensional shapes, got {a.shape} and {b.shape}")
    if len(a) < 2:
        raise ValueError(f"a paired test needs at least 2 pairs, got {len(a)}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("paired samples contain NaN or inf")
    if not margin > 0:
        raise ValueError(f"the equivalence margin must be positive, got {margin}")
    d = b - a
    n, mean, sd = len(d), float(d.mean()), float(d.std(ddof=1))
    if sd == 0.0:
        inside = abs(mean) < margin
        p_lower = p_upper = 0.0 if inside else 1.0
        low = high = mean
    else:
        se = sd / math.sqrt(n)
        p_lower = float(stats.t.sf((mean + margin) / se, n - 1))   # H0: difference <= -margin
        p_upper = float(stats.t.cdf((mean - margin) / se, n - 1))  # H0: difference >= +margin
        half = float(stats.t.ppf(1.0 - alpha, n - 1) * se)
        low, high = mean - half, mean + half
    p_tost = max(p_lower, p_upper)
    if p_tost < alpha:
        verdict = "equivalent"
    elif low > margin or high < -margin:
        verdict = "different"
    else:
        verdict = "not resolved"
    return Equivalence(n=n, mean_a=float(a.mean()), mean_b=float(b.mean()), mean_difference=mean,
                       sd_difference=sd, ci_low=low, ci_high=high, margin=float(margin), alpha=float(alpha),
                       p_lower=p_lower, p_upper=p_upper, p_tost=p_tost, verdict=verdict,
                       resolved_below=max(abs(low), abs(high)))


def paired_ratio(a, b) -> tuple[float, float, float]:
    """Geometric mean of the per-pair ratios ``b / a`` and its 95 % interval (t on the logs)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or len(a) < 1 or (a <= 0).any() or (b <= 0).any():
        raise ValueError("ratios need equal-length positive samples")
    logs = np.log(b / a)
    mean, half = mean_ci95(logs)
    if math.isnan(half):
        return float(math.exp(mean)), math.nan, math.nan
    return float(math.exp(mean)), float(math.exp(mean - half)), float(math.exp(mean + half))
