"""Statistics of replicate heaps, shared by every study: one heap is one sample.

Replicate seeds are derived from the replicate index alone (``post.heap.case_seeds``), so two
configurations run with the same seeds start from the same packings: their results are paired
samples and are compared through per-seed differences. A claim of "no effect" is made only by
two one-sided tests (TOST) against a stated margin; otherwise the effect is "not resolved below"
the largest magnitude its 90 % interval still allows.

A claim of an effect with a sign (a slope above 0) is a one-sided t test on per-seed values
(``direction_test``); regressions over a grid of configurations are fitted per seed
(``block_coefficients``), so that the seed, not the heap, is the replicate. A family of separate
claims is controlled by Holm's step-down adjustment (``holm``); a claim made of several parts that
must all hold is an intersection-union test: each part at alpha, the largest p-value is the claim's.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

__all__ = ["clopper_pearson", "mean_ci95", "Equivalence", "tost_paired", "paired_ratio", "paired_interval", "tost_one_sample",
           "Direction", "direction_test", "linear_fit", "block_coefficients", "holm", "TrendEquivalence",
           "trend_equivalence"]


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a binomial rate from ``k`` successes in ``n`` trials:
    (low, high); (0, 1) when n is 0. Conservative: it covers at least ``level`` for every rate."""
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= k <= n:
        raise ValueError(f"{k} successes in {n} trials")
    a = (1.0 - level) / 2.0
    low = 0.0 if k == 0 else float(stats.beta.ppf(a, k, n - k + 1))
    high = 1.0 if k == n else float(stats.beta.ppf(1.0 - a, k + 1, n - k))
    return low, high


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


def _paired(a, b) -> tuple[np.ndarray, np.ndarray]:
    """Two paired samples as float arrays; refuses unequal shapes, fewer than 2 pairs, NaN."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired samples need equal one-dimensional shapes, got {a.shape} and {b.shape}")
    if len(a) < 2:
        raise ValueError(f"a paired analysis needs at least 2 pairs, got {len(a)}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("paired samples contain NaN or inf")
    return a, b


def tost_paired(a, b, margin: float, alpha: float = 0.05) -> Equivalence:
    """TOST on the paired differences ``b - a`` (arrays of equal length, one entry per seed).

    Raises ``ValueError`` on fewer than two pairs, unequal lengths, NaN, or a non-positive
    margin. Differences with zero spread (e.g. a count that is 0 in every heap) give a point
    interval: equivalent if the common difference lies inside the margins.
    """
    a, b = _paired(a, b)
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


def tost_power(sd: float, margin: float, n: int, alpha: float = 0.05, true_difference: float = 0.0) -> float:
    """Probability that ``tost_paired`` on ``n`` pairs declares equivalence within ``+-margin``
    when the paired differences are normal with mean ``true_difference`` and spread ``sd``.

    Exact for normal differences: given the sample spread s, equivalence needs the mean inside
    ``+-(margin - t s / sqrt(n))``; that probability is integrated over s^2 ~ sd^2 chi2(n-1)/(n-1)
    (over the chi2 quantile, which quadrature handles wherever the distribution's mass lies).
    Raises ``ValueError`` on fewer than two pairs or a non-positive sd or margin.
    """
    from scipy import integrate

    if n < 2:
        raise ValueError(f"a paired test needs two pairs, got {n}")
    if not (sd > 0 and margin > 0):
        raise ValueError(f"the spread and the margin must be positive, got sd={sd}, margin={margin}")
    t = stats.t.ppf(1.0 - alpha, n - 1)
    se = sd / math.sqrt(n)
    df = n - 1

    def given_quantile(u: float) -> float:
        # integrating over the chi2 quantile u keeps the integrand bounded on [0, 1] wherever its
        # mass lies (over q itself, a narrow peak far inside a wide range is missed by quadrature)
        q = stats.chi2.ppf(u, df)
        half = margin - t * sd * math.sqrt(q / df) / math.sqrt(n)
        if half <= 0:
            return 0.0
        return stats.norm.cdf((half - true_difference) / se) - stats.norm.cdf((-half - true_difference) / se)

    # beyond u_max the interval alone is wider than the margins: no equivalence
    u_max = stats.chi2.cdf(df * (margin * math.sqrt(n) / (t * sd)) ** 2, df)
    value, _ = integrate.quad(given_quantile, 0.0, u_max, limit=200)
    return float(min(max(value, 0.0), 1.0))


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


# ------------------------------------------------------------------ paired designs


def paired_interval(a, b, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean of the per-pair differences ``b - a`` and its Student-t interval ``(mean, low, high)``.

    The interval of ``scipy.stats.ttest_rel(b, a).confidence_interval(confidence)``; a point
    interval when every pair differs alike.
    """
    a, b = _paired(a, b)
    d = b - a
    n, mean, sd = len(d), float(d.mean()), float(d.std(ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * sd / math.sqrt(n))
    return mean, mean - half, mean + half


def tost_one_sample(values, reference: float, margin: float, alpha: float = 0.05) -> Equivalence:
    """TOST of ``mean(values) - reference`` against ``(-margin, +margin)``: ``values`` are
    independent replicates (one per seed), ``reference`` a fixed number (e.g. a published value).

    The paired test of ``tost_paired`` with the reference in every pair: ``mean_a`` is the
    reference, ``mean_difference`` the mean minus it. Raises as ``tost_paired`` does (and on a
    non-finite reference).
    """
    values = np.asarray(values, dtype=float)
    if not math.isfinite(reference):
        raise ValueError(f"the reference value must be finite, got {reference}")
    return tost_paired(np.full(values.shape, float(reference)), values, margin, alpha)


@dataclass(frozen=True)
class Direction:
    """One-sided t test that the mean of independent per-seed values has the claimed ``sign``.

    ``p_value`` tests ``H0: sign * mean <= 0``, ``p_opposite`` the opposite direction;
    ``ci_low``/``ci_high`` is the (1 - 2 alpha) interval, whose end on the claimed side of 0 is
    the one-sided bound. ``verdict``: ``supported`` (p_value < alpha), ``contradicted``
    (p_opposite < alpha) or ``not resolved`` (the interval contains 0).
    """

    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float
    sign: int
    alpha: float
    p_value: float
    p_opposite: float
    verdict: str

    def to_dict(self) -> dict:
        return asdict(self)


def direction_test(values, sign: int = 1, alpha: float = 0.05) -> Direction:
    """One-sample t test of the sign of ``mean(values)`` (per-seed differences or per-seed slopes).

    Raises ``ValueError`` on fewer than two values, NaN, or a sign other than +1/-1. Values with
    zero spread give a point interval (p 0 on the side of their common value, 1 on the other).
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or len(values) < 2:
        raise ValueError(f"a direction test needs at least 2 values, got shape {values.shape}")
    if not np.isfinite(values).all():
        raise ValueError("the values contain NaN or inf")
    if sign not in (1, -1):
        raise ValueError(f"the claimed sign must be +1 or -1, got {sign}")
    n, mean, sd = len(values), float(values.mean()), float(values.std(ddof=1))
    if sd == 0.0:
        p_value = 0.0 if sign * mean > 0 else 1.0
        p_opposite = 0.0 if sign * mean < 0 else 1.0
        low = high = mean
    else:
        se = sd / math.sqrt(n)
        t = sign * mean / se
        p_value, p_opposite = float(stats.t.sf(t, n - 1)), float(stats.t.cdf(t, n - 1))
        half = float(stats.t.ppf(1.0 - alpha, n - 1) * se)
        low, high = mean - half, mean + half
    verdict = "supported" if p_value < alpha else "contradicted" if p_opposite < alpha else "not resolved"
    return Direction(n=n, mean=mean, sd=sd, ci_low=low, ci_high=high, sign=sign, alpha=float(alpha),
                     p_value=p_value, p_opposite=p_opposite, verdict=verdict)


# ------------------------------------------------------------------- regressions


def linear_fit(x, y) -> dict:
    """Ordinary least squares ``y = X beta`` with 95 % Student-t intervals.

    ``x``: (n, p) regressors WITHOUT the intercept column (added here), ``y``: (n,).
    Returns ``beta`` (p+1,), ``ci95`` (p+1,) half-widths and ``dof``; intervals are NaN when
    there are no residual degrees of freedom. The intervals assume independent residuals: for
    heaps that share seeds use ``block_coefficients``.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float).T).T
    y = np.asarray(y, dtype=float)
    design = np.column_stack([np.ones(len(y)), x])
    beta, *_ = np.linalg.lstsq(design, y, rcond=None)
    dof = len(y) - design.shape[1]
    if dof <= 0:
        return {"beta": beta, "ci95": np.full(len(beta), math.nan), "dof": dof}
    residual = y - design @ beta
    sigma2 = float(residual @ residual) / dof
    cov = sigma2 * np.linalg.pinv(design.T @ design)
    return {"beta": beta, "ci95": stats.t.ppf(0.975, dof) * np.sqrt(np.diag(cov)), "dof": dof}


def block_coefficients(x, y, blocks) -> tuple[np.ndarray, np.ndarray]:
    """OLS coefficients of ``y = 1 + x`` fitted within each block separately (a block: one seed).

    ``x``: (n,) or (n, p) regressors without the intercept, ``y``: (n,), ``blocks``: (n,) labels.
    Returns the sorted block labels and their coefficients, shape (n_blocks, p + 1), intercept
    first. The coefficients of distinct blocks are independent replicates however the heaps of one
    block are correlated and however the block's effect varies with ``x``, so a one-sample t over
    blocks (``direction_test``, ``mean_ci95``) is the interval of the design. (A fixed-effects
    regression, one intercept per block and common slopes, has more degrees of freedom but assumes
    the block shifts every heap alike and independent residuals within a block; with the same
    regressors in every block its slope equals the mean of these.)

    Raises ``ValueError`` when a block cannot determine every coefficient (too few points or a
    regressor constant within it) or on NaN.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float).T).T
    y, blocks = np.asarray(y, dtype=float), np.asarray(blocks)
    if not (len(x) == len(y) == len(blocks)):
        raise ValueError(f"x, y and blocks need one row per point, got {len(x)}, {len(y)}, {len(blocks)}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("x or y contains NaN or inf")
    labels = np.unique(blocks)
    out = np.empty((len(labels), x.shape[1] + 1))
    for i, label in enumerate(labels):
        inside = blocks == label
        design = np.column_stack([np.ones(int(inside.sum())), x[inside]])
        if np.linalg.matrix_rank(design) < design.shape[1]:
            raise ValueError(f"block {label!r}: {int(inside.sum())} points do not determine {design.shape[1]} coefficients")
        out[i], *_ = np.linalg.lstsq(design, y[inside], rcond=None)
    return labels, out


# ------------------------------------------------------------------ many claims


def holm(p_values) -> np.ndarray:
    """Holm's step-down adjusted p-values of a family of tests (NaN counts as 1).

    Rejecting every hypothesis whose adjusted p-value is below alpha keeps the probability of any
    false rejection in the family at or below alpha, whatever the dependence between the tests.
    """
    p = np.asarray(p_values, dtype=float).ravel()
    p = np.where(np.isnan(p), 1.0, p)
    m = len(p)
    adjusted = np.empty(m)
    running = 0.0
    for rank, i in enumerate(np.argsort(p, kind="stable")):
        running = max(running, min(1.0, (m - rank) * p[i]))
        adjusted[i] = running
    return adjusted


@dataclass(frozen=True)
class TrendEquivalence:
    """Equivalence along a swept setting from a paired linear trend (``trend_equivalence``).

    ``slope`` (unit of y per unit of x) with its standard error on ``df`` degrees of freedom;
    per swept level ``levels`` (x, without the reference) the predicted shift from the reference
    ``shift = slope (x - x_ref)`` and its (1 - 2 alpha) interval; ``holds`` where that interval
    lies inside (-margin, +margin). ``lack_of_fit_p``: F test of the line against one mean per
    level; ``slope_heterogeneity_p``: F test of the one slope against one slope per seed (the
    seeds with two or more levels; NaN where fewer than two seeds have one). Below
    ``lack_of_fit_alpha`` in either, the line does not describe the data, ``linear`` is False and
    nothing holds (no limit is read from a model the data reject).
    """

    slope: float
    slope_se: float
    df: int
    lack_of_fit_p: float
    linear: bool
    margin: float
    levels: tuple
    shift: tuple
    ci_low: tuple
    ci_high: tuple
    holds: tuple
    slope_heterogeneity_p: float = math.nan

    def to_dict(self) -> dict:
        return asdict(self)


def trend_equivalence(seeds, x, y, x_ref: float, margin: float, alpha: float = 0.05,
                      lack_of_fit_alpha: float = 0.05) -> TrendEquivalence:
    """How far a setting can move from ``x_ref`` before ``y`` shifts by ``margin``, from every heap at once.

    ``seeds``, ``x``, ``y``: one entry per heap (1-D, equal length): its seed, the setting's value
    (``x_ref`` for the reference heaps) and the observable. The model is ``y = a_seed + slope (x -
    x_ref)``: one intercept per seed (heaps of one seed share their packing: the design's pairing)
    and one slope, fitted by least squares over all heaps. Pooling the levels through the line is
    what makes a few seeds per level enough: a per-level paired test of 3 pairs has a 90 % interval
    of about 1.7 paired standard deviations, wider than a margin of one seed-to-seed deviation.
    The price is the assumption of a line, which the lack-of-fit test checks only coarsely: a
    response that curves (a shift that reaches the margin at the first level and then levels off)
    can pass it and be declared to hold where it does not. The slope's interval rests on heaps,
    not seeds, as replicates (df = heaps - seeds - 1), which is right only if every seed has the
    same slope: a second F test (one slope per seed against one for all) refuses the line where
    the seeds' slopes differ. A limit from this function is a limit under the line, to be quoted as
    such, not a model-free equivalence.

    Raises ``ValueError`` on unequal lengths, NaN, a non-positive margin, fewer than 3 levels
    (reference included), or no degrees of freedom left for the lack-of-fit test.
    """
    seeds, x, y = np.asarray(seeds), np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not (seeds.shape == x.shape == y.shape and x.ndim == 1):
        raise ValueError(f"seeds, x and y need equal one-dimensional shapes, got {seeds.shape}, {x.shape}, {y.shape}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("x or y contain NaN or inf")
    if not margin > 0:
        raise ValueError(f"the equivalence margin must be positive, got {margin}")
    levels = np.unique(x)
    if len(levels) < 3 or x_ref not in levels:
        raise ValueError(f"a trend needs the reference and at least 2 other levels, got levels {levels.tolist()}")
    seed_ids = np.unique(seeds)
    one_hot = (seeds[:, None] == seed_ids[None, :]).astype(float)
    line = np.column_stack([one_hot, x - x_ref])
    others = [v for v in levels if v != x_ref]
    cells = np.column_stack([one_hot] + [(x == v).astype(float) for v in others])
    n = len(y)
    rank_line, rank_cells = np.linalg.matrix_rank(line), np.linalg.matrix_rank(cells)
    df_line, df_cells = n - rank_line, n - rank_cells
    if df_cells < 1 or rank_cells <= rank_line:
        raise ValueError(f"{n} heaps over {len(seed_ids)} seeds and {len(levels)} levels leave no degrees of "
                         "freedom to test the line")
    # the slope within seeds (x and y centred on each seed's means): the least-squares slope of
    # the model with one intercept per seed, and its variance sigma^2 / sum of centred x^2
    index = np.searchsorted(seed_ids, seeds)
    counts = np.bincount(index).astype(float)
    xc = x - (np.bincount(index, weights=x) / counts)[index]
    yc = y - (np.bincount(index, weights=y) / counts)[index]
    sxx = float((xc ** 2).sum())
    slope = float((xc * yc).sum() / sxx)
    rss_line = float(((yc - slope * xc) ** 2).sum())
    cell_coef, *_ = np.linalg.lstsq(cells, y, rcond=None)
    rss_cells = float(((y - cells @ cell_coef) ** 2).sum())
    total = float(((y - y.mean()) ** 2).sum())
    if rss_cells <= 1e-12 * max(total, np.finfo(float).tiny):
        # the level means fit exactly: the line fits as well, or it does not at all
        lack_p = 1.0 if rss_line <= 1e-12 * max(total, np.finfo(float).tiny) else 0.0
    else:
        f = ((rss_line - rss_cells) / (df_line - df_cells)) / (rss_cells / df_cells)
        lack_p = float(stats.f.sf(max(f, 0.0), df_line - df_cells, df_cells))
    # one slope per seed, for the seeds whose heaps span two or more levels
    varied = [k for k, sid in enumerate(seed_ids) if len(np.unique(x[seeds == sid])) > 1]
    per_seed = np.column_stack([one_hot] + [one_hot[:, k] * (x - x_ref) for k in varied])
    rank_seed, hetero_p = np.linalg.matrix_rank(per_seed), math.nan
    if len(varied) >= 2 and n - rank_seed >= 1:
        seed_coef, *_ = np.linalg.lstsq(per_seed, y, rcond=None)
        rss_seed = float(((y - per_seed @ seed_coef) ** 2).sum())
        df_seed = n - rank_seed
        if rss_seed <= 1e-12 * max(total, np.finfo(float).tiny):
            hetero_p = 1.0 if rss_line <= 1e-12 * max(total, np.finfo(float).tiny) else 0.0
        else:
            f = ((rss_line - rss_seed) / (rank_seed - rank_line)) / (rss_seed / df_seed)
            hetero_p = float(stats.f.sf(max(f, 0.0), rank_seed - rank_line, df_seed))
    sigma2 = rss_line / df_line
    se = float(math.sqrt(sigma2 / sxx))
    t = float(stats.t.ppf(1.0 - alpha, df_line))
    dx = np.array(others) - x_ref
    shift, half = slope * dx, t * se * np.abs(dx)
    low, high = shift - half, shift + half
    linear = lack_p >= lack_of_fit_alpha and not hetero_p < lack_of_fit_alpha
    holds = (low > -margin) & (high < margin) & linear
    return TrendEquivalence(slope=slope, slope_se=se, df=int(df_line), lack_of_fit_p=lack_p, linear=bool(linear),
                            margin=float(margin), levels=tuple(float(v) for v in others),
                            shift=tuple(map(float, shift)), ci_low=tuple(map(float, low)),
                            ci_high=tuple(map(float, high)), holds=tuple(bool(h) for h in holds),
                            slope_heterogeneity_p=hetero_p)
