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
     scatter about it against the within-point spread). A quantity whose deck the candidate does
     not change (`post.diagnosis_study.unchanged_settings`) has the baseline's constant instead
     (`constant_surrogate`): its spaced points repeat the baseline's runs.
   * Likelihood (`likelihood`, `Likelihood`): measurement i at parameter x is y_i = f_i(x) + e_i + d_i,
     e ~ N(0, U + S(x)) with U = diag(u**2) and S(x) the surrogates' prediction covariance (their
     standard errors, correlated where two quantities are read off the same heaps: the pooled
     residual correlation of the design's runs, `pooled_correlation`; independent across settings
     and where a setting's runs give no positive-definite estimate), and d ~ N(0, tau**2 U) a model
     discrepancy in noise units. -2 ln L is the normalised Gaussian's, ln det included: the
     surrogate's uncertainty is marginalised (added to the covariance and paid for in the
     determinant), not divided in, so a candidate gains nothing where its surrogate is least
     certain (the range's ends). Gaussian, not Student t: the measurement uncertainties are stated
     standard uncertainties, and the heavier tails a misfit needs are the discrepancy's to carry.
   * The discrepancy tau is the one that maximises the candidate's marginal likelihood over its
     prior (type II maximum likelihood on a grid, `TAU_GRID`). A candidate that removes the misfit
     has tau = 0 and is judged as the noise allows; one that removes little of it keeps a large
     tau, which damps what its surrogate's seed noise can fake under a large misfit (an idle
     candidate on the paper-like layout of tests/test_diagnosis_calibration.py: decisive in 0 of
     300 draws, median log10 BF -0.01; the previous rule, unnormalised and without tau, gave it
     decisive evidence in 92 of the same 300, median 0.63: benchmarks/idle_candidate_rules.py).
   * Fit (`fit_parameter`): the profile of -2 ln L at that tau over a fine grid of the range; the
     interval at ``confidence`` is where it is within the chi2_1 quantile (3.84 for 95 %) of its
     minimum, one-sided when it reaches an end of the range. A candidate that fits badly gets a
     wider interval (its tau), not a false precision: coverage is tested with a discrepancy no
     candidate has (tests/test_diagnosis_calibration.py). Whether the candidate fits at all is the
     generalised chi-square r' (U + S)^-1 r at its best fit without discrepancy, on held-in - 1
     degrees of freedom, against the gate the baseline failed (``rejected``).
   * Evidence (`evidence`): the Bayes factor of the candidate against the baseline at the fitted
     tau, BF = integral L(x) pi(x) dx / L(x_0), pi uniform over the range (on the design's scale),
     x_0 the baseline value through the same surrogates; reported as log10 BF. The Bayes factor
     penalises the extra parameter by its prior range. Candidates are compared by their marginal
     likelihoods (``log10_marginal``, normalised, so comparable on the same measurements).
   * Held-out prediction (`cross_validated`): each condition held out in turn, predicted from the
     fit to the others. Reported: the RMS of standardised residuals of baseline and fitted
     candidate and their ratio (the gain; the parameter's spread is not in these denominators, as
     the RMS of z is no proper score), and, per condition, the proper scores: the log10
     predictive density ratio (the parameter's spread included), the chi-square p-value of the
     condition's measurements under the predictive distribution, and the posterior sd of the
     parameter from the others over its prior sd (1: the others say nothing; the prediction is the
     prior's, and its quality would be the range's, not the data's).

3. The named cause (`name_cause`, `RULES`): none when the baseline's chi-square p-value is at or
   above ``discrepancy_p``. Otherwise the leading candidate (largest marginal likelihood) is named
   only if it meets every rule: it fits (not rejected by the gate the baseline failed: else
   MISSPECIFIED, "the best candidate does not fit either"); its evidence is decisive (log10 BF >=
   ``decisive_log10_bayes``); it is testable (it moves some condition, and each condition it moves
   is predicted from the others with a posterior sd at most ``max_prior_sd_ratio`` of the
   prior's: else NOT_TESTABLE, "consistent but not testable with these data"); it predicts every
   held-out condition (p >= ``discrepancy_p``) and gains at least ``min_heldout_gain`` (else
   NOT_PREDICTED); and it beats every other candidate with decisive evidence by at least
   ``decisive_log10_bayes`` in marginal likelihood (else NOT_SEPARATED: `next_measurement` says
   what would separate them). The thresholds are stated once, in decks/diagnosis.yaml
   (`load_thresholds`); each rule is shown to be needed by a test that names with it removed.

5. Two candidates together (`fit_pair`, `python -m post.diagnosis_pair`): when two candidates each
   remove a different part of the misfit, the pair's prediction is the first's surrogate plus the
   second's effect from its own baseline (`pair_predictions`; additivity is a hypothesis, tested by
   DEM runs at the fitted pair), fitted, weighed and held out as one candidate is, on a 2-d grid.
   The second's effect carries its estimation variance, which is largest far from its baseline; the
   normalised likelihood charges for it, so a second candidate that moves nothing leaves the
   pair's marginal likelihood the first's alone to within a tenth of a log10 unit (measured,
   tests/test_diagnosis_statistics.py).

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
    "NO_DISCREPANCY", "NOT_EXPLAINED", "NOT_SEPARATED", "NAMED", "SIZE_ARTEFACT", "HEAP_TOO_SMALL", "SIZE_NOT_SEPARATED", "MISSPECIFIED", "NOT_TESTABLE",
    "NOT_PREDICTED", "RULES", "size_artefact", "likelihood", "Likelihood", "moves", "verdict_of",
    "Thresholds", "load_thresholds",
    "Discrepancy", "Residuals", "residuals",
    "Design", "design_points", "Surrogate", "fit_surrogate", "constant_surrogate", "DesignHoldout", "design_holdout",
    "PooledCorrelation", "pooled_correlation",
    "held_in_by_condition", "ParameterFit", "fit_parameter", "Evidence", "evidence",
    "predictive", "Heldout", "cross_validated", "CandidateResult", "assess_candidate",
    "CandidateVerdict", "Decision", "name_cause", "Proposal", "next_measurement",
    "PairFit", "pair_predictions", "fit_pair", "pair_predictive",
]

NO_DISCREPANCY = "no significant discrepancy"
NOT_EXPLAINED = "not explained by any candidate"
NOT_SEPARATED = "candidates not separated"
#: The baseline's discrepancy is not significant at the larger heaps of the size check: a finite-size
#: artefact of the diagnosis scale, not missing physics (post.diagnosis_study).
SIZE_ARTEFACT = "discrepancy not significant at the larger heaps (finite heap size)"
#: Measured by the size series (post.finite_size): the baseline fits once its heaps are the measured ones' size.
HEAP_TOO_SMALL = "the simulated heap is too small"
#: The size series moves the misfit towards the measurements, but the measured heaps' size lies beyond
#: what the series supports (``max_extrapolation_spans``): heap size and missing physics are not told apart.
SIZE_NOT_SEPARATED = "finite heap size not separated: the measured heaps lie beyond the size series"
NAMED = "decisive evidence and better held-out predictions"
#: The leading candidate is itself rejected by the gate the baseline failed: no candidate fits.
MISSPECIFIED = "the best candidate does not fit either"
#: The leading candidate moves no condition the others inform: its held-out prediction would be its prior's.
NOT_TESTABLE = "consistent but not testable with these data"
#: The leading candidate's fit to the other conditions mispredicts a held-out one, or gains too little.
NOT_PREDICTED = "held-out conditions not predicted"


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
#: Grid of the leave-one-condition-out fits, whose posteriors only predict (0.25 % of the range per step).
CV_GRID_POINTS = 401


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
    max_prior_sd_ratio: float
    max_extrapolation_spans: float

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


def residuals(measured_values, measured_sd, sim_samples_per_measurement: Sequence, *, flag_z: float,
              correlation=None) -> Residuals:
    """Standardised residuals of the baseline and their chi-square.

    ``measured_values``, ``measured_sd``: (N,) values and standard uncertainties (same unit);
    ``sim_samples_per_measurement``: N one-dimensional arrays, the baseline's per-seed values at each
    measurement's conditions (lengths may differ); ``flag_z``: Thresholds.flag_z; ``correlation``
    (N, N): of the simulated means' errors (observables of the same heaps; None: independent), which
    makes ``chi2`` the joint r' (U + S)^-1 r (each z stays the measurement's own). Raises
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
    if correlation is None:
        chi2 = float(z @ z)
    else:   # the joint chi-square: observables of one heap share its seed noise
        rho = _check_correlation(correlation, len(y))
        cov = np.diag(u**2) + rho * np.outer(se, se)
        r = mean - y
        chi2 = float(r @ np.linalg.solve(cov, r))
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

    @property
    def baseline_index(self) -> int:
        """Index into ``points`` of the baseline (the point nearest it: the design includes it)."""
        return int(np.argmin(np.abs(np.asarray(self.points, dtype=float) - self.baseline)))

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


def constant_surrogate(x_design, values, *, log_x: bool = False) -> Surrogate:
    """The surrogate of a measured quantity that a candidate leaves unchanged: its runs' decks are
    the same at every design point (`post.diagnosis_study.unchanged_settings`), so the spaced points
    repeat runs of the baseline and hold no information about x.

    ``x_design``: (J,) the design's points (kept, so predictions span the same range);
    ``values``: the baseline's per-seed values, every distinct run once. A polynomial through the
    repeated runs would bend through the seed subset the spaced points happen to hold and count
    their degrees of freedom twice; this is the constant mean, standard error s / sqrt(n), the seed
    sd s with n - 1 degrees of freedom, an effect of exactly zero at every x and no lack of fit to
    test (NaN). Refuses fewer than two values (no seed spread), NaN and a zero spread, as
    `fit_surrogate` does.
    """
    x = np.asarray(x_design, dtype=float)
    v = np.asarray(values, dtype=float).ravel()
    if len(v) < 2:
        raise ValueError(f"an unchanged quantity needs at least two baseline seeds for its seed spread, got {len(v)}")
    if not np.isfinite(v).all():
        raise ValueError("the baseline's values contain NaN or inf")
    if log_x and (x <= 0).any():
        raise ValueError("a surrogate in log x needs positive design points")
    sd = float(v.std(ddof=1))
    if sd <= 1e-12 * max(1.0, float(np.abs(v).max())):
        raise ValueError("the baseline's seeds agree exactly: no seed-to-seed spread")
    u = np.log(x) if log_x else x
    center, scale = (u.max() + u.min()) / 2, max((u.max() - u.min()) / 2, 1e-300)
    return Surrogate(x_design=x, point_means=np.array([v.mean()]), point_n=np.array([len(v)]), degree=0,
                     log_x=log_x, center=float(center), scale=float(scale), coefficients=np.array([v.mean()]),
                     covariance=np.array([[sd**2 / len(v)]]), pooled_sd=sd, dof=len(v) - 1, lack_of_fit_p=math.nan)


@dataclass(frozen=True)
class DesignHoldout:
    """Each design point predicted by the surrogate fitted to the other points (`design_holdout`).

    ``x_design`` (J,) the design's points; ``z`` (J,) the held-out point's mean minus the reduced
    fit's prediction there, over the standard error of that difference (the prediction's and the
    point mean's, s / sqrt(n), s the reduced fit's pooled sd); ``dof`` (J,) the reduced fit's degrees
    of freedom; ``p`` (J,) two-sided, from Student's t. NaN (dof 0) where the other points cannot
    be fitted. ``p_bonferroni`` the smallest p times the points tested (at most 1).
    """

    x_design: np.ndarray
    z: np.ndarray
    dof: np.ndarray
    p: np.ndarray
    p_bonferroni: float


def design_holdout(x_design, samples_per_point: Sequence, *, degree: int = 2, log_x: bool = False) -> DesignHoldout:
    """Leave-one-design-point-out check of a polynomial surrogate (`fit_surrogate`'s arguments).

    The lack-of-fit F test asks whether the point means scatter about the polynomial more than the
    seeds do; this asks whether the polynomial through the other points predicts each point, the
    range's ends included (an extrapolation by one spacing), which is where a response that bends
    away from a quadratic shows first. Under a correct polynomial and Gaussian seed noise each z is
    exactly Student-t with the reduced fit's dof (the held-out values are independent of that fit).
    Refuses a design that leaves no point out with a fit (fewer than degree + 3 points, or a
    single replicated point: removing it leaves no pure error).
    """
    x = np.asarray(x_design, dtype=float)
    if len(x) != len(samples_per_point):
        raise ValueError(f"{len(x)} design points but samples for {len(samples_per_point)}")
    if len(x) < degree + 3:
        raise ValueError(f"a degree-{degree} surrogate needs at least {degree + 3} design points to hold one out "
                         f"and still test its fit, got {len(x)}")
    z, dof, p = np.full(len(x), math.nan), np.zeros(len(x), dtype=int), np.full(len(x), math.nan)
    for j in range(len(x)):
        keep = [k for k in range(len(x)) if k != j]
        try:
            reduced = fit_surrogate(x[keep], [samples_per_point[k] for k in keep], degree=degree, log_x=log_x)
        except ValueError:
            continue
        held = np.asarray(samples_per_point[j], dtype=float).ravel()
        mean, se = reduced.predict([x[j]])
        se_diff = math.hypot(float(se[0]), reduced.pooled_sd / math.sqrt(len(held)))
        z[j] = (held.mean() - float(mean[0])) / se_diff
        dof[j] = reduced.dof
        p[j] = 2.0 * float(stats.t.sf(abs(z[j]), reduced.dof))
    tested = np.isfinite(p)
    if not tested.any():
        raise ValueError("no design point can be held out: the other points leave no seed spread to fit with "
                         "(replicate more than one point)")
    return DesignHoldout(x_design=x, z=z, dof=dof, p=p,
                         p_bonferroni=min(1.0, float(np.nanmin(p)) * int(tested.sum())))


@dataclass(frozen=True)
class PooledCorrelation:
    """The correlation (N, N) of the surrogates' errors, and how each group of it was estimated.

    ``notes``: one line per setting with more than one measurement: the measurements, the residual
    degrees of freedom and whether the estimate was used or the group fell back to independence."""

    matrix: np.ndarray
    notes: tuple[str, ...]


def pooled_correlation(x_design, values_per_measurement: Sequence[Sequence], surrogates: Sequence[Surrogate],
                       labels: Sequence[Hashable]) -> PooledCorrelation:
    """Correlation of the surrogates' errors, from the design's replicate runs.

    Measurements with the same label (one simulation setting: observables of the same heaps) share
    their runs' seed noise, so their surrogates' errors correlate as those runs do: the estimator is
    the pooled residual cross-product, sum over every run of r_i r_j / (runs - coefficients), r the
    run's value minus its surrogate's mean at its design point (the same residuals whose squares
    give each surrogate's ``pooled_sd``), divided by the two pooled sds. ``values_per_measurement``:
    N lists of per-point per-seed arrays, in the same seed order within a setting (as the design
    runs them). Measurements of different settings are independent (different runs). A group falls
    back to independence, said in ``notes``, when its runs do not pair up (different seed counts),
    when it has fewer residual degrees of freedom than measurements + 1 (no positive-definite
    estimate), or when the estimate is not positive definite."""
    x = np.asarray(x_design, dtype=float)
    n = len(surrogates)
    rho = np.eye(n)
    notes = []
    groups: dict = {}
    for i, label in enumerate(labels):
        groups.setdefault(label, []).append(i)
    for label, idx in groups.items():
        if len(idx) < 2:
            continue
        shapes = {tuple(len(np.ravel(v)) for v in values_per_measurement[i]) for i in idx}
        if len(shapes) != 1:
            notes.append(f"{label}: runs do not pair up across its measurements: independent")
            continue
        res = []
        for i in idx:
            mean, _ = surrogates[i].predict(x)
            res.append(np.concatenate([np.ravel(v) - m for v, m in zip(values_per_measurement[i], mean)]))
        r = np.array(res)
        dof = r.shape[1] - (surrogates[idx[0]].degree + 1)
        if dof < len(idx) + 1:
            notes.append(f"{label}: {dof} residual degrees of freedom for {len(idx)} measurements: independent")
            continue
        c = r @ r.T / dof
        sd = np.sqrt(np.diag(c))
        if (sd <= 0).any():
            notes.append(f"{label}: a measurement without seed spread: independent")
            continue
        block = c / np.outer(sd, sd)
        if np.linalg.eigvalsh(block).min() <= 1e-9:
            notes.append(f"{label}: the estimate is not positive definite: independent")
            continue
        rho[np.ix_(idx, idx)] = block
        notes.append(f"{label}: pooled from {r.shape[1]} runs, {dof} degrees of freedom; "
                     + ", ".join(f"rho({a},{b}) = {block[a, b]:+.2f}" for a in range(len(idx)) for b in range(a + 1, len(idx))))
    return PooledCorrelation(matrix=rho, notes=tuple(notes))


# --------------------------------------------------------------------------- 2c. likelihood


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


#: Model discrepancy, in units of each measurement's standard uncertainty: tau = 0 (none) and a
#: log-spaced grid up to 100 noise units (the paper's circle is 7 noise units off the baseline).
TAU_GRID = np.concatenate([[0.0], np.geomspace(0.05, 100.0, 96)])
_LN2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True)
class _Checked:
    """A correlation matrix already validated (`_check_correlation`), passed on within one assessment."""

    matrix: np.ndarray


def _check_correlation(correlation, n: int) -> np.ndarray:
    if correlation is None:
        return np.eye(n)
    r = np.asarray(correlation, dtype=float)
    if r.shape != (n, n) or not np.allclose(r, r.T) or not np.allclose(np.diag(r), 1.0):
        raise ValueError(f"the surrogates' correlation must be a symmetric ({n}, {n}) matrix with unit diagonal")
    if np.linalg.eigvalsh(r).min() < -1e-9:
        raise ValueError("the surrogates' correlation matrix is not positive semi-definite")
    return r


@dataclass(frozen=True)
class Likelihood:
    """The Gaussian likelihood of the held-in measurements at every grid point (`likelihood`).

    The model of measurement i at parameter x: y_i = f_i(x) + e_i + d_i, f_i the surrogate's mean,
    e ~ N(0, U + S(x)) with U = diag(u**2) the measurements' variance and S(x) the surrogates'
    prediction covariance (S_ij = rho_ij se_i(x) se_j(x): quantities read off the same heaps share
    the seed noise of the design, with the pooled correlation rho; others are independent), and d a
    model discrepancy d ~ N(0, tau**2 U), tau in noise units (none: tau = 0). Whitened by U, the
    covariance is (1 + tau**2) I + B(x); with B's eigenvalues ``lam`` (K, n) and the squared
    projections ``w`` (K, n) of the whitened residual on its eigenvectors, -2 ln L (normalisation
    included: ln det and 2 pi) at any tau is a sum (`dev`). ``n`` measurements held in.
    """

    lam: np.ndarray
    w: np.ndarray
    const: float
    n: int

    def dev(self, tau, rows=slice(None)) -> np.ndarray:
        """(K', T) -2 ln L at the grid points ``rows`` and each discrepancy in ``tau`` (noise units)."""
        lam, w = self.lam[rows], self.w[rows]
        a = 1.0 + np.atleast_1d(np.asarray(tau, dtype=float)) ** 2
        if lam.size * len(a) <= 2_000_000:
            d = lam[:, None, :] + a[None, :, None]
            return (w[:, None, :] / d).sum(axis=-1) + np.log(d).sum(axis=-1) + self.const
        out = np.empty((len(lam), len(a)))
        for t, a_t in enumerate(a):   # one discrepancy at a time: memory K x n, not K x T x n
            d = lam + a_t
            out[:, t] = (w / d).sum(axis=-1) + np.log(d).sum(axis=-1) + self.const
        return out

    @property
    def quad0(self) -> np.ndarray:
        """(K,) the generalised chi-square r' (U + S)^-1 r without discrepancy."""
        return (self.w / (self.lam + 1.0)).sum(axis=-1)

    @property
    def dev0(self) -> np.ndarray:
        """(K,) -2 ln L without discrepancy."""
        return self.dev(0.0)[:, 0]


def likelihood(mean, var, y, u, mask, correlation=None) -> Likelihood:
    """`Likelihood` of predictions ``mean``, ``var`` (K, N) against ``y``, ``u`` (N,) over ``mask``."""
    return _likelihood(mean, var, y, u, mask, _check_correlation(correlation, len(y)))


def _likelihood(mean, var, y, u, mask, rho_all: np.ndarray) -> Likelihood:
    idx = np.flatnonzero(mask)
    r = (mean[:, idx] - y[idx]) / u[idx]
    se = np.sqrt(np.maximum(var[:, idx], 0.0)) / u[idx]
    rho = rho_all[np.ix_(idx, idx)]
    const = 2.0 * float(np.log(u[idx]).sum()) + len(idx) * _LN2PI
    if not (rho - np.diag(np.diag(rho))).any():   # independent errors: B is diagonal
        return Likelihood(lam=se**2, w=r**2, const=const, n=len(idx))
    b = rho[None, :, :] * se[:, :, None] * se[:, None, :]
    lam, q = np.linalg.eigh(b)
    w = np.einsum("gki,gk->gi", q, r) ** 2
    return Likelihood(lam=np.maximum(lam, 0.0), w=w, const=const, n=len(idx))


#: Every how many grid points the discrepancy is chosen on (its marginal likelihood is smooth in x).
TAU_STRIDE = 10


def _best_tau(lik: Likelihood, weights: np.ndarray) -> tuple[float, float]:
    """The discrepancy (in `TAU_GRID`) of largest marginal likelihood integral L(x, tau) pi(x) dx,
    chosen on every `TAU_STRIDE`-th grid point (prior weights summed onto them); (tau, ln marginal
    there)."""
    k = len(weights)
    rows = np.arange(0, k, TAU_STRIDE)
    coarse = np.add.reduceat(weights, rows)
    keep = coarse > 0
    log_m = logsumexp(-lik.dev(TAU_GRID, rows[keep]) / 2 + np.log(coarse[keep])[:, None], axis=0)
    t = int(np.argmax(log_m))
    return float(TAU_GRID[t]), float(log_m[t])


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


def _log(w: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.log(w)


@dataclass(frozen=True)
class ParameterFit:
    """A candidate's parameter fitted to the held-in measurements (`fit_parameter`).

    ``tau``: the model discrepancy in noise units that maximises the candidate's marginal likelihood
    (0 when the candidate fits the data as they scatter); the interval is the profile's at that
    discrepancy, so a candidate that fits badly gets a wider interval, not a false precision.
    ``best`` minimises -2 ln L; [``low``, ``high``] is the ``confidence`` interval (-2 ln L within
    ``delta_chi2`` of its minimum, ends interpolated between grid points). ``kind``: ``two-sided``,
    ``lower bound`` (the interval reaches the range's top), ``upper bound``, or ``unconstrained``.
    ``connected`` False: the accepted set has gaps and low/high is its hull. ``chi2_min``: the
    generalised chi-square (r' (U + S)^-1 r, no discrepancy) at the best fit without discrepancy,
    with ``dof`` = held-in - 1 and ``p_value``: whether the candidate itself fits (``rejected`` when
    below ``discrepancy_p``, the gate the baseline is judged by). ``grid``, ``profile`` (G,):
    -2 Delta ln L at ``tau``; ``posterior`` (G,) the grid's weights under L(x, tau) pi(x).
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
    rejected: bool
    tau: float
    held_in: np.ndarray
    grid: np.ndarray
    profile: np.ndarray
    posterior: np.ndarray
    design: Design


@dataclass(frozen=True)
class Evidence:
    """Bayes factor of a candidate (uniform prior over its range) against the baseline.

    Both at the candidate's fitted discrepancy ``tau`` (`ParameterFit.tau`): a candidate that removes
    the misfit has tau = 0 and is weighed against the baseline as the measurements' noise allows,
    while one that removes little of it leaves tau large, which damps what its surrogate's seed
    noise can fake (an idle candidate's wiggles under a large misfit). ``log10_bayes`` = log10
    [integral L pi dx / L(baseline)]; ``log10_max_ratio`` the best fit's likelihood over the
    baseline's, ``log10_occam`` (<= 0) the share of the prior range the data allow.
    ``log10_marginal`` = log10 integral L pi dx, normalised: the difference of two candidates' is
    the log10 Bayes factor of one against the other on the same measurements.
    """

    log10_bayes: float
    log10_marginal: float
    log10_max_ratio: float
    log10_occam: float
    delta_chi2: float
    tau: float
    prior: str


def _crossing(s, d, i, j, level) -> float:
    """Scale value where the profile crosses ``level`` between grid indices i (inside) and j."""
    if d[j] == d[i]:
        return float(s[i])
    return float(s[i] + (level - d[i]) * (s[j] - s[i]) / (d[j] - d[i]))


def _fit_and_evidence(surrogates, y, u, mask, design: Design, correlation, confidence: float,
                      discrepancy_p: float, grid_points: int) -> tuple[ParameterFit, Evidence]:
    rho = _check_correlation(correlation, len(y)) if not isinstance(correlation, _Checked) else correlation.matrix
    grid = design.grid(grid_points)
    mean, var = _grid_predictions(surrogates, grid)
    lik = _likelihood(mean, var, y, u, mask, rho)
    w = _prior_weights(design, grid)
    log_w = _log(w)
    tau, _ = _best_tau(lik, w)
    dev = lik.dev(tau)[:, 0]
    keep = w > 0
    log_m = float(logsumexp(-dev[keep] / 2 + log_w[keep]))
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
    k0 = int(np.argmin(lik.dev0))
    chi2_fit = float(lik.quad0[k0])
    p = float(stats.chi2.sf(chi2_fit, dof)) if dof > 0 else math.nan
    post = np.exp(-(dev - dev.min()) / 2) * w
    fit = ParameterFit(best=float(grid[k]), low=float(back(lo_s)), high=float(back(hi_s)), kind=kind,
                       connected=bool(len(inside) == last - first + 1), confidence=float(confidence),
                       delta_chi2=delta, chi2_min=chi2_fit, dof=dof, p_value=p,
                       rejected=bool(dof > 0 and p < discrepancy_p), tau=tau, held_in=mask,
                       grid=grid, profile=dev - dev.min(), posterior=post / post.sum(), design=design)
    m0, v0 = _grid_predictions(surrogates, [design.baseline])
    dev_base = float(_likelihood(m0, v0, y, u, mask, rho).dev(tau)[0, 0])
    ln10 = math.log(10.0)
    log10_bf = (log_m + dev_base / 2) / ln10
    log10_max = (dev_base - float(dev.min())) / 2 / ln10
    prior = f"uniform in {'log x' if design.log else 'x'} over [{design.low:g}, {design.high:g}]"
    ev = Evidence(log10_bayes=log10_bf, log10_marginal=log_m / ln10, log10_max_ratio=log10_max,
                  log10_occam=log10_bf - log10_max, delta_chi2=dev_base - float(dev.min()), tau=tau,
                  prior=prior)
    return fit, ev


def fit_parameter(surrogates: Sequence[Surrogate], measured, measured_sd, held_in, design: Design, *,
                  confidence: float, correlation=None, discrepancy_p: float = 0.01,
                  grid_points: int = GRID_POINTS) -> ParameterFit:
    """The candidate's parameter from the held-in measurements (`ParameterFit`, `Likelihood`).

    ``surrogates``: one per measurement (N); ``measured``, ``measured_sd``: (N,); ``held_in``: (N,)
    bool; ``confidence``: Thresholds.confidence; ``correlation`` (N, N): of the surrogates' errors
    (None: independent); ``discrepancy_p``: the gate of ``rejected``.
    """
    y, u, mask = _check_fit_inputs(surrogates, measured, measured_sd, held_in)
    return _fit_and_evidence(surrogates, y, u, mask, design, correlation, confidence, discrepancy_p, grid_points)[0]


def evidence(surrogates: Sequence[Surrogate], measured, measured_sd, held_in, design: Design, *,
             correlation=None, grid_points: int = GRID_POINTS) -> Evidence:
    """Bayes factor of the candidate against the baseline on the held-in measurements (`Evidence`).

    The baseline is the same surrogates at ``design.baseline``, not the baseline's own runs:
    numerator and denominator are then one predictor with one kind of error. The marginal
    likelihood is integrated by the trapezoid rule over the grid (log-sum-exp)."""
    y, u, mask = _check_fit_inputs(surrogates, measured, measured_sd, held_in)
    return _fit_and_evidence(surrogates, y, u, mask, design, correlation, 0.95, 0.01, grid_points)[1]


def moves(surrogates: Sequence[Surrogate], measured_sd, design: Design, min_noise_units: float) -> np.ndarray:
    """(N,) bool: the measurements a candidate moves over its range by more than ``min_noise_units``
    of their combined noise (the measurement's uncertainty and one heap's seed-to-seed spread)."""
    u = np.asarray(measured_sd, dtype=float)
    grid = design.grid(61)
    out = []
    for i, s in enumerate(surrogates):
        mean, _ = s.predict(grid)
        out.append(bool(mean.max() - mean.min() > min_noise_units * math.hypot(u[i], s.pooled_sd)))
    return np.array(out, dtype=bool)


# --------------------------------------------------------------------------- 2e. held out


def predictive(surrogates: Sequence[Surrogate], fit: ParameterFit) -> tuple[np.ndarray, np.ndarray]:
    """Posterior predictive mean and standard deviation (N,) of each surrogate's quantity.

    The posterior is the fit's (L(x, tau) pi(x) on its grid); the standard deviation adds the
    parameter's uncertainty to the surrogate's (total variance).
    """
    w = fit.posterior
    mean, var = _grid_predictions(surrogates, fit.grid)
    m = w @ mean
    v = w @ (var + mean**2) - m**2
    return m, np.sqrt(np.maximum(v, 0.0))


@dataclass(frozen=True)
class Heldout:
    """Leave-one-condition-out predictions of every measurement (`cross_validated`).

    ``z_baseline``, ``z_fitted``: (prediction - measured) / sqrt(u**2 + the surrogate's variance),
    the fitted candidate's prediction its posterior predictive mean from the other conditions (the
    parameter's spread is not in this denominator: the RMS of z is no proper score, and a vague
    prediction would earn a small z); ``rmse_*`` their root mean squares and ``gain`` = rmse_baseline /
    rmse_fitted (> 1: the candidate predicts better). The proper scores, per condition (in the
    order of ``conditions``): ``log10_density`` the log10 predictive density of its measurements
    under the fit to the others (the parameter's spread included) minus the baseline's, and
    ``p_condition`` the chi-square p-value of its measurements under that predictive distribution
    (small: the fit to the others does not predict this condition). ``prior_sd_ratio``: the
    posterior sd of the parameter from the other conditions over its prior sd (1: the others say
    nothing about it, the prediction is the prior's); ``moved``: whether the candidate moves the
    condition at all. ``log10_score`` is the sum of ``log10_density``. ``moved_measurements`` (N,):
    which measurements the candidate moves (`moves`); ``gain_moved`` the gain over those alone, a
    reported statistic that no naming rule reads: ``gain`` counts every measurement, so one that
    neither model moves adds the same term to both RMS and pulls the ratio towards 1
    (docs/heap-causes.md).
    """

    index: np.ndarray
    z_baseline: np.ndarray
    z_fitted: np.ndarray
    rmse_baseline: float
    rmse_fitted: float
    gain: float
    conditions: tuple = ()
    log10_density: np.ndarray = field(default_factory=lambda: np.zeros(0))
    p_condition: np.ndarray = field(default_factory=lambda: np.zeros(0))
    prior_sd_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))
    moved: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    moved_measurements: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def log10_score(self) -> float:
        return float(np.sum(self.log10_density))

    @property
    def gain_moved(self) -> float:
        """rms(z_baseline) / rms(z_fitted) over the moved measurements; NaN when none is moved."""
        m = np.asarray(self.moved_measurements, dtype=bool)
        if m.size != self.z_baseline.size or not m.any():
            return math.nan
        r1 = _rms(self.z_fitted[m])
        return _rms(self.z_baseline[m]) / r1 if r1 > 0 else math.inf


def _block_log_density(mean_k, var_k, y_k, u_k, rho_k) -> np.ndarray:
    """(G,) ln N(y_k; mean_k[g], U_k + S_k[g]) of one held-out block at each grid point."""
    return -_likelihood(mean_k, var_k, y_k, u_k, np.ones(len(y_k), dtype=bool), rho_k).dev0 / 2


def _rms(z) -> float:
    return float(np.sqrt(np.mean(np.asarray(z) ** 2)))


def cross_validated(surrogates: Sequence[Surrogate], measured, measured_sd, labels, design: Design,
                    confidence: float, correlation=None, min_noise_units: float = 1.0,
                    grid_points: int = CV_GRID_POINTS) -> Heldout | None:
    """Leave-one-condition-out: every measurement predicted by a fit to the other conditions only.

    ``labels`` (N,): each measurement's condition (one simulation setting); the measurements of one
    condition are held out together (`held_in_by_condition`). The fit to the others is
    `fit_parameter`'s (its discrepancy included); the held-out block is predicted by the mixture
    over that posterior of the candidate's Gaussian predictions (no discrepancy: the model's own
    claim is tested). None when there is one condition: nothing can be held out.
    """
    y, u = _measured(measured, measured_sd)
    labels = list(labels)
    distinct = sorted(set(labels))
    if len(distinct) < 2:
        return None
    n = len(y)
    rho = _check_correlation(correlation, n)
    moved_m = moves(surrogates, u, design, min_noise_units)
    grid = design.grid(grid_points)
    mean, var = _grid_predictions(surrogates, grid)
    m0, v0 = _grid_predictions(surrogates, [design.baseline])
    s = design.to_scale(grid)
    prior_sd = (s[-1] - s[0]) / math.sqrt(12.0)
    z0, z1 = np.empty(n), np.empty(n)
    dens, pc, ratio, moved = [], [], [], []
    for label in distinct:
        held_in = held_in_by_condition(labels, [label])
        fit, _ = _fit_and_evidence(surrogates, y, u, held_in, design, _Checked(rho), confidence, 0.01, grid_points)
        out = np.flatnonzero(~held_in)
        w = fit.posterior
        z0[out] = (m0[0, out] - y[out]) / np.sqrt(u[out] ** 2 + v0[0, out])
        z1[out] = (w @ mean[:, out] - y[out]) / np.sqrt(u[out] ** 2 + w @ var[:, out])
        rho_k = rho[np.ix_(out, out)]
        ln_pk = logsumexp(_block_log_density(mean[:, out], var[:, out], y[out], u[out], rho_k) + _log(w))
        ln_p0 = float(_block_log_density(m0[:, out], v0[:, out], y[out], u[out], rho_k)[0])
        dens.append((float(ln_pk) - ln_p0) / math.log(10.0))
        # moment-matched predictive of the block: its chi-square against the measurements
        pm = w @ mean[:, out]
        se = np.sqrt(var[:, out])
        cov = np.einsum("g,gi,gj->ij", w, se, se) * rho_k + np.diag(u[out] ** 2)
        cov += np.einsum("g,gi,gj->ij", w, mean[:, out] - pm, mean[:, out] - pm)
        r = y[out] - pm
        chi2 = float(r @ np.linalg.solve(cov, r))
        pc.append(float(stats.chi2.sf(chi2, len(out))))
        post_mean = float(w @ s)
        ratio.append(math.sqrt(max(float(w @ (s - post_mean) ** 2), 0.0)) / prior_sd)
        moved.append(bool(moved_m[out].any()))
    r0, r1 = _rms(z0), _rms(z1)
    return Heldout(index=np.arange(n), z_baseline=z0, z_fitted=z1, rmse_baseline=r0, rmse_fitted=r1,
                   gain=r0 / r1 if r1 > 0 else math.inf, conditions=tuple(distinct),
                   log10_density=np.array(dens), p_condition=np.array(pc), prior_sd_ratio=np.array(ratio),
                   moved=np.array(moved, dtype=bool), moved_measurements=np.asarray(moved_m, dtype=bool))


@dataclass(frozen=True)
class CandidateResult:
    """Everything the decision needs of one candidate."""

    name: str
    fit: ParameterFit
    evidence: Evidence
    heldout: Heldout


def assess_candidate(name: str, surrogates: Sequence[Surrogate], measured, measured_sd, labels, design: Design,
                     thresholds: Thresholds, correlation=None) -> CandidateResult:
    """One candidate as the workflow judges it: the parameter and the evidence from every
    measurement; the held-out prediction leave-one-condition-out (`cross_validated`; ``labels``:
    each measurement's condition); ``correlation``: of the surrogates' errors (None: independent).
    With one condition there is nothing to hold out: the held-out fields are NaN and the candidate
    cannot be named."""
    y, u = _measured(measured, measured_sd)
    every = np.ones(len(y), dtype=bool)
    fit, ev = _fit_and_evidence(surrogates, y, u, every, design, correlation, thresholds.confidence,
                                thresholds.discrepancy_p, GRID_POINTS)
    held = cross_validated(surrogates, y, u, labels, design, thresholds.confidence, correlation,
                           thresholds.min_noise_units)
    if held is None:
        nan = np.full(len(y), np.nan)
        held = Heldout(np.arange(len(y)), nan, nan.copy(), math.nan, math.nan, math.nan)
    return CandidateResult(name=name, fit=fit, evidence=ev, heldout=held)


# --------------------------------------------------------------------------- 3. named cause


#: The conditions a candidate must meet to be named, in the order `name_cause` checks them.
RULES = ("fits", "decisive", "testable", "predicts_each", "gain", "margin")


@dataclass(frozen=True)
class CandidateVerdict:
    """One candidate against the naming rules (`name_cause`, `RULES`).

    ``fits``: the candidate itself is not rejected (its chi-square at the best fit passes the gate
    the baseline failed); ``decisive``: log10 BF >= decisive_log10_bayes; ``testable``: it moves some
    condition and every condition it moves is predicted from the others (the fit to the other
    conditions narrows its parameter to at most ``max_prior_sd_ratio`` of the prior's sd: else the
    prediction is the prior's, and the range chosen decides it); ``predicts_each``: no held-out
    condition's measurements are rejected by its predictive distribution (p >= discrepancy_p);
    ``predicts``: held-out gain >= min_heldout_gain. ``untestable``: the moved conditions the others
    do not inform.
    """

    name: str
    log10_bayes: float
    log10_marginal: float
    heldout_gain: float
    decisive: bool
    predicts: bool
    fits: bool = True
    testable: bool = True
    predicts_each: bool = True
    untestable: tuple = ()
    unpredicted: tuple = ()

    @property
    def eligible(self) -> bool:
        return self.fits and self.decisive and self.testable and self.predicts_each and self.predicts


@dataclass(frozen=True)
class Decision:
    """The named cause (None when there is none) and why.

    ``reason``: NAMED, NO_DISCREPANCY, MISSPECIFIED, NOT_EXPLAINED, NOT_TESTABLE, NOT_PREDICTED or
    NOT_SEPARATED. ``verdicts`` every candidate, by decreasing marginal likelihood; ``runner_up``
    the strongest rival with decisive evidence (None if none) and ``log10_margin`` the leading
    candidate's log10 Bayes factor over it.
    """

    named_cause: str | None
    reason: str
    baseline_chi2: float
    baseline_dof: int
    baseline_p: float
    verdicts: tuple[CandidateVerdict, ...] = field(default=())
    runner_up: str | None = None
    log10_margin: float = math.nan


def verdict_of(c: CandidateResult, thresholds: Thresholds) -> CandidateVerdict:
    """`CandidateVerdict` of one assessed candidate."""
    h = c.heldout
    has_heldout = len(h.conditions) > 0
    moved = [k for k, m in zip(h.conditions, h.moved) if m]
    untestable = tuple(k for k, m, r in zip(h.conditions, h.moved, h.prior_sd_ratio)
                       if m and not r <= thresholds.max_prior_sd_ratio)
    unpredicted = tuple(k for k, p in zip(h.conditions, h.p_condition) if p < thresholds.discrepancy_p)
    return CandidateVerdict(
        name=c.name, log10_bayes=c.evidence.log10_bayes, log10_marginal=c.evidence.log10_marginal,
        heldout_gain=h.gain, decisive=c.evidence.log10_bayes >= thresholds.decisive_log10_bayes,
        predicts=bool(h.gain >= thresholds.min_heldout_gain), fits=not c.fit.rejected,
        testable=bool(has_heldout and moved and not untestable), predicts_each=bool(has_heldout and not unpredicted),
        untestable=untestable, unpredicted=unpredicted)


def name_cause(baseline: Residuals, candidates: Sequence[CandidateResult], thresholds: Thresholds,
               rules: Sequence[str] = RULES) -> Decision:
    """The leading candidate (largest marginal likelihood), named only when it meets every rule.

    None when the baseline's chi-square p-value is at or above ``discrepancy_p`` (NO_DISCREPANCY),
    or when the leading candidate: is itself rejected by that gate (MISSPECIFIED: "the best
    candidate does not fit either"); has no decisive evidence (NOT_EXPLAINED); moves no condition,
    or one the other conditions do not inform (NOT_TESTABLE: consistent with the data, perhaps, but
    not testable with them); mispredicts a held-out condition or gains less than
    ``min_heldout_gain`` on them (NOT_PREDICTED); or beats some other candidate with decisive
    evidence by less than ``decisive_log10_bayes`` (NOT_SEPARATED). ``rules``: the subset of `RULES`
    applied (all by default; the calibration tests drop one at a time to show each is needed).
    """
    unknown = set(rules) - set(RULES)
    if unknown:
        raise ValueError(f"unknown naming rules {sorted(unknown)}; known: {', '.join(RULES)}")
    verdicts = tuple(sorted((verdict_of(c, thresholds) for c in candidates), key=lambda v: -v.log10_marginal))
    base = dict(baseline_chi2=baseline.chi2, baseline_dof=baseline.dof, baseline_p=baseline.p_value, verdicts=verdicts)
    if baseline.p_value >= thresholds.discrepancy_p:
        return Decision(named_cause=None, reason=NO_DISCREPANCY, **base)
    if not verdicts:
        return Decision(named_cause=None, reason=NOT_EXPLAINED, **base)
    best = verdicts[0]
    rivals = [v for v in verdicts[1:] if v.decisive]
    runner = dict(runner_up=rivals[0].name, log10_margin=best.log10_marginal - rivals[0].log10_marginal) if rivals else {}
    checks = {"fits": (best.fits, MISSPECIFIED), "decisive": (best.decisive, NOT_EXPLAINED),
              "testable": (best.testable, NOT_TESTABLE),
              "predicts_each": (best.predicts_each, NOT_PREDICTED), "gain": (best.predicts, NOT_PREDICTED),
              "margin": (not rivals or runner["log10_margin"] >= thresholds.decisive_log10_bayes, NOT_SEPARATED)}
    for rule in RULES:
        ok, reason = checks[rule]
        if rule in rules and not ok:
            return Decision(named_cause=None, reason=reason, **runner, **base)
    return Decision(named_cause=best.name, reason=NAMED, **runner, **base)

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
    tau: float = 0.0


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
                    grid_points: int = 201, correlation=None) -> tuple[np.ndarray, np.ndarray]:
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
    ga, gb, _, _, dev, weights, *_ = _pair_map(surrogates_a, design_a, surrogates_b, design_b, y, u,
                                               np.ones(len(y), dtype=bool), grid_points, correlation)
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


def _pair_map(surrogates_a, design_a, surrogates_b, design_b, y, u, mask, grid_points, correlation=None):
    """The pair's grids, predictions (Ga, Gb, N), -2 ln L (Ga, Gb) at the discrepancy that maximises
    its marginal likelihood, the prior weights (Ga, Gb), that discrepancy and the (Ga, Gb) chi-square
    without discrepancy."""
    ga, gb = design_a.grid(grid_points), design_b.grid(grid_points)
    mean, var = pair_predictions(surrogates_a, design_a, ga, surrogates_b, design_b, gb)
    n = mean.shape[-1]
    lik = likelihood(mean.reshape(-1, n), var.reshape(-1, n), y, u, mask, correlation)
    weights = _prior_weights(design_a, ga)[:, None] * _prior_weights(design_b, gb)[None, :]
    tau, _ = _best_tau(lik, weights.ravel())
    shape = (len(ga), len(gb))
    return (ga, gb, mean, var, lik.dev(tau)[:, 0].reshape(shape), weights, tau, lik.quad0.reshape(shape),
            lik.dev0.reshape(shape))


def fit_pair(names: tuple[str, str], surrogates_a: Sequence[Surrogate], design_a: Design,
             surrogates_b: Sequence[Surrogate], design_b: Design, measured, measured_sd, labels, *,
             confidence: float, grid_points: int = 201, correlation=None) -> PairFit:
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
    ga, gb, mean, var, dev, weights, tau, quad0, dev_free = _pair_map(surrogates_a, design_a, surrogates_b, design_b,
                                                                      y, u, every, grid_points, correlation)
    i, j = np.unravel_index(int(np.argmin(dev)), dev.shape)
    level = float(dev[i, j]) + float(stats.chi2.ppf(confidence, 1))
    intervals = (_profile_interval(ga, design_a, dev.min(axis=1), level),
                 _profile_interval(gb, design_b, dev.min(axis=0), level))
    m0, v0 = pair_predictions(surrogates_a, design_a, [design_a.baseline], surrogates_b, design_b, [design_b.baseline])
    base_lik = likelihood(m0[0], v0[0], y, u, every, correlation)
    dev0 = float(base_lik.quad0[0])
    keep = weights > 0
    ln10 = math.log(10.0)
    log10_z = float(logsumexp(-dev[keep] / 2 + np.log(weights[keep]))) / ln10
    dof = n - 2
    i0, j0 = np.unravel_index(int(np.argmin(dev_free)), dev_free.shape)
    chi2_min = float(quad0[i0, j0])

    held = None
    distinct = sorted(set(labels))
    if len(distinct) >= 2:
        z0, z1 = np.empty(n), np.empty(n)
        for label in distinct:
            mask = held_in_by_condition(labels, [label])
            _, _, mean_k, var_k, dev_k, w_k, *_ = _pair_map(surrogates_a, design_a, surrogates_b, design_b, y, u,
                                                            mask, grid_points, correlation)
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
                   chi2_baseline=dev0, log10_bayes=log10_z + float(base_lik.dev(tau)[0, 0]) / 2 / ln10,
                   log10_marginal=log10_z, tau=tau,
                   prediction=mean[i, j].copy(), prediction_sd=np.sqrt(var[i, j]), heldout=held)
