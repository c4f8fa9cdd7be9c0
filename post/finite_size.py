"""Finite heap size: a heap observable against the heap's particle count, and its extrapolation.

Pure functions on arrays. A simulated heap of N particles differs from a larger one by its finite
size: the grains are a larger share of the heap's dimensions (the heap's radius grows as N^(1/3)).
The model of an observable's expected value is linear in that share,

    m(N) = m_inf + b * N^(-1/3),

fitted by least squares to every heap's value (one heap, one sample; equal weights: heaps of the
series differ in size, not in how they are read), with one residual variance for the series (the
spread within sizes and the sizes' scatter about the line pooled, as `post.diagnosis.fit_surrogate`
pools it). The value at a target size N_t (a laboratory's heap; None: a heap far larger than its
grains, N^(-1/3) -> 0) and the shift from the diagnosis's size N_d, b (N_t^(-1/3) - N_d^(-1/3)),
carry their standard errors from the coefficients' covariance. The form is a hypothesis of the
series: its lack of fit is tested (F test of the size means about the line against the spread
within sizes, when there is a degree of freedom for it), and reported.

Used by the diagnosis (`post.diagnosis_study`) to say how much of the baseline's misfit heap size
explains, to fit the candidates to what is left, and to name finite heap size itself as the cause.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["Extrapolation", "extrapolate", "size_variable", "SizeVerdict", "size_verdict", "SizeCorrection",
           "size_correction", "shift_between"]


def size_variable(particles) -> np.ndarray:
    """N^(-1/3) of particle counts ``particles`` (any shape); 0 for None or inf (the large-heap limit)."""
    n = np.asarray([np.inf if p is None else p for p in np.atleast_1d(particles)], dtype=float)
    if (n <= 0).any():
        raise ValueError(f"particle counts must be positive, got {n[n <= 0]}")
    return np.where(np.isinf(n), 0.0, n ** (-1.0 / 3.0))


@dataclass(frozen=True)
class Extrapolation:
    """One observable's size series fitted (`extrapolate`).

    ``intercept`` m_inf and ``slope`` b (per unit of N^(-1/3)), with their covariance ``covariance``
    (2, 2); ``residual_sd`` the pooled seed-to-seed sd; ``dof`` heaps - 2; ``lack_of_fit_p`` (NaN
    when the series has no degree of freedom for it); ``sizes``, ``means``, ``counts`` per distinct
    size. ``value(N)``, ``shift(N_from, N_to)``: expected value and change with standard errors.
    """

    intercept: float
    slope: float
    covariance: np.ndarray
    residual_sd: float
    dof: int
    lack_of_fit_p: float
    sizes: np.ndarray
    means: np.ndarray
    counts: np.ndarray

    def value(self, particles) -> tuple[float, float]:
        """Expected value at ``particles`` (None: the large-heap limit) and its standard error."""
        t = float(size_variable(particles)[0])
        g = np.array([1.0, t])
        return float(self.intercept + self.slope * t), float(math.sqrt(max(g @ self.covariance @ g, 0.0)))

    def spans_beyond(self, particles) -> float:
        """How far ``particles`` (None: the limit) lies outside the simulated sizes, in N^(-1/3) and
        in units of the series' own span (0 inside it): a line fitted over a span says little
        about a size more than about one span away."""
        t = float(size_variable(particles)[0])
        ts = size_variable(self.sizes)
        lo, hi = float(ts.min()), float(ts.max())
        return max(0.0, lo - t, t - hi) / (hi - lo)

    def shift(self, from_particles, to_particles) -> tuple[float, float]:
        """Change of the expected value from one size to another (None: the limit), with its se."""
        dt = float(size_variable(to_particles)[0] - size_variable(from_particles)[0])
        return float(self.slope * dt), float(abs(dt) * math.sqrt(max(self.covariance[1, 1], 0.0)))


def extrapolate(particles: Sequence[int], values: Sequence[float]) -> Extrapolation:
    """Fit m(N) = m_inf + b N^(-1/3) to one value per heap.

    ``particles``, ``values``: (n,) one entry per heap. Refuses fewer than three distinct sizes (a
    line through two sizes has no test of its form and no extrapolation worth the name), a series
    with no replicated size (seed noise and lack of fit could not be told apart), NaN, and a series
    without spread.
    """
    n = np.asarray(particles, dtype=float)
    v = np.asarray(values, dtype=float)
    if n.shape != v.shape or n.ndim != 1:
        raise ValueError(f"one particle count per value: shapes {n.shape} and {v.shape}")
    if not np.isfinite(v).all():
        raise ValueError("the series' values contain NaN or inf")
    sizes, inverse, counts = np.unique(n, return_inverse=True, return_counts=True)
    if len(sizes) < 3:
        raise ValueError(f"a size series needs at least three heap sizes, got {len(sizes)} ({sizes.astype(int).tolist()})")
    if counts.max() < 2:
        raise ValueError("no heap size of the series has two or more seeds: seed noise cannot be told apart from "
                         "the form's lack of fit")
    t = size_variable(n)
    x = np.column_stack([np.ones_like(t), t])
    beta, *_ = np.linalg.lstsq(x, v, rcond=None)
    resid = v - x @ beta
    dof = len(v) - 2
    var = float(resid @ resid) / dof
    if var <= (1e-12 * max(1.0, float(np.abs(v).max()))) ** 2:
        raise ValueError("the series' values have no spread: no uncertainty can be given")
    cov = var * np.linalg.inv(x.T @ x)
    means = np.array([v[inverse == k].mean() for k in range(len(sizes))])
    pure_ss = float(sum(((v[inverse == k] - means[k]) ** 2).sum() for k in range(len(sizes))))
    pure_dof = len(v) - len(sizes)
    lof_dof = len(sizes) - 2
    lof_ss = float(resid @ resid) - pure_ss
    lof_p = (float(stats.f.sf((lof_ss / lof_dof) / (pure_ss / pure_dof), lof_dof, pure_dof))
             if lof_dof > 0 and pure_dof > 0 and pure_ss > 0 else math.nan)
    return Extrapolation(intercept=float(beta[0]), slope=float(beta[1]), covariance=cov, residual_sd=math.sqrt(var),
                         dof=dof, lack_of_fit_p=lof_p, sizes=sizes, means=means, counts=counts)


@dataclass(frozen=True)
class SizeVerdict:
    """Whether the diagnosis scale's finite heap size explains the baseline's misfit.

    ``p_value`` the baseline's chi-square p-value at the diagnosis size, ``p_value_corrected`` with
    each heap measurement's simulated value moved to the target size; ``moved`` whether some shift
    is significant (beyond two standard errors) and towards its measurement. ``supported``: the
    target lies at most ``max_spans`` of the series' span beyond it (``spans_beyond``).
    ``artefact``: the misfit is finite heap size (discrepant as simulated, not at the target size,
    a significant shift towards the measurement, the target supported): the simulated heap is too
    small. ``unseparated``: discrepant, a significant shift towards the measurement, but the target
    beyond the series: how much of the misfit is heap size is not known, and a physical candidate
    fitted to it could be absorbing heap size.
    """

    p_value: float
    p_value_corrected: float
    moved: bool
    artefact: bool
    supported: bool = True
    spans_beyond: float = 0.0
    unseparated: bool = False


def size_verdict(p_value: float, p_value_corrected: float, shifts: Sequence[dict], discrepancy_p: float,
                 spans_beyond: float = 0.0, max_spans: float = math.inf) -> SizeVerdict:
    """`SizeVerdict` of the baseline's p-values and the per-measurement ``shifts`` (each with
    ``shift``, ``shift_se``, ``residual`` = simulated at the diagnosis size - measured);
    ``spans_beyond`` the target's distance from the series (`Extrapolation.spans_beyond`), allowed
    up to ``max_spans``."""
    moved = any(abs(r["shift"]) > 2.0 * r["shift_se"] and r["shift"] * r["residual"] < 0 for r in shifts)
    supported = bool(spans_beyond <= max_spans)
    discrepant = p_value < discrepancy_p
    artefact = bool(discrepant and p_value_corrected >= discrepancy_p and moved and supported)
    return SizeVerdict(p_value=float(p_value), p_value_corrected=float(p_value_corrected), moved=bool(moved),
                       artefact=artefact, supported=supported, spans_beyond=float(spans_beyond),
                       unseparated=bool(discrepant and moved and not supported))


@dataclass(frozen=True)
class SizeCorrection:
    """A dataset's heap measurements moved to the measured heaps' size (`size_correction`).

    ``y``, ``u``: (M,) the measurements as the candidates are fitted to them (moved by the size
    shift with its se added where the extrapolation is supported, else as given); ``rows``: per heap
    measurement its fit, shift and share of the baseline's gap; ``verdict`` the `SizeVerdict`;
    ``applied`` whether the measurements were moved; ``y_moved``, ``u_moved`` the moved ones either way
    (what the verdict judged).
    """

    y: np.ndarray
    u: np.ndarray
    rows: list
    verdict: SizeVerdict
    applied: bool
    y_moved: np.ndarray
    u_moved: np.ndarray


def size_correction(y: np.ndarray, u: np.ndarray, simulated: np.ndarray, series: Sequence, diagnosis_particles: int,
                    target_particles, p_value: float, p_value_of: Callable[[np.ndarray, np.ndarray], float],
                    discrepancy_p: float, max_spans: float) -> SizeCorrection:
    """Move each heap measurement by its size shift from ``diagnosis_particles`` to
    ``target_particles`` (None: the large-heap limit) and judge whether heap size explains the misfit.

    ``y``, ``u``, ``simulated``: (M,) measurements, their standard uncertainties and the baseline's
    mean at the diagnosis size (base units); ``series``: (M,) per measurement None (not a heap's) or
    ``(particles, values)``, one entry per simulated heap of the series (`extrapolate`);
    ``p_value``: the baseline's chi-square p at the diagnosis size; ``p_value_of(y, u)``: the same
    test against moved measurements. The shifts' se enters the moved uncertainty in quadrature.
    Beyond ``max_spans`` of the series' span (`Extrapolation.spans_beyond`) nothing is moved.
    """
    y, u, simulated = (np.asarray(a, dtype=float) for a in (y, u, simulated))
    y_c, u_c, rows, spans = y.copy(), u.copy(), [], 0.0
    for i, item in enumerate(series):
        if item is None:
            continue
        fit = extrapolate(*item)
        spans = max(spans, fit.spans_beyond(target_particles))
        shift, se = fit.shift(diagnosis_particles, target_particles)
        target, target_se = fit.value(target_particles)
        gap = float(y[i] - simulated[i])
        y_c[i] = y[i] - shift
        u_c[i] = math.hypot(u[i], se)
        rows.append({"i": i, "measured": float(y[i]), "simulated": float(simulated[i]), "residual": -gap,
                     "at_target": target, "at_target_se": target_se, "shift": shift, "shift_se": se,
                     "share": shift / gap if gap else None, "share_se": se / abs(gap) if gap else None,
                     "slope_per_inverse_cube_root": fit.slope, "lack_of_fit_p": fit.lack_of_fit_p,
                     "sizes": [int(n) for n in fit.sizes], "means": [float(v) for v in fit.means],
                     "heaps": [int(c) for c in fit.counts]})
    verdict = size_verdict(p_value, p_value_of(y_c, u_c), rows, discrepancy_p, spans_beyond=spans, max_spans=max_spans)
    # the line is not used so far beyond its sizes: then the candidates see the measurements as given
    fit_y, fit_u = (y_c, u_c) if verdict.supported else (y.copy(), u.copy())
    return SizeCorrection(y=fit_y, u=fit_u, rows=rows, verdict=verdict, applied=verdict.supported,
                          y_moved=y_c, u_moved=u_c)


def shift_between(small: np.ndarray, large: np.ndarray) -> tuple[float, float, bool]:
    """The mean change of an observable from heaps of one size to heaps of another (the size check:
    two sizes, no extrapolation). ``small``, ``large``: (n,) and (m,) one value per heap, n, m >= 2.
    Returns (shift, se, significant): large mean - small mean, its standard error
    sqrt(s_a^2 / n + s_b^2 / m), and whether it exceeds two standard errors."""
    a, b = np.asarray(small, dtype=float), np.asarray(large, dtype=float)
    if len(a) < 2 or len(b) < 2:
        raise ValueError(f"a shift between sizes needs two or more heaps at each (got {len(a)} and {len(b)})")
    shift = float(b.mean() - a.mean())
    se = math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    return shift, se, bool(abs(shift) > 2.0 * se)
