"""Inverse prediction: the input at which a noisy simulated output meets a measured value.

Used by the rolling-friction calibration (:mod:`post.repose_study`): heaps at a
few rolling frictions ``x`` (each with the same seeds, so a seed is a block
shared by every ``x``), their angles ``y``, and the measured angle ``target``
with its standard uncertainty.  Near the solution the angle is taken as linear
in ``x``; the seed blocks remove the packing's common offset from the noise.

The interval is Fieller's: the set of ``x`` at which the predicted mean angle
is not significantly different from the target,

    (a + b x - target)**2 <= t**2 * (var(a + b x) + target_sd**2),

evaluated over the calibration range.  The slope comes from the seed-blocked fit
(the common offset of a packing cancels); the level's variance is that of the
seeds' mean (a new set of packings would shift the whole curve), with
S - 1 degrees of freedom for S seeds.  Where the angle is flat in ``x`` (the
slope not resolved) the set reaches an end of the range, and the interval is
one-sided ("at least 0.5"): that end is reported as None.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["InversePrediction", "inverse_prediction"]


@dataclass(frozen=True)
class InversePrediction:
    """``value`` the input meeting the target (NaN when the fitted slope is 0);
    ``ci95`` (low, high) with None for an end that reaches the range (one-sided);
    ``slope``, ``slope_se`` per unit input; ``residual_sd`` the seed-blocked noise
    of one heap; ``n`` heaps, ``dof`` degrees of freedom; ``inputs`` the
    distinct inputs used."""

    value: float
    ci95: tuple[float | None, float | None]
    slope: float
    slope_se: float
    residual_sd: float
    n: int
    dof: int
    inputs: tuple[float, ...]
    bounds: tuple[float, float] = (math.nan, math.nan)

    def describe(self, name: str = "value") -> str:
        low, high = self.ci95
        lo, hi = self.bounds
        if low is not None and high is not None and math.isnan(low):
            return f"no {name} in [{lo:.3g}, {hi:.3g}] is consistent with the target"
        if low is None and high is None:
            return f"every {name} in [{lo:.3g}, {hi:.3g}] is consistent with the target (the output is flat over it)"
        if high is None:
            return f"{name} at least {low:.3g} (up to {hi:.3g}, the largest tried, consistent)"
        if low is None:
            return f"{name} at most {high:.3g} (down to {lo:.3g}, the smallest tried, consistent)"
        return f"{name} {self.value:.3g} [{low:.3g}, {high:.3g}]"


def inverse_prediction(x, y, seed, target: float, target_sd: float = 0.0,
                       bounds: tuple[float, float] | None = None, level: float = 0.95) -> InversePrediction:
    """Input ``x`` at which the seed-averaged output meets ``target``, with a Fieller interval.

    ``x``, ``y``, ``seed``: (n,) arrays, one entry per heap (input, output,
    seed label); every seed must appear at every distinct input (a balanced,
    paired design), at least two distinct inputs.  ``target_sd``: the
    target's standard uncertainty, added to the prediction's variance (0: the
    interval from the simulation's noise alone).  ``bounds``: the range the
    interval is searched in (default the inputs' range).
    """
    x, y, seed = np.asarray(x, float), np.asarray(y, float), np.asarray(seed)
    if not (len(x) == len(y) == len(seed)):
        raise ValueError("x, y and seed must have the same length")
    if not np.all(np.isfinite(x)) or not np.all(np.isfinite(y)):
        raise ValueError("inverse prediction needs finite inputs and outputs (a heap without a slope has none)")
    inputs = np.unique(x)
    seeds = np.unique(seed)
    if len(inputs) < 2:
        raise ValueError(f"inverse prediction needs at least two distinct inputs, got {len(inputs)}")
    cells = {(xi, s) for xi, s in zip(x, seed)}
    if len(cells) != len(inputs) * len(seeds) or len(x) != len(cells):
        raise ValueError("every seed must appear once at every input (a balanced, paired design)")
    # seed blocks: remove each seed's mean output (balanced, so the slope is unchanged)
    y_blocked = y - np.array([y[seed == s].mean() for s in seed]) + y.mean()
    x_mean = x.mean()
    sxx = float(np.sum((x - x_mean) ** 2))
    slope = float(np.sum((x - x_mean) * (y_blocked - y_blocked.mean())) / sxx)
    intercept = float(y.mean() - slope * x_mean)
    residuals = y_blocked - (intercept + slope * x)
    dof = len(x) - 2 - (len(seeds) - 1)
    if dof < 1:
        raise ValueError(f"too few heaps for an interval: {len(x)} heaps, {len(seeds)} seeds, {len(inputs)} inputs")
    sigma2 = float(np.sum(residuals**2) / dof)
    # The level of the curve is known only as well as the seeds' mean: pairing sharpens the
    # slope, not the level. Its variance is that of the per-seed means over the seeds (which
    # includes the residual noise), with S - 1 degrees of freedom.
    seed_means = np.array([y[seed == s].mean() for s in seeds])
    level_var = float(np.var(seed_means, ddof=1) / len(seeds)) if len(seeds) > 1 else sigma2 / len(x)
    t = float(stats.t.ppf(0.5 + level / 2, max(len(seeds) - 1, 1) if len(seeds) > 1 else dof))
    value = (target - intercept) / slope if slope != 0 else math.nan
    lo, hi = bounds if bounds is not None else (float(inputs[0]), float(inputs[-1]))
    grid = np.linspace(lo, hi, 4001)
    predicted = intercept + slope * grid
    variance = level_var + sigma2 * (grid - x_mean) ** 2 / sxx + float(target_sd) ** 2
    inside = grid[(predicted - target) ** 2 <= t * t * variance]
    if inside.size == 0:
        ci = (math.nan, math.nan)  # the target is outside what the range reaches
    else:
        ci = (None if inside[0] <= lo else float(inside[0]), None if inside[-1] >= hi else float(inside[-1]))
    return InversePrediction(value=float(value), ci95=ci, slope=slope, slope_se=math.sqrt(sigma2 / sxx),
                             residual_sd=math.sqrt(sigma2), n=len(x), dof=dof,
                             inputs=tuple(float(v) for v in inputs), bounds=(float(lo), float(hi)))
