"""Statistics of the measured-data diagnosis: what the baseline gets wrong, which candidate explains it.

Pure functions on numbers: the DEM runs happen elsewhere and arrive here as arrays of per-seed
values (one heap or one drop is one sample, as in `post.stats`). Measured values and their standard
uncertainties are those of `post.measured.Measurement` (``value_si``, ``uncertainty_si``); a
"measured quantity" is one measurement: an observable at its conditions.

1. What the simulation gets wrong (`residuals`). The baseline is simulated at every measured
   condition over n >= 2 seeds. Measurement i gets

       z_i = (m_i - y_i) / sqrt(u_i**2 + s_i**2 / n_i),

   m_i and s_i the mean and seed-to-seed standard deviation of its n_i simulated values, y_i the
   measured value, u_i its standard uncertainty. What enters is the uncertainty of the simulation's
   MEAN, s_i / sqrt(n_i), not the spread s_i of single heaps: the comparison is of the model's
   expected value with the measured one. chi2 = sum z_i**2 over all N measurements with N degrees
   of freedom (the baseline is not fitted to them), p = P(chi2_N > chi2). The reference assumes the
   simulation variance known; estimated from n seeds it makes the test somewhat liberal when
   s**2 / n is a large share of the variance and n is small (measured: the false-alarm rate of
   tests/test_diagnosis_statistics.py).

2. Each candidate extension (`post.measured.CANDIDATES`) has one parameter x.

   * Design (`design_points`): the baseline value plus n points evenly spaced over [low, high]
     (log-spaced when low > 0 and the range spans a decade or more), each run at every measured
     condition; the baseline with the diagnosis's seeds, the spaced points' heaps with the scale's
     ``design_heap_seeds`` (drops, about a second each, with every seed).
   * Surrogate (`fit_surrogate`), one per measured quantity: a polynomial (default quadratic) in x,
     or in log x for a log-spaced design, fitted by least squares to every seed's value (the point
     means weighted by their seed counts), with ONE seed-to-seed variance s_p**2 for the whole
     design: the fit's residual mean square, the spread within points and the point means' scatter
     about the polynomial pooled (N - p degrees of freedom). One variance because with a handful of
     seeds per point each point's own standard deviation is uncertain by tens of percent, and
     weighting by it lets a point whose seeds happen to agree dominate the fit; the residual rather
     than the within-point spread alone so that a design of single heaps beside a replicated
     baseline has degrees of freedom, and a polynomial that misses the response widens its
     intervals. The coefficients' covariance is s_p**2 (X' N X)^-1; predictions carry their
     standard error, and intervals use Student t with N - p degrees of freedom. At least
     (number of coefficients + 1) design points and one replicated point are required, so that
     the lack of fit of the polynomial is tested (``lack_of_fit_p``, an F test of the point means'
     scatter about it against the within-point spread).
   * Fit (`fit_parameter`): chi2(x) = sum_i r_i(x)**2 / V_i(x) over the measurements held in the
     fit, r_i = f_i(x) - y_i and V_i = u_i**2 + se_i(x)**2 (measurement variance plus the
     surrogate's prediction variance), profiled over a fine grid of the range; L(x) ~ exp(-chi2/2).
     The Gaussian normalisation prod V_i(x)**-1/2 is left out of L: it depends on x only through
     the surrogate's standard error, which is set by where the design put its runs (largest at the
     design's ends), not by the physics, and keeping it would pull the fit and the evidence away
     from the range's ends, where the baseline often sits (on the tests' planted truth at a flat
     range end: one-sided intervals in 72 % of 300 datasets with it, 85 % without). The interval
     at ``confidence`` is where chi2 is within the chi2_1 quantile (3.84 for 95 %) of its
     minimum; it is one-sided ("lower bound"/"upper bound") when it reaches an end of the range.
     The profile treats each surrogate's error as independent from one x to the next, which it is
     not (one polynomial's coefficients): where the true response is flat, the fit absorbs part of
     that error, so a truth at a flat range end is inside fewer intervals than the nominal level
     (85 % above with 4 seeds per design point; 95 % with 64).
   * Evidence (`evidence`): the Bayes factor of the candidate against the baseline,
     BF = integral L(x) pi(x) dx / L(x_0), pi uniform over the range (on the design's scale: in
     log x for a log-spaced design), x_0 the baseline value (the baseline is the candidate's model at
     x_0, through the same surrogates), reported as log10 BF. A Bayes factor because it penalises
     the extra parameter by the prior range automatically: a parameter that can be tuned over a
     wide range to fit anything pays log10(posterior width / range), while a chi-square difference
     rewards any free parameter, and an information criterion charges a fixed penalty per parameter
     whatever its range. Two candidates are compared by their marginal likelihoods, integral L pi dx
     (``log10_marginal``), in which no candidate's surrogate at the baseline enters: that
     surrogate's error, largest at a design's end and amplified by a large misfit, is common to
     numerator and denominator of one candidate's BF but not shared between candidates (two
     candidates of identical physics, planted: 3.5 apart in log10 BF, 0.4 in log10 marginal).
   * Held-out prediction (`heldout_rmse`): measurements held out of a fit (by condition,
     `held_in_by_condition`) are predicted by the baseline and by the fitted candidate (the
     posterior predictive mean over the grid, standardised by the measurement's and the
     simulation's noise, not by the parameter's spread, which would reward a vague prediction);
     the root mean square of their standardised residuals for each, and the gain ratio
     baseline / fitted. `cross_validated` holds out each condition in turn, so every measurement
     is predicted by a fit that never saw its condition; `assess_candidate`, what the workflow
     runs, takes the parameter and the evidence from every measurement and the held-out gain
     from that leave-one-condition-out prediction.

3. The named cause (`name_cause`): when the baseline's chi-square p-value is at or above
   ``discrepancy_p``: none, "no significant discrepancy". Otherwise the candidates with decisive
   evidence (log10 BF >= ``decisive_log10_bayes``) whose held-out gain is at least
   ``min_heldout_gain``; none of them: "not explained by any candidate"; the best of them (largest
   marginal likelihood) is named unless its Bayes factor over the runner-up is below
   ``decisive_log10_bayes`` ("candidates not separated": the data cannot tell them apart, and
   `next_measurement` says what would). The thresholds are stated once, in decks/diagnosis.yaml
   (`load_thresholds`).

5. Two candidates together (`fit_pair`, `python -m post.diagnosis_pair`): when two candidates each
   remove a different part of the misfit, the pair's prediction is the first's surrogate plus the
   second's effect from its own baseline (`pair_predictions`; additivity is a hypothesis, tested by
   DEM runs at the fitted pair), fitted, weighed and held out as one candidate is, on a 2-d grid.
   The second's effect carries its estimation variance, which is largest far from its baseline: a
   second candidate that moves nothing still lowers the pair's chi2 a little and raises its
   marginal likelihood by up to about log10 0.6 (measured, tests/test_diagnosis_statistics.py),
   the same limitation as a single candidate's surrogate error at a design's end.

4. What to measure next (`next_measurement`): at each condition the workflow can simulate, the
   difference of the two leading candidates' predictions divided by the combined noise (the
   measurement's expected standard uncertainty and both predictions' standard deviations), ranked.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats
from scipy.special import logsumexp

from post.tables import TableError, load_table

__all__ = [
    "NO_DISCREPANCY", "NOT_EXPLAINED", "NOT_SEPARATED", "NAMED", "SIZE_ARTEFACT", "size_artefact",
    "Thresholds", "load_thresholds",
    "Discrepancy", "Residuals", "residuals",
    "Design", "design_points", "Surrogate", "fit_surrogate",
    "held_in_by_condition", "ParameterFit", "fit_parameter", "Evidence", "evidence",
    "predictive", "Heldout", "heldout_rmse", "cross_validated", "CandidateResult", "assess_candidate",
    "CandidateVerdict", "Decision", "name_cause", "Proposal", "next_measurement",
    "PairFit", "pair_predictions", "fit_pair", "pair_predictive",
]

NO_DISCREPANCY = "no significant discrepancy"
NOT_EXPLAINED = "not explained by any candidate"
NOT_SEPARATED = "candidates not separated"
#: The baseline's discrepancy is not significant at the larger heaps of the size check: a finite-size
#: artefact of the diagnosis scale, not missing physics (post.diagnosis_study).
SIZE_ARTEFACT = "discrepancy not significant at the larger heaps (finite heap size)"
NAMED = "decisive evidence and better held-out predictions"


def size_artefact(p_value: float, p_value_large: float, shifts: Sequence[dict], discrepancy_p: float) -> bool:
    """Whether the baseline's discrepancy is the diagnosis scale's finite heap size.

    ``shifts``: per heap measurement ``z`` and ``z_large`` (standardised residuals at the two
    sizes) and ``shift_significant`` (the simulated value moved by more than two standard errors).
    True only when the discrepancy is significant at the diagnosis scale (``p_value`` below
    ``discrepancy_p``), not at the larger heaps, AND some measurement's simulated value moved
    significantly towards the measurement: a larger p at the larger heaps alone (the same seeds,
    a noisier estimate) is absence of evidence, not evidence of a size effect.
    """
    moved = any(r["shift_significant"] and abs(r["z_large"]) < abs(r["z"]) for r in shifts)
    return bool(p_value < discrepancy_p and p_value_large >= discrepancy_p and moved)


#: Grid of the profile and of the evidence integral: 0.05 % of the range per step.
GRID_POINTS = 2001


# --------------------------------------------------------------------------- thresholds


@dataclass(frozen=True)
class Thresholds:
    """The diagnosis's thresholds (decks/diagnosis.yaml, which says why each value)."""

    discrepancy_p: float
    flag_z: float
    decisive_log10_bayes: float
    min_heldout_gain: float
    confidence: float
    min_noise_units: float

    @property
    def delta_chi2(self) -> float:
        """chi2 above its minimum that bounds the ``confidence`` interval of one parameter (3.84 at 95 %)."""
        return float(stats.chi2.ppf(self.confidence, 1))


def load_thresholds(path: str | Path = "decks/diagnosis.yaml") -> Thresholds:
    """Load the thresholds table (schema post/schemas/diagnosis.schema.yaml); `TableError` if bad."""
    table = load_table(path, "diagnosis")
    try:
        return Thresholds(**{k: float(table[k]) for k in Thresholds.__dataclass_fields__})
    except KeyError as err:  # the schema requires every field; kept for a schema edited apart
        raise TableError(f"{path}: field {err.args[0]!r}: required field is missing") from None


# --------------------------------------------------------------------------- 1. residuals


@dataclass(frozen=True)
class Discrepancy:
    """A measurement the baseline does not reproduce: ``difference`` = simulated mean - measured
    (the measurement's unit), ``z`` its standardised size; ``sign`` +1 when the simulation is above."""

    index: int
    difference: float
    z: float
    sign: int


@dataclass(frozen=True)
class Residuals:
    """Baseline against the measurements; arrays have shape (N,), one entry per measurement.

    ``sim_sd`` is the seed-to-seed standard deviation (ddof 1), ``sim_se`` = sim_sd / sqrt(n_seeds)
    the standard error of the simulated mean, which is what enters ``combined_sd`` =
    sqrt(measured_sd**2 + sim_se**2); ``z`` = (sim_mean - measured) / combined_sd.
    ``flagged``: the measurements with |z| > ``flag_z``, largest first.
    """

    measured: np.ndarray
    measured_sd: np.ndarray
    sim_mean: np.ndarray
    sim_sd: np.ndarray
    n_seeds: np.ndarray
    sim_se: np.ndarray
    combined_sd: np.ndarray
    z: np.ndarray
    chi2: float
    dof: int
    p_value: float
    flag_z: float
    flagged: tuple[Discrepancy, ...]


def _measured(values, sd) -> tuple[np.ndarray, np.ndarray]:
    y, u = np.asarray(values, dtype=float), np.asarray(sd, dtype=float)
    if y.ndim != 1 or y.shape != u.shape or len(y) == 0:
        raise ValueError("measured values and uncertainties need equal one-dimensional shapes, "
                         f"got {y.shape} and {u.shape}")
    if not (np.isfinite(y).all() and np.isfinite(u).all()):
        raise ValueError("measured values or uncertainties contain NaN or inf")
    if (u <= 0).any():
        raise ValueError(f"measurement {int(np.argmax(u <= 0))}: the uncertainty must be positive "
                         "(a zero one makes any chi-square infinite)")
    return y, u


def residuals(measured_values, measured_sd, sim_samples_per_measurement: Sequence, *, flag_z: float) -> Residuals:
    """Standardised residuals of the baseline and their chi-square.

    ``measured_values``, ``measured_sd``: (N,) values and standard uncertainties (same unit);
    ``sim_samples_per_measurement``: N one-dimensional arrays, the baseline's per-seed values at each
    measurement's conditions (lengths may differ); ``flag_z``: Thresholds.flag_z. Raises
    ``ValueError`` on a measurement simulated with fewer than 2 seeds (a spread from one heap is no
    spread), on NaN, and on non-positive uncertainties.
    """
    y, u = _measured(measured_values, measured_sd)
    if len(sim_samples_per_measurement) != len(y):
        raise ValueError(f"{len(y)} measurements but simulated samples for {len(sim_samples_per_measurement)}")
    mean, sd, n = np.empty(len(y)), np.empty(len(y)), np.empty(len(y), dtype=int)
    for i, samples in enumerate(sim_samples_per_measurement):
        s = np.asarray(samples, dtype=float).ravel()
        if len(s) < 2:
            raise ValueError(f"measurement {i}: simulated with {len(s)} seed(s); at least 2 seeds are needed "
                             "(the seed-to-seed spread of one heap is no spread)")
        if not np.isfinite(s).all():
            raise ValueError(f"measurement {i}: the simulated values contain NaN or inf")
        mean[i], sd[i], n[i] = s.mean(), s.std(ddof=1), len(s)
    se = sd / np.sqrt(n)
    combined = np.sqrt(u**2 + se**2)
    z = (mean - y) / combined
    chi2 = float(z @ z)
    dof = len(y)
    order = np.argsort(-np.abs(z), kind="stable")
    flagged = tuple(Discrepancy(int(i), float(mean[i] - y[i]), float(z[i]), int(np.sign(z[i])))
                    for i in order if abs(z[i]) > flag_z)
    return Residuals(measured=y, measured_sd=u, sim_mean=mean, sim_sd=sd, n_seeds=n, sim_se=se,
                     combined_sd=combined, z=z, chi2=chi2, dof=dof, p_value=float(stats.chi2.sf(chi2, dof)),
                     flag_z=float(flag_z), flagged=flagged)


# --------------------------------------------------------------------------- 2a. design


@dataclass(frozen=True)
class Design:
    """Parameter values at which a candidate is simulated, and the range they span.

    ``points`` (J,) sorted; ``log``: spaced (and fitted, and the prior uniform) in log x.
    """

    points: np.ndarray
    low: float
    high: float
    baseline: float
    log: bool

    def to_scale(self, x) -> np.ndarray:
        """x on the design's scale (log x or x)."""
        x = np.asarray(x, dtype=float)
        return np.log(x) if self.log else x

    def grid(self, n: int = GRID_POINTS) -> np.ndarray:
        """(n,) values evenly spaced over [low, high] on the design's scale, ends included."""
        return np.geomspace(self.low, self.high, n) if self.log else np.linspace(self.low, self.high, n)

    def describe(self) -> str:
        spacing = "log-spaced" if self.log else "evenly spaced"
        return (f"{len(self.points)} points: the baseline {self.baseline:g} and {spacing} points over "
                f"[{self.low:g}, {self.high:g}]: " + ", ".join(f"{p:.4g}" for p in self.points))


def design_points(low: float, high: float, n: int, *, include: float, log: bool | None = None) -> Design:
    """The design of a candidate: ``n`` points spaced over [low, high] plus the baseline ``include``.

    ``log`` None chooses log spacing when low > 0 and high / low >= 10 (a range spanning decades: even
    spacing would put nearly all points in its top decade). The baseline is added unless it
    coincides with a spaced point (to 1e-9 of the range), e.g. at a range end. Raises on a range
    that is not finite and increasing, n < 2, a baseline outside the range, or log with low <= 0.
    """
    low, high, baseline = float(low), float(high), float(include)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ValueError(f"the design range must be finite and increasing, got [{low}, {high}]")
    if n < 2:
        raise ValueError(f"a design needs at least 2 spaced points, got {n}")
    if not low <= baseline <= high:
        raise ValueError(f"the baseline {baseline:g} is outside the design range [{low:g}, {high:g}]")
    if log is None:
        log = low > 0 and high / low >= 10.0
    if log and low <= 0:
        raise ValueError(f"log spacing needs a positive range, got [{low:g}, {high:g}]")
    points = np.geomspace(low, high, n) if log else np.linspace(low, high, n)
    if np.min(np.abs(points - baseline)) > 1e-9 * (high - low):
        points = np.sort(np.append(points, baseline))
    return Design(points=points, low=low, high=high, baseline=baseline, log=bool(log))


# --------------------------------------------------------------------------- 2b. surrogate


@dataclass(frozen=True)
class Surrogate:
    """Polynomial response of one measured quantity to a candidate's parameter, with its noise.

    The polynomial is in t = (u - center) / scale, u = log x when ``log_x`` else x (scaled so the
    design spans [-1, 1]: a well-conditioned fit). ``coefficients`` (p,) lowest order first,
    ``covariance`` (p, p); ``pooled_sd`` the seed-to-seed standard deviation, the fit's residual
    (pure error and lack of fit pooled) with ``dof`` = N - p; ``point_means``, ``point_n`` (J,) the
    data of the fit; ``lack_of_fit_p`` the F test of the point means' scatter about the polynomial
    against the pure error (small: the polynomial does not follow the response; NaN when the
    replicated points' seeds agree exactly).
    """

    x_design: np.ndarray
    point_means: np.ndarray
    point_n: np.ndarray
    degree: int
    log_x: bool
    center: float
    scale: float
    coefficients: np.ndarray
    covariance: np.ndarray
    pooled_sd: float
    dof: int
    lack_of_fit_p: float

    def _basis(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        u = np.log(x) if self.log_x else x
        return np.vander((u - self.center) / self.scale, self.degree + 1, increasing=True)

    def predict(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Mean response at ``x`` (shape (k,)) and its standard error (the surrogate's, of the mean)."""
        phi = self._basis(np.atleast_1d(x))
        mean = phi @ self.coefficients
        var = np.einsum("ij,jk,ik->i", phi, self.covariance, phi)
        return mean, np.sqrt(np.maximum(var, 0.0))

    def effect(self, x, x0: float) -> tuple[np.ndarray, np.ndarray]:
        """Change of the mean response from ``x0`` to ``x`` (shape (k,)) and its standard error, from
        the coefficients' covariance (zero at ``x0``: the two predictions share their errors)."""
        d = self._basis(np.atleast_1d(x)) - self._basis([x0])
        var = np.einsum("ij,jk,ik->i", d, self.covariance, d)
        return d @ self.coefficients, np.sqrt(np.maximum(var, 0.0))

    def interval(self, x, confidence: float = 0.95, new_seed: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) at ``x``: of the mean response, or with ``new_seed`` of one further heap."""
        mean, se = self.predict(x)
        if new_seed:
            se = np.hypot(se, self.pooled_sd)
        half = stats.t.ppf(0.5 + confidence / 2, self.dof) * se
        return mean - half, mean + half


def fit_surrogate(x_design, samples_per_point: Sequence, *, degree: int = 2, log_x: bool = False) -> Surrogate:
    """Least-squares polynomial of degree ``degree`` through per-seed values.

    ``x_design``: (J,) distinct parameter values; ``samples_per_point``: J arrays of per-seed values
    of one measured quantity, one or more per point (a design may replicate only its baseline). The
    seed-to-seed variance is the fit's residual mean square over all values, N - p degrees of
    freedom: the spread within points (pure error) and the point means' scatter about the
    polynomial (lack of fit) pooled, so a polynomial that misses the response widens its own
    intervals rather than narrowing them. Refuses fewer than degree + 2 design points (one more than
    the coefficients, so the lack of fit can be tested), a design without a point of two or more
    seeds (seed noise and lack of fit could not be told apart), NaN, and a zero residual (the
    weights would be infinite).
    """
    x = np.asarray(x_design, dtype=float)
    p = degree + 1
    if x.ndim != 1 or len(x) != len(samples_per_point):
        raise ValueError(f"{len(x)} design points but samples for {len(samples_per_point)}")
    if len(np.unique(x)) != len(x):
        raise ValueError("the design points must be distinct")
    if len(x) < p + 1:
        raise ValueError(f"a degree-{degree} surrogate has {p} coefficients and needs at least {p + 1} design "
                         f"points (one to test its lack of fit), got {len(x)}")
    if log_x and (x <= 0).any():
        raise ValueError("a surrogate in log x needs positive design points")
    samples = [np.asarray(s, dtype=float).ravel() for s in samples_per_point]
    for j, s in enumerate(samples):
        if len(s) < 1:
            raise ValueError(f"design point {j} (x = {x[j]:g}): no simulated value")
        if not np.isfinite(s).all():
            raise ValueError(f"design point {j} (x = {x[j]:g}): the simulated values contain NaN or inf")
    n = np.array([len(s) for s in samples])
    pure_dof = int((n - 1).sum())
    if pure_dof < 1:
        raise ValueError("no design point has two or more seeds: the seed-to-seed spread cannot be told apart "
                         "from the polynomial's lack of fit (replicate at least the baseline)")
    means = np.array([s.mean() for s in samples])
    pure_ss = float(sum(((s - s.mean()) ** 2).sum() for s in samples))
    u = np.log(x) if log_x else x
    center, scale = (u.max() + u.min()) / 2, (u.max() - u.min()) / 2
    design = np.vander((u - center) / scale, p, increasing=True)
    normal = design.T @ (n[:, None] * design)
    beta = np.linalg.solve(normal, design.T @ (n * means))
    lof_dof = len(x) - p
    lof_ss = float(n @ (means - design @ beta) ** 2)
    dof = pure_dof + lof_dof
    residual_var = (pure_ss + lof_ss) / dof
    if residual_var <= (1e-12 * max(1.0, float(np.abs(means).max()))) ** 2:   # zero but for rounding
        raise ValueError("the simulated values have no seed-to-seed spread and lie on the polynomial")
    covariance = residual_var * np.linalg.inv(normal)
    lof_p = float(stats.f.sf((lof_ss / lof_dof) / (pure_ss / pure_dof), lof_dof, pure_dof)) if pure_ss > 0 else math.nan
    return Surrogate(x_design=x, point_means=means, point_n=n, degree=degree, log_x=log_x, center=float(center),
                     scale=float(scale), coefficients=beta, covariance=covariance,
                     pooled_sd=math.sqrt(residual_var), dof=dof, lack_of_fit_p=lof_p)


# --------------------------------------------------------------------------- 2c. fit


def held_in_by_condition(conditions: Sequence[Hashable], held_out: Sequence[Hashable]) -> np.ndarray:
    """(N,) mask, True for measurements held in the fit: those whose condition is not in ``held_out``.

    ``conditions`` one label per measurement (e.g. the rubber fraction); every observable at a
    held-out condition is held out together, so the held-out test predicts a condition the fit never
    saw. Raises when a held-out label matches no measurement or nothing is left in.
    """
    labels = list(conditions)
    missing = [c for c in held_out if c not in labels]
    if missing:
        raise ValueError(f"held-out condition(s) {missing} match no measurement")
    mask = np.array([c not in held_out for c in labels])
    if not mask.any():
        raise ValueError("every measurement is held out: nothing is left to fit")
    return mask


def _grid_predictions(surrogates: Sequence[Surrogate], x) -> tuple[np.ndarray, np.ndarray]:
    """(k, N) means and prediction variances of the N surrogates at the k values ``x``."""
    out = [s.predict(x) for s in surrogates]
    return np.column_stack([m for m, _ in out]), np.column_stack([se for _, se in out]) ** 2


def _chi2(mean, var, y, u, mask) -> np.ndarray:
    """(k,) chi2 of the masked measurements at each row of ``mean``/``var`` (k, N): -2 ln L without
    the Gaussian normalisation (why: module docstring, item 2)."""
    v = var[:, mask] + u[mask] ** 2
    return ((mean[:, mask] - y[mask]) ** 2 / v).sum(axis=1)


def _check_fit_inputs(surrogates, measured, measured_sd, held_in) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    y, u = _measured(measured, measured_sd)
    mask = np.asarray(held_in, dtype=bool)
    if len(surrogates) != len(y) or mask.shape != y.shape:
        raise ValueError(f"{len(y)} measurements, {len(surrogates)} surrogates and a mask of shape {mask.shape}")
    if not mask.any():
        raise ValueError("no measurement is held in the fit")
    return y, u, mask


def _prior_weights(design: Design, grid: np.ndarray) -> np.ndarray:
    """Trapezoid weights of a prior uniform over the range on the design's scale (they sum to 1)."""
    s = design.to_scale(grid)
    w = np.zeros_like(s)
    step = np.diff(s)
    w[:-1] += step / 2
    w[1:] += step / 2
    return w / (s[-1] - s[0])


@dataclass(frozen=True)
class ParameterFit:
    """A candidate's parameter fitted to the held-in measurements.

    ``best`` minimises chi2; [``low``, ``high``] is the ``confidence`` interval (chi2 within
    ``delta_chi2`` of its minimum, ends interpolated between grid points). ``kind``: ``two-sided``,
    ``lower bound`` (the interval reaches the range's top: the data say only x >= low), ``upper bound``,
    or ``unconstrained`` (the whole range). ``connected`` False: the accepted set has gaps (several
    minima) and low/high is its hull. ``chi2_min`` with ``dof`` = held-in - 1 and ``p_value``: how
    well the fitted candidate reproduces the held-in data. ``grid``, ``profile`` (G,) the chi2 profile.
    """

    best: float
    low: float
    high: float
    kind: str
    connected: bool
    confidence: float
    delta_chi2: float
    chi2_min: float
    dof: int
    p_value: float
    held_in: np.ndarray
    grid: np.ndarray
    profile: np.ndarray
    design: Design


def _crossing(s, d, i, j, level) -> float:
    """Scale value where the profile crosses ``level`` between grid indices i (inside) and j."""
    if d[j] == d[i]:
        return float(s[i])
    return float(s[i] + (level - d[i]) * (s[j] - s[i]) / (d[j] - d[i]))


def fit_parameter(surrogates: Sequence[Surrogate], measured, measured_sd, held_in, design: Design, *,
                  confidence: float, grid_points: int = GRID_POINTS) -> ParameterFit:
    """Profile the chi2 of the held-in measurements over the design's range.

    ``surrogates``: one per measurement (N); ``measured``, ``measured_sd``: (N,); ``held_in``: (N,)
    bool; ``confidence``: Thresholds.confidence. The measurement variance and the surrogate's
    prediction variance add in each term (the surrogate's errors are taken as independent between
    measurements: distinct quantities come from distinct fits).
    """
    y, u, mask = _check_fit_inputs(surrogates, measured, measured_sd, held_in)
    grid = design.grid(grid_points)
    mean, var = _grid_predictions(surrogates, grid)
    dev = _chi2(mean, var, y, u, mask)
    k = int(np.argmin(dev))
    delta = float(stats.chi2.ppf(confidence, 1))
    level = dev[k] + delta
    inside = np.flatnonzero(dev <= level)
    first, last = int(inside[0]), int(inside[-1])
    s = design.to_scale(grid)
    lo_s = s[0] if first == 0 else _crossing(s, dev, first, first - 1, level)
    hi_s = s[-1] if last == len(s) - 1 else _crossing(s, dev, last, last + 1, level)
    back = np.exp if design.log else float
    at_low, at_high = first == 0, last == len(s) - 1
    kind = ("unconstrained" if at_low and at_high else "lower bound" if at_high
            else "upper bound" if at_low else "two-sided")
    dof = int(mask.sum()) - 1
    return ParameterFit(best=float(grid[k]), low=float(back(lo_s)), high=float(back(hi_s)), kind=kind,
                        connected=bool(len(inside) == last - first + 1), confidence=float(confidence),
                        delta_chi2=delta, chi2_min=float(dev[k]), dof=dof,
                        p_value=float(stats.chi2.sf(dev[k], dof)) if dof > 0 else math.nan,
                        held_in=mask, grid=grid, profile=dev, design=design)


# --------------------------------------------------------------------------- 2d. evidence


@dataclass(frozen=True)
class Evidence:
    """Bayes factor of a candidate (uniform prior over its range) against the baseline.

    ``log10_bayes`` = log10 [integral L pi dx / L(baseline)]; it is ``log10_max_ratio`` (the best fit's
    likelihood over the baseline's) plus ``log10_occam`` (<= 0: the share of the prior range the data
    allow, the penalty for the extra parameter). ``delta_chi2`` = chi2(baseline) - min chi2.
    ``log10_marginal`` = log10 integral exp(-chi2 / 2) pi dx: the difference of two candidates'
    is the log10 Bayes factor of one against the other on the same measurements.
    """

    log10_bayes: float
    log10_marginal: float
    log10_max_ratio: float
    log10_occam: float
    delta_chi2: float
    prior: str


def evidence(surrogates: Sequence[Surrogate], measured, measured_sd, held_in, design: Design, *,
             grid_points: int = GRID_POINTS) -> Evidence:
    """Bayes factor of the candidate against the baseline on the held-in measurements.

    Arguments as `fit_parameter`. The marginal likelihood is integrated by the trapezoid rule over
    the grid (log-sum-exp). The baseline is the same surrogates at ``design.baseline``, not the
    baseline's own runs: numerator and denominator are then one predictor with one kind of error
    (compared with the runs, the smoother surrogate moved the chi2 of the very same model by 16 on
    a planted misfit of chi2 95, enough to fake evidence). Candidates are compared with each other
    by ``log10_marginal``, in which no candidate's surrogate at the baseline enters.
    """
    y, u, mask = _check_fit_inputs(surrogates, measured, measured_sd, held_in)
    grid = design.grid(grid_points)
    mean, var = _grid_predictions(surrogates, grid)
    dev = _chi2(mean, var, y, u, mask)
    m0, v0 = _grid_predictions(surrogates, [design.baseline])
    dev0 = float(_chi2(m0, v0, y, u, mask)[0])
    w = _prior_weights(design, grid)
    keep = w > 0
    ln10 = math.log(10.0)
    log10_z = float(logsumexp(-dev[keep] / 2 + np.log(w[keep]))) / ln10
    log10_bf = log10_z + dev0 / 2 / ln10
    log10_max = (dev0 - float(dev.min())) / 2 / ln10
    prior = f"uniform in {'log x' if design.log else 'x'} over [{design.low:g}, {design.high:g}]"
    return Evidence(log10_bayes=log10_bf, log10_marginal=log10_z, log10_max_ratio=log10_max,
                    log10_occam=log10_bf - log10_max, delta_chi2=dev0 - float(dev.min()), prior=prior)


# --------------------------------------------------------------------------- 2e. held out


def predictive(surrogates: Sequence[Surrogate], fit: ParameterFit) -> tuple[np.ndarray, np.ndarray]:
    """Posterior predictive mean and standard deviation (N,) of each surrogate's quantity.

    The posterior is L(x) pi(x) on the fit's grid (the held-in data, the evidence's prior); the
    standard deviation adds the parameter's uncertainty to the surrogate's (total variance).
    """
    w = _posterior_weights(fit)
    mean, var = _grid_predictions(surrogates, fit.grid)
    m = w @ mean
    v = w @ (var + mean**2) - m**2
    return m, np.sqrt(np.maximum(v, 0.0))


def _posterior_weights(fit: ParameterFit) -> np.ndarray:
    """Weights (sum 1) of the fit's grid under L(x) pi(x): the held-in data and the evidence's prior."""
    w = _prior_weights(fit.design, fit.grid) * np.exp(-(fit.profile - fit.profile.min()) / 2)
    return w / w.sum()


@dataclass(frozen=True)
class Heldout:
    """Standardised residuals (prediction - measured) / sqrt(u**2 + the surrogate's simulation
    variance) of the held-out measurements (indices ``index``), for the baseline and for the fitted
    candidate; their root mean squares; ``gain`` = rmse_baseline / rmse_fitted (> 1: the candidate
    predicts better). The fitted candidate's prediction is its posterior predictive mean; the
    parameter's spread is not in the denominator, because the RMS of z is not a proper score: a
    prediction from an unconstrained posterior (the prior) would otherwise earn a small z from its
    own vagueness, and a candidate acting on one condition alone would "gain" when that condition
    is held out."""

    index: np.ndarray
    z_baseline: np.ndarray
    z_fitted: np.ndarray
    rmse_baseline: float
    rmse_fitted: float
    gain: float


def heldout_rmse(surrogates: Sequence[Surrogate], measured, measured_sd, fit: ParameterFit) -> Heldout:
    """Predict the measurements the fit held out (``~fit.held_in``), by the baseline and the fit.

    The baseline's prediction is the surrogate at the baseline value (one predictor for both, as in
    `evidence`: a candidate that does not move the held-out quantities then gains 1); the fitted
    candidate's is the posterior predictive mean, with the surrogate's own variance averaged over
    the posterior (not the parameter's spread: see `Heldout`). Raises when nothing was held out.
    """
    y, u = _measured(measured, measured_sd)
    if len(surrogates) != len(y) or fit.held_in.shape != y.shape:
        raise ValueError(f"{len(y)} measurements, {len(surrogates)} surrogates and a fit of {fit.held_in.shape}")
    out = np.flatnonzero(~fit.held_in)
    if len(out) == 0:
        raise ValueError("no measurement was held out of the fit: nothing to predict")
    chosen = [surrogates[i] for i in out]
    m0, v0 = _grid_predictions(chosen, [fit.design.baseline])
    z0 = (m0[0] - y[out]) / np.sqrt(u[out] ** 2 + v0[0])
    w = _posterior_weights(fit)
    mean, var = _grid_predictions(chosen, fit.grid)
    z1 = (w @ mean - y[out]) / np.sqrt(u[out] ** 2 + w @ var)
    r0, r1 = float(np.sqrt(np.mean(z0**2))), float(np.sqrt(np.mean(z1**2)))
    return Heldout(index=out, z_baseline=z0, z_fitted=z1, rmse_baseline=r0, rmse_fitted=r1,
                   gain=r0 / r1 if r1 > 0 else math.inf)


@dataclass(frozen=True)
class CandidateResult:
    """Everything the decision needs of one candidate."""

    name: str
    fit: ParameterFit
    evidence: Evidence
    heldout: Heldout


def cross_validated(surrogates: Sequence[Surrogate], measured, measured_sd, labels, design: Design,
                    confidence: float) -> Heldout | None:
    """Leave-one-condition-out: every measurement predicted by a fit to the other conditions only.

    ``labels`` (N,): each measurement's condition (one simulation setting); the measurements of one
    condition are held out together (`held_in_by_condition`). The RMS and the gain are over all N
    predictions. None when there is one condition: nothing can be held out.
    """
    y, u = _measured(measured, measured_sd)
    distinct = sorted(set(labels))
    if len(distinct) < 2:
        return None
    n = len(y)
    z0, z1 = np.empty(n), np.empty(n)
    for label in distinct:
        held_in = held_in_by_condition(labels, [label])
        fit = fit_parameter(surrogates, y, u, held_in, design, confidence=confidence)
        h = heldout_rmse(surrogates, y, u, fit)
        z0[h.index], z1[h.index] = h.z_baseline, h.z_fitted
    r0, r1 = float(np.sqrt(np.mean(z0**2))), float(np.sqrt(np.mean(z1**2)))
    return Heldout(index=np.arange(n), z_baseline=z0, z_fitted=z1, rmse_baseline=r0, rmse_fitted=r1,
                   gain=r0 / r1 if r1 > 0 else math.inf)


def assess_candidate(name: str, surrogates: Sequence[Surrogate], measured, measured_sd, labels, design: Design,
                     thresholds: Thresholds) -> CandidateResult:
    """One candidate as the workflow judges it: the parameter and the evidence from every
    measurement; the held-out prediction leave-one-condition-out (`cross_validated`; ``labels``:
    each measurement's condition). With one condition there is nothing to hold out: the held-out
    fields are NaN and the candidate cannot be named."""
    y, u = _measured(measured, measured_sd)
    every = np.ones(len(y), dtype=bool)
    fit = fit_parameter(surrogates, y, u, every, design, confidence=thresholds.confidence)
    ev = evidence(surrogates, y, u, every, design)
    held = cross_validated(surrogates, y, u, labels, design, thresholds.confidence)
    if held is None:
        nan = np.full(len(y), np.nan)
        held = Heldout(np.arange(len(y)), nan, nan.copy(), math.nan, math.nan, math.nan)
    return CandidateResult(name=name, fit=fit, evidence=ev, heldout=held)


# --------------------------------------------------------------------------- 3. named cause


@dataclass(frozen=True)
class CandidateVerdict:
    """One candidate against the thresholds: decisive evidence, better held-out predictions."""

    name: str
    log10_bayes: float
    log10_marginal: float
    heldout_gain: float
    decisive: bool
    predicts: bool

    @property
    def eligible(self) -> bool:
        return self.decisive and self.predicts


@dataclass(frozen=True)
class Decision:
    """The named cause (None when there is none) and why.

    ``reason``: NAMED, NO_DISCREPANCY, NOT_EXPLAINED or NOT_SEPARATED. ``verdicts`` every candidate,
    by decreasing marginal likelihood; ``runner_up`` the second eligible candidate (None if fewer than
    two) and ``log10_margin`` the named (or leading) candidate's log10 Bayes factor over it (the
    difference of their ``log10_marginal``).
    """

    named_cause: str | None
    reason: str
    baseline_chi2: float
    baseline_dof: int
    baseline_p: float
    verdicts: tuple[CandidateVerdict, ...] = field(default=())
    runner_up: str | None = None
    log10_margin: float = math.nan


def name_cause(baseline: Residuals, candidates: Sequence[CandidateResult], thresholds: Thresholds) -> Decision:
    """The best candidate when its evidence is decisive and it predicts the held-out data better.

    Reasons for none: the baseline's chi-square p-value is at or above ``discrepancy_p`` (no
    significant discrepancy: nothing to explain, whatever the candidates' evidence); no candidate
    both decisive and at least ``min_heldout_gain`` better on the held-out measurements (not
    explained by any candidate); two such candidates whose Bayes factor against each other (the
    difference of their marginal likelihoods) is below ``decisive_log10_bayes`` (candidates not
    separated).
    """
    verdicts = tuple(sorted((CandidateVerdict(
        name=c.name, log10_bayes=c.evidence.log10_bayes, log10_marginal=c.evidence.log10_marginal,
        heldout_gain=c.heldout.gain, decisive=c.evidence.log10_bayes >= thresholds.decisive_log10_bayes,
        predicts=c.heldout.gain >= thresholds.min_heldout_gain) for c in candidates),
        key=lambda v: -v.log10_marginal))
    base = dict(baseline_chi2=baseline.chi2, baseline_dof=baseline.dof, baseline_p=baseline.p_value, verdicts=verdicts)
    if baseline.p_value >= thresholds.discrepancy_p:
        return Decision(named_cause=None, reason=NO_DISCREPANCY, **base)
    eligible = [v for v in verdicts if v.eligible]
    if not eligible:
        return Decision(named_cause=None, reason=NOT_EXPLAINED, **base)
    if len(eligible) == 1:
        return Decision(named_cause=eligible[0].name, reason=NAMED, **base)
    best, second = eligible[0], eligible[1]
    margin = best.log10_marginal - second.log10_marginal
    if margin < thresholds.decisive_log10_bayes:
        return Decision(named_cause=None, reason=NOT_SEPARATED, runner_up=second.name, log10_margin=margin, **base)
    return Decision(named_cause=best.name, reason=NAMED, runner_up=second.name, log10_margin=margin, **base)


# --------------------------------------------------------------------------- 4. next measurement


@dataclass(frozen=True)
class Proposal:
    """A measurement that would separate two candidates: ``separation`` = |mean_a - mean_b| /
    sqrt(noise**2 + sd_a**2 + sd_b**2), in units of the combined noise."""

    condition: Hashable
    separation: float
    mean_a: float
    mean_b: float
    sd_a: float
    sd_b: float
    noise: float


def next_measurement(predictions: Mapping[str, tuple], possible_conditions: Sequence[Hashable], noise,
                     leading: tuple[str, str] | None = None) -> tuple[tuple[str, str], list[Proposal]]:
    """Rank the possible measurements by how far they would separate the two leading candidates.

    ``predictions``: candidate name -> (means, sds), each (K,) over ``possible_conditions`` (K labels):
    a candidate's prediction at its fitted parameter (`predictive`, or `Surrogate.predict` at the best
    value); the baseline may be one entry. ``noise``: the measurement's expected standard uncertainty,
    scalar or (K,). ``leading``: the two to separate; by default the first two entries of
    ``predictions`` (give them in decreasing evidence). Returns the pair and the proposals, largest
    separation first.
    """
    if leading is None:
        if len(predictions) < 2:
            raise ValueError("separating candidates needs at least two of them")
        leading = tuple(list(predictions)[:2])
    a, b = leading
    k = len(possible_conditions)
    ma, sa = (np.broadcast_to(np.asarray(v, dtype=float), (k,)) for v in predictions[a])
    mb, sb = (np.broadcast_to(np.asarray(v, dtype=float), (k,)) for v in predictions[b])
    e = np.broadcast_to(np.asarray(noise, dtype=float), (k,))
    if (e <= 0).any():
        raise ValueError("the measurement noise must be positive")
    sep = np.abs(ma - mb) / np.sqrt(e**2 + sa**2 + sb**2)
    proposals = [Proposal(condition=possible_conditions[i], separation=float(sep[i]), mean_a=float(ma[i]),
                          mean_b=float(mb[i]), sd_a=float(sa[i]), sd_b=float(sb[i]), noise=float(e[i]))
                 for i in np.argsort(-sep, kind="stable")]
    return (a, b), proposals


# --------------------------------------------------------------------------- 5. two candidates together


@dataclass(frozen=True)
class PairFit:
    """Two candidates at once under the additive model (`fit_pair`).

    ``names`` the two; ``best`` the grid point of least chi2; ``intervals`` each parameter's
    ``confidence`` interval from its profile (chi2 minimised over the other parameter, within the
    chi2_1 quantile of the minimum; ends interpolated); ``chi2_min`` with ``dof`` = measurements - 2
    and ``p_value``; ``chi2_baseline`` the additive model at both baselines; ``log10_bayes`` the
    Bayes factor of the pair against the baseline (uniform priors over both ranges, as `evidence`);
    ``log10_marginal`` its marginal likelihood; ``prediction``, ``prediction_sd`` (N,) at ``best``;
    ``heldout`` the leave-one-condition-out prediction (None with one condition).
    """

    names: tuple[str, str]
    best: tuple[float, float]
    intervals: tuple[tuple[float, float], tuple[float, float]]
    chi2_min: float
    dof: int
    p_value: float
    chi2_baseline: float
    log10_bayes: float
    log10_marginal: float
    prediction: np.ndarray
    prediction_sd: np.ndarray
    heldout: Heldout | None


def pair_predictions(surrogates_a: Sequence[Surrogate], design_a: Design, x_a,
                     surrogates_b: Sequence[Surrogate], design_b: Design, x_b) -> tuple[np.ndarray, np.ndarray]:
    """Means and variances (Ka, Kb, N) of the additive model at every (x_a, x_b).

    The model: f(x_a, x_b) = f_a(x_a) + [f_b(x_b) - f_b(b0)]: candidate a's surrogate, which
    carries the baseline's level, plus b's effect from its own baseline b0. The variance is a's
    prediction variance plus that of b's effect (`Surrogate.effect`: zero at b0, so at b's baseline
    the pair is candidate a alone, mean and variance; the two designs' errors are independent).
    The hypothesis is that the effects add: `tests/test_diagnosis_statistics.py` checks the
    arithmetic, and `python -m post.diagnosis_pair --check` runs the DEM at the fitted pair to test
    it."""
    ma, va = _grid_predictions(surrogates_a, np.atleast_1d(x_a))
    effects = [s.effect(np.atleast_1d(x_b), design_b.baseline) for s in surrogates_b]
    db = np.column_stack([m for m, _ in effects])
    vb = np.column_stack([se for _, se in effects]) ** 2
    return ma[:, None, :] + db[None, :, :], va[:, None, :] + vb[None, :, :]


def pair_predictive(surrogates_a: Sequence[Surrogate], design_a: Design, surrogates_b: Sequence[Surrogate],
                    design_b: Design, measured, measured_sd, new_a: Sequence[Surrogate], new_b: Sequence[Surrogate],
                    grid_points: int = 201) -> tuple[np.ndarray, np.ndarray]:
    """The pair's posterior predictive mean and sd (K,) of K new quantities (a proposed measurement).

    The posterior is `fit_pair`'s over both parameters (uniform priors, every measurement held in:
    ``surrogates_a``, ``surrogates_b`` (N) against ``measured``, ``measured_sd``); ``new_a``, ``new_b``
    are each candidate's surrogates of the new quantities (K, the same order), from their designs'
    runs at the new condition. The sd adds both parameters' spread to the surrogates' error, as
    `predictive` does for one candidate.
    """
    y, u = _measured(measured, measured_sd)
    if len(new_a) != len(new_b):
        raise ValueError(f"{len(new_a)} and {len(new_b)} surrogates of the new quantities")
    ga, gb, _, _, dev, weights = _pair_map(surrogates_a, design_a, surrogates_b, design_b, y, u,
                                           np.ones(len(y), dtype=bool), grid_points)
    post = weights * np.exp(-(dev - dev.min()) / 2)
    post /= post.sum()
    mean, var = pair_predictions(new_a, design_a, ga, new_b, design_b, gb)
    m = np.tensordot(post, mean, axes=([0, 1], [0, 1]))
    v = np.tensordot(post, var + mean**2, axes=([0, 1], [0, 1])) - m**2
    return m, np.sqrt(np.maximum(v, 0.0))


def _profile_interval(grid: np.ndarray, design: Design, profile: np.ndarray, level: float) -> tuple[float, float]:
    s = design.to_scale(grid)
    inside = np.flatnonzero(profile <= level)
    first, last = int(inside[0]), int(inside[-1])
    lo = s[0] if first == 0 else _crossing(s, profile, first, first - 1, level)
    hi = s[-1] if last == len(s) - 1 else _crossing(s, profile, last, last + 1, level)
    back = np.exp if design.log else float
    return float(back(lo)), float(back(hi))


def _pair_map(surrogates_a, design_a, surrogates_b, design_b, y, u, mask, grid_points):
    ga, gb = design_a.grid(grid_points), design_b.grid(grid_points)
    mean, var = pair_predictions(surrogates_a, design_a, ga, surrogates_b, design_b, gb)
    v = var[..., mask] + u[mask] ** 2
    dev = ((mean[..., mask] - y[mask]) ** 2 / v).sum(axis=-1)
    weights = _prior_weights(design_a, ga)[:, None] * _prior_weights(design_b, gb)[None, :]
    return ga, gb, mean, var, dev, weights


def fit_pair(names: tuple[str, str], surrogates_a: Sequence[Surrogate], design_a: Design,
             surrogates_b: Sequence[Surrogate], design_b: Design, measured, measured_sd, labels, *,
             confidence: float, grid_points: int = 201) -> PairFit:
    """Both candidates fitted together under the additive model (`pair_predictions`).

    ``surrogates_a``, ``surrogates_b``: each candidate's surrogates, one per measurement (N); the
    measured values, uncertainties and condition ``labels`` (N,) as in `assess_candidate`. The fit,
    the Bayes factor and the leave-one-condition-out prediction are those of one candidate on a
    grid of ``grid_points`` per parameter. Refuses fewer than 3 measurements (two parameters leave
    no degree of freedom).
    """
    y, u = _measured(measured, measured_sd)
    n = len(y)
    if len(surrogates_a) != n or len(surrogates_b) != n or len(labels) != n:
        raise ValueError(f"{n} measurements, {len(surrogates_a)} and {len(surrogates_b)} surrogates, {len(labels)} labels")
    if n < 3:
        raise ValueError(f"two parameters fitted to {n} measurements leave no degree of freedom")
    every = np.ones(n, dtype=bool)
    ga, gb, mean, var, dev, weights = _pair_map(surrogates_a, design_a, surrogates_b, design_b, y, u, every, grid_points)
    i, j = np.unravel_index(int(np.argmin(dev)), dev.shape)
    level = float(dev[i, j]) + float(stats.chi2.ppf(confidence, 1))
    intervals = (_profile_interval(ga, design_a, dev.min(axis=1), level),
                 _profile_interval(gb, design_b, dev.min(axis=0), level))
    m0, v0 = pair_predictions(surrogates_a, design_a, [design_a.baseline], surrogates_b, design_b, [design_b.baseline])
    dev0 = float(((m0[0, 0] - y) ** 2 / (v0[0, 0] + u**2)).sum())
    keep = weights > 0
    ln10 = math.log(10.0)
    log10_z = float(logsumexp(-dev[keep] / 2 + np.log(weights[keep]))) / ln10
    dof = n - 2
    chi2_min = float(dev[i, j])

    held = None
    distinct = sorted(set(labels))
    if len(distinct) >= 2:
        z0, z1 = np.empty(n), np.empty(n)
        for label in distinct:
            mask = held_in_by_condition(labels, [label])
            _, _, mean_k, var_k, dev_k, w_k = _pair_map(surrogates_a, design_a, surrogates_b, design_b, y, u, mask,
                                                        grid_points)
            post = w_k * np.exp(-(dev_k - dev_k.min()) / 2)
            post /= post.sum()
            out = np.flatnonzero(~mask)
            z0[out] = (m0[0, 0, out] - y[out]) / np.sqrt(u[out] ** 2 + v0[0, 0, out])
            pm = np.tensordot(post, mean_k[..., out], axes=([0, 1], [0, 1]))
            pv = np.tensordot(post, var_k[..., out], axes=([0, 1], [0, 1]))
            z1[out] = (pm - y[out]) / np.sqrt(u[out] ** 2 + pv)
        r0, r1 = float(np.sqrt(np.mean(z0**2))), float(np.sqrt(np.mean(z1**2)))
        held = Heldout(index=np.arange(n), z_baseline=z0, z_fitted=z1, rmse_baseline=r0, rmse_fitted=r1,
                       gain=r0 / r1 if r1 > 0 else math.inf)
    return PairFit(names=tuple(names), best=(float(ga[i]), float(gb[j])), intervals=intervals, chi2_min=chi2_min,
                   dof=dof, p_value=float(stats.chi2.sf(chi2_min, dof)) if dof > 0 else math.nan,
                   chi2_baseline=dev0, log10_bayes=log10_z + dev0 / 2 / ln10, log10_marginal=log10_z,
                   prediction=mean[i, j].copy(), prediction_sd=np.sqrt(var[i, j]), heldout=held)
