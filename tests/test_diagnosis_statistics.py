"""post.diagnosis on planted problems: the "simulation" is a known function of a candidate's parameter
plus Gaussian seed noise, generated here; the diagnosis only ever sees the per-seed values and the
measured values, never the truth.

The planted world: heaps at five rubber fractions, two measured observables at each (an angle in deg
and Cs), so ten measurements. Candidate A (a cohesion-like parameter on [0, 1], baseline 0) raises
the angle in proportion to the rubber fraction; candidate B (a density on [600, 1800] kg/m3, baseline
1100) acts on Cs only. Seed noise 0.8 deg and 0.03; measurement uncertainties 0.5 deg and 0.02.

Rates measured on planted datasets are printed (pytest -s) and asserted within their binomial bounds.
"""

from dataclasses import dataclass

import numpy as np
import pytest
from scipy import stats as sps

from post import diagnosis as dg
from post.tables import TableError

FRACTIONS = (0.1, 0.3, 0.5, 0.7, 0.9)
QUANTITIES = tuple((obs, c) for obs in ("angle", "Cs") for c in FRACTIONS)   # one per measurement
SEED_SD = {"angle": 0.8, "Cs": 0.03}
MEASURED_SD = {"angle": 0.5, "Cs": 0.02}
SEEDS = 4


@pytest.fixture(scope="module")
def thresholds(root):
    return dg.load_thresholds(root / "decks" / "diagnosis.yaml")


# --------------------------------------------------------------------------- the planted world


@dataclass(frozen=True)
class Physics:
    """A candidate's known response: ``shift(obs, c, x)`` added to the baseline's expected value."""

    name: str
    low: float
    high: float
    baseline: float
    n_spaced: int

    def shift(self, obs: str, c: float, x: float) -> float:
        if self.name in ("A", "A_twin"):   # raises the angle, more with more rubber; never lowers it
            return (10.0 * x - 3.0 * x**2) * c if obs == "angle" else 0.0
        if self.name == "B":               # Cs only
            return 0.4 * (x - 1100.0) / 500.0 * c * (1 - c) if obs == "Cs" else 0.0
        if self.name == "C":               # the angle, linear in x
            return 5.0 * x * c if obs == "angle" else 0.0
        if self.name == "D":               # A's angles, and Cs raised near the 50/50 heap
            return (10.0 * x - 3.0 * x**2) * c if obs == "angle" else 0.1 * x * np.exp(-(((c - 0.5) / 0.15) ** 2))
        if self.name == "E":               # the angle of the 90 % rubber heap only
            return 10.0 * x if obs == "angle" and c == 0.9 else 0.0
        if self.name == "flat_end":        # the angle, flat in x at the range's top
            return -3.0 * (1.0 - x) ** 2 * c if obs == "angle" else 0.0
        raise KeyError(self.name)

    def design(self) -> dg.Design:
        return dg.design_points(self.low, self.high, self.n_spaced, include=self.baseline)


A = Physics("A", 0.0, 1.0, 0.0, 6)
A_TWIN = Physics("A_twin", 0.0, 1.0, 0.0, 6)
B = Physics("B", 600.0, 1800.0, 1100.0, 5)
C = Physics("C", 0.0, 1.0, 0.0, 6)
D = Physics("D", 0.0, 1.0, 0.0, 6)
E = Physics("E", 0.0, 4.0, 0.0, 6)
FLAT_END = Physics("flat_end", 0.0, 1.0, 1.0, 6)


def baseline_value(obs: str, c: float) -> float:
    return 31.0 + 4.0 * c if obs == "angle" else 0.05 + 0.6 * c * (1 - c)


def expected(quantities, physics: Physics | None = None, x: float | None = None) -> np.ndarray:
    """(N,) the model's expected values: the baseline, or ``physics`` at ``x``."""
    return np.array([baseline_value(o, c) + (physics.shift(o, c, x) if physics else 0.0) for o, c in quantities])


def simulate(rng, quantities, physics=None, x=None, seeds=SEEDS) -> list[np.ndarray]:
    """Per-seed values of every quantity: the expected value plus Gaussian seed noise."""
    mean = expected(quantities, physics, x)
    return [m + rng.normal(0.0, SEED_SD[o], seeds) for m, (o, _) in zip(mean, quantities)]


def measure(rng, quantities, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u = np.array([MEASURED_SD[o] for o, _ in quantities])
    return truth + rng.normal(0.0, u), u


def surrogates_of(rng, physics: Physics, quantities=QUANTITIES, baseline_samples=None, seeds=SEEDS):
    """The design's runs of a candidate (the shared baseline runs at its baseline point) and one
    surrogate per quantity."""
    design = physics.design()
    runs = [baseline_samples if (baseline_samples is not None and x == physics.baseline)
            else simulate(rng, quantities, physics, x, seeds) for x in design.points]
    return design, [dg.fit_surrogate(design.points, [run[i] for run in runs], log_x=design.log)
                    for i in range(len(quantities))]


def diagnose(rng, measured, u, candidates, thresholds):
    """The whole diagnosis of one dataset from fresh simulations, as the workflow judges it
    (`dg.assess_candidate`: fit and evidence on every measurement, held out by condition):
    baseline residuals, candidates, decision."""
    baseline_runs = simulate(rng, QUANTITIES)
    base = dg.residuals(measured, u, baseline_runs, flag_z=thresholds.flag_z)
    labels = [c for _, c in QUANTITIES]
    results = []
    for physics in candidates:
        design, surrogates = surrogates_of(rng, physics, baseline_samples=baseline_runs)
        results.append(dg.assess_candidate(physics.name, surrogates, measured, u, labels, design, thresholds))
    return base, results, dg.name_cause(base, results, thresholds)


# --------------------------------------------------------------------------- thresholds table


def test_thresholds_table_loads_and_rejects_bad_values(root, tmp_path, thresholds):
    assert thresholds.discrepancy_p == 0.01 and thresholds.decisive_log10_bayes == 2.0
    assert thresholds.delta_chi2 == pytest.approx(3.8415, abs=1e-4)
    text = (root / "decks" / "diagnosis.yaml").read_text()
    bad = tmp_path / "diagnosis.yaml"
    bad.write_text(text.replace("min_heldout_gain: 1.5", "min_heldout_gain: 0.8"))
    with pytest.raises(TableError, match="min_heldout_gain"):
        dg.load_thresholds(bad)
    bad.write_text(text.replace("flag_z: 3.0", "flag_z: \"3\""))
    with pytest.raises(TableError, match="flag_z"):
        dg.load_thresholds(bad)


# --------------------------------------------------------------------------- (a) residuals


def test_residuals_match_a_hand_computation_and_scipy():
    measured, u = [30.0, 0.40, 12.0], [0.5, 0.02, 1.0]
    sims = [[31.0, 32.0, 30.0], [0.40, 0.44], [12.0, 13.0, 14.0, 15.0]]
    r = dg.residuals(measured, u, sims, flag_z=1.3)
    # by hand: mean, sd (n - 1), and the MEAN's uncertainty sd / sqrt(n)
    z0 = (31.0 - 30.0) / np.sqrt(0.5**2 + 1.0**2 / 3)
    sd1 = np.sqrt(2 * 0.02**2)
    z1 = (0.42 - 0.40) / np.sqrt(0.02**2 + sd1**2 / 2)
    sd2 = np.std([12, 13, 14, 15], ddof=1)
    z2 = (13.5 - 12.0) / np.sqrt(1.0 + sd2**2 / 4)
    assert r.z == pytest.approx([z0, z1, z2], rel=1e-12)
    assert r.sim_sd == pytest.approx([1.0, sd1, sd2], rel=1e-12)
    assert r.sim_se == pytest.approx([1 / np.sqrt(3), sd1 / np.sqrt(2), sd2 / 2], rel=1e-12)
    assert r.chi2 == pytest.approx(z0**2 + z1**2 + z2**2, rel=1e-12)
    assert r.dof == 3
    assert r.p_value == pytest.approx(sps.chi2.sf(r.chi2, 3), rel=1e-12)
    # flagged beyond 1.3: only measurement 0 (z0 = 1.309; z2 = 1.257), simulation above the measurement
    assert [(f.index, f.sign) for f in r.flagged] == [(0, 1)]
    assert r.flagged[0].difference == pytest.approx(1.0)


def test_residuals_refuse_a_one_seed_measurement_and_bad_uncertainties():
    with pytest.raises(ValueError, match=r"measurement 1: simulated with 1 seed.*at least 2 seeds"):
        dg.residuals([1.0, 2.0], [0.1, 0.1], [[1.0, 1.1], [2.0]], flag_z=3.0)
    with pytest.raises(ValueError, match="uncertainty must be positive"):
        dg.residuals([1.0], [0.0], [[1.0, 1.1]], flag_z=3.0)
    with pytest.raises(ValueError, match="2 measurements but simulated samples for 1"):
        dg.residuals([1.0, 2.0], [0.1, 0.1], [[1.0, 1.1]], flag_z=3.0)


# --------------------------------------------------------------------------- design and surrogate


def test_design_states_its_points():
    d = dg.design_points(0.0, 1.0, 6, include=0.0)
    assert d.points == pytest.approx(np.linspace(0, 1, 6)) and not d.log      # baseline at an end: no extra point
    d = dg.design_points(600.0, 1800.0, 4, include=1100.0)
    assert d.points == pytest.approx([600, 1000, 1100, 1400, 1800])           # the baseline added
    d = dg.design_points(1.0, 1e4, 5, include=100.0)
    assert d.log and d.points == pytest.approx([1, 10, 100, 1000, 1e4])       # decades: log-spaced
    assert "log-spaced" in d.describe()
    with pytest.raises(ValueError, match="outside the design range"):
        dg.design_points(0.0, 1.0, 5, include=2.0)
    with pytest.raises(ValueError, match="positive range"):
        dg.design_points(0.0, 1.0, 5, include=0.5, log=True)


def _quadratic(x):
    return 2.0 + 3.0 * x - 1.5 * x**2


def test_surrogate_recovers_a_known_quadratic_within_its_intervals():
    rng = np.random.default_rng(11)
    x = np.linspace(0.0, 2.0, 6)
    samples = [_quadratic(xi) + rng.normal(0, 0.3, 4) for xi in x]
    s = dg.fit_surrogate(x, samples)
    grid = np.linspace(0, 2, 9)
    low, high = s.interval(grid)
    assert ((low < _quadratic(grid)) & (_quadratic(grid) < high)).all()
    assert s.dof == 24 - 3 and s.pooled_sd == pytest.approx(0.3, rel=0.4)
    # the pooled variance is the residual mean square of an ordinary fit to all 24 values
    xs, ys = np.repeat(x, 4), np.concatenate(samples)
    rss = np.sum((ys - np.polyval(np.polyfit(xs, ys, 2), xs)) ** 2)
    assert s.pooled_sd**2 == pytest.approx(rss / (24 - 3), rel=1e-9)
    assert s.lack_of_fit_p > 0.01


def _replicated_baseline(rng, x, seeds_at_zero=3, sd=0.3):
    """Values of a design of single heaps with its first point (the baseline) replicated."""
    return [_quadratic(xi) + rng.normal(0, sd, seeds_at_zero if j == 0 else 1) for j, xi in enumerate(x)]


def test_a_design_of_single_seeds_beside_a_replicated_baseline_covers_95_percent():
    """The cheap design (decks/scales/*.yaml design_heap_seeds: 1): five single values and three at
    the baseline, 8 values, 5 residual degrees of freedom, still nominal coverage of the mean."""
    rng = np.random.default_rng(15)
    x = np.linspace(0.0, 2.0, 5)
    at = np.array([0.0, 0.7, 1.3, 2.0])
    draws = 400
    covered = np.zeros(len(at))
    for _ in range(draws):
        s = dg.fit_surrogate(x, _replicated_baseline(rng, x))
        assert s.dof == 7 - 3 and list(s.point_n) == [3, 1, 1, 1, 1]
        low, high = s.interval(at)
        covered += (low < _quadratic(at)) & (_quadratic(at) < high)
    lo, hi = sps.binom.interval(0.999, draws, 0.95)
    print(f"\nsingle-seed design, 95 % interval coverage over {draws} draws at x = {at}: {covered / draws}")
    assert ((lo <= covered) & (covered <= hi)).all()


def test_surrogate_prediction_interval_coverage_is_95_percent():
    rng = np.random.default_rng(12)
    x = np.linspace(0.0, 2.0, 6)
    at = np.array([0.0, 0.7, 1.3, 2.0])   # design ends (the widest) and between points
    draws = 400
    covered = np.zeros(len(at))
    for _ in range(draws):
        s = dg.fit_surrogate(x, [_quadratic(xi) + rng.normal(0, 0.3, 4) for xi in x])
        low, high = s.interval(at)
        covered += (low < _quadratic(at)) & (_quadratic(at) < high)
    lo, hi = sps.binom.interval(0.999, draws, 0.95)
    print(f"\nsurrogate 95 % interval coverage over {draws} draws at x = {at}: {covered / draws}")
    assert ((lo <= covered) & (covered <= hi)).all()


def test_surrogate_refusals_and_lack_of_fit():
    x = np.linspace(0.0, 1.0, 3)
    with pytest.raises(ValueError, match="3 coefficients and needs at least 4 design points"):
        dg.fit_surrogate(x, [[1.0, 1.1]] * 3)
    with pytest.raises(ValueError, match="no design point has two or more seeds"):
        dg.fit_surrogate(np.linspace(0, 1, 4), [[1.0], [1.1], [1.2], [0.9]])
    with pytest.raises(ValueError, match="no simulated value"):
        dg.fit_surrogate(np.linspace(0, 1, 4), [[1.0, 1.1], [], [1.2], [0.9]])
    with pytest.raises(ValueError, match="no seed-to-seed spread"):
        dg.fit_surrogate(np.linspace(0, 1, 4), [[1.0, 1.0], [1.0], [1.0], [1.0]])
    # single seeds beside one replicated point are a design
    assert dg.fit_surrogate(np.linspace(0, 1, 4), [[1.0, 1.1], [1.0], [1.2], [0.9]]).dof == 2
    # a cubic response through a quadratic surrogate with little noise: the lack of fit is found
    rng = np.random.default_rng(13)
    x = np.linspace(-1.0, 1.0, 7)
    s = dg.fit_surrogate(x, [4 * xi**3 + rng.normal(0, 0.05, 4) for xi in x])
    assert s.lack_of_fit_p < 1e-6
    # and the polynomial's miss widens its own noise: the residual sd is above the seeds' 0.05
    assert s.pooled_sd > 3 * 0.05


def test_log_surrogate_follows_a_response_linear_in_log_x():
    rng = np.random.default_rng(14)
    d = dg.design_points(10.0, 1e4, 5, include=10.0)
    s = dg.fit_surrogate(d.points, [np.log10(x) + rng.normal(0, 0.05, 3) for x in d.points], degree=1, log_x=d.log)
    low, high = s.interval([30.0, 3000.0])
    assert (low < np.log10([30.0, 3000.0])).all() and (np.log10([30.0, 3000.0]) < high).all()


def test_a_quadratic_through_repeated_baseline_runs_bends_and_the_constant_surrogate_does_not():
    """A quantity the candidate leaves unchanged (the sand heap under the size ratio, with the
    default design and the bank's sand angles, deg): the spaced points repeat the baseline's heap
    seeds 0 and 1, the baseline holds seeds 0-2. The quadratic bends through the third seed, which
    only the baseline point holds, and counts the repeated runs' degrees of freedom again; the
    constant surrogate is the baseline's mean at every x, effect zero, n - 1 degrees of freedom."""
    seeds = np.array([25.31, 25.19, 23.63])
    d = dg.design_points(0.6, 1.6, 4, include=1.0)
    at_baseline = np.isclose(d.points, d.baseline)
    quadratic = dg.fit_surrogate(d.points, [seeds if b else seeds[:2] for b in at_baseline])
    constant = dg.constant_surrogate(d.points, seeds)
    # at the range's end the quadratic predicts the two repeated seeds' mean, not the three's
    end = quadratic.predict([1.6])[0][0]
    assert abs(end - seeds[:2].mean()) < abs(end - seeds.mean()) / 5
    assert quadratic.effect([1.6], d.baseline)[0][0] > 0.25      # an effect made of the seed subset alone
    assert quadratic.dof == 8 and constant.dof == 2
    mean, se = constant.predict(d.points)
    assert mean == pytest.approx(np.full(len(d.points), seeds.mean()))
    assert se == pytest.approx(np.full(len(d.points), seeds.std(ddof=1) / np.sqrt(3)))
    assert constant.pooled_sd == pytest.approx(seeds.std(ddof=1))
    effect, effect_se = constant.effect([0.6, 1.6], d.baseline)
    assert (effect == 0).all() and (effect_se == 0).all()
    assert np.isnan(constant.lack_of_fit_p)
    with pytest.raises(ValueError, match="at least two baseline seeds"):
        dg.constant_surrogate(d.points, [25.0])
    with pytest.raises(ValueError, match="NaN"):
        dg.constant_surrogate(d.points, [25.0, np.nan])
    with pytest.raises(ValueError, match="no seed-to-seed spread"):
        dg.constant_surrogate(d.points, [25.0, 25.0, 25.0])


def test_held_out_by_condition_takes_every_observable_of_the_condition():
    mask = dg.held_in_by_condition([c for _, c in QUANTITIES], [0.9])
    assert [q for q, keep in zip(QUANTITIES, mask) if not keep] == [("angle", 0.9), ("Cs", 0.9)]
    with pytest.raises(ValueError, match="match no measurement"):
        dg.held_in_by_condition([0.1, 0.3], [0.5])
    with pytest.raises(ValueError, match="nothing is left to fit"):
        dg.held_in_by_condition([0.1, 0.1], [0.1])


# --------------------------------------------------------------------------- (c) fit_parameter


def test_fit_parameter_coverage_on_planted_datasets(thresholds):
    rng = np.random.default_rng(21)
    truth = 0.6
    datasets, covered, widths = 200, 0, []
    all_in = np.ones(len(QUANTITIES), dtype=bool)
    for _ in range(datasets):
        design, surrogates = surrogates_of(rng, A)
        measured, u = measure(rng, QUANTITIES, expected(QUANTITIES, A, truth))
        fit = dg.fit_parameter(surrogates, measured, u, all_in, design, confidence=thresholds.confidence)
        covered += fit.low <= truth <= fit.high
        widths.append(fit.high - fit.low)
    lo, _ = sps.binom.interval(0.999, datasets, 0.95)
    print(f"\nfit_parameter: planted {truth} inside the 95 % interval in {covered}/{datasets} datasets "
          f"(median width {np.median(widths):.3f}; binomial 99.9 % low end {lo:.0f})")
    assert covered >= 0.9 * datasets
    assert covered >= lo


def test_fit_parameter_one_sided_when_the_truth_is_at_a_flat_range_end(thresholds):
    rng = np.random.default_rng(22)
    all_in = np.ones(len(QUANTITIES), dtype=bool)
    draws, kinds = 100, []
    for _ in range(draws):
        design, surrogates = surrogates_of(rng, FLAT_END)
        measured, u = measure(rng, QUANTITIES, expected(QUANTITIES, FLAT_END, 1.0))
        fit = dg.fit_parameter(surrogates, measured, u, all_in, design, confidence=thresholds.confidence)
        kinds.append(fit.kind)
        if fit.kind == "lower bound":
            assert fit.high == 1.0 and fit.low < 1.0
    one_sided = kinds.count("lower bound")
    print(f"\nflat response, truth at the range's top: one-sided (lower bound, up to the top) in "
          f"{one_sided}/{draws}, otherwise {sorted(set(kinds) - {'lower bound'})}")
    # not the 97.5 % of a boundary truth with exact surrogates: the fit absorbs part of the surrogate's
    # noise where the true response is flat (4 seeds per design point; with 64 seeds it is 95 %)
    assert one_sided >= 0.75 * draws
    assert "upper bound" not in kinds and "unconstrained" not in kinds


def test_fit_parameter_two_sided_for_an_interior_truth(thresholds):
    rng = np.random.default_rng(23)
    design, surrogates = surrogates_of(rng, A)
    measured, u = measure(rng, QUANTITIES, expected(QUANTITIES, A, 0.6))
    fit = dg.fit_parameter(surrogates, measured, u, np.ones(10, bool), design, confidence=thresholds.confidence)
    assert fit.kind == "two-sided" and fit.connected
    assert 0.0 < fit.low < 0.6 < fit.high < 1.0


# --------------------------------------------------------------------------- (d) A's physics planted


def test_planted_candidate_is_named_and_the_other_is_not(thresholds):
    for seed in range(5):
        rng = np.random.default_rng(100 + seed)
        measured, u = measure(rng, QUANTITIES, expected(QUANTITIES, A, 0.6))
        base, (ra, rb), decision = diagnose(rng, measured, u, [A, B], thresholds)
        print(f"\nseed {seed}: baseline chi2 {base.chi2:.1f}/{base.dof} p {base.p_value:.1e}; "
              f"A log10 BF {ra.evidence.log10_bayes:.1f} x {ra.fit.best:.3f} [{ra.fit.low:.3f}, {ra.fit.high:.3f}] "
              f"gain {ra.heldout.gain:.2f}; B log10 BF {rb.evidence.log10_bayes:.2f} gain {rb.heldout.gain:.2f}")
        assert base.p_value < thresholds.discrepancy_p
        assert base.flagged and all(f.sign == -1 for f in base.flagged)        # the baseline is too low
        assert ra.evidence.log10_bayes >= thresholds.decisive_log10_bayes
        # B (Cs only) may fit the Cs noise of one dataset (seed 2: log10 BF 3.2 from every
        # measurement), but it predicts no held-out condition better: it does not qualify
        assert (rb.evidence.log10_bayes < thresholds.decisive_log10_bayes
                or rb.heldout.gain < thresholds.min_heldout_gain)
        assert ra.evidence.log10_marginal > rb.evidence.log10_marginal + thresholds.decisive_log10_bayes
        assert ra.heldout.gain > 2.0
        assert ra.fit.low <= 0.6 <= ra.fit.high
        assert decision.named_cause == "A" and decision.reason == dg.NAMED
        assert decision.named_cause != "B"
        assert [v.name for v in decision.verdicts] == ["A", "B"]


def test_two_candidates_of_the_same_physics_are_not_separated(thresholds):
    rng = np.random.default_rng(31)
    measured, u = measure(rng, QUANTITIES, expected(QUANTITIES, A, 0.6))
    _, _, decision = diagnose(rng, measured, u, [A, A_TWIN, B], thresholds)
    assert decision.named_cause is None and decision.reason == dg.NOT_SEPARATED
    assert {decision.verdicts[0].name, decision.runner_up} == {"A", "A_twin"}
    assert decision.log10_margin < thresholds.decisive_log10_bayes


# --------------------------------------------------------------------------- (e) null data


def test_null_data_give_no_significant_discrepancy(thresholds):
    rng = np.random.default_rng(41)
    draws, false_alarms, decisive, named = 200, 0, 0, 0
    for _ in range(draws):
        measured, u = measure(rng, QUANTITIES, expected(QUANTITIES))
        _, results, decision = diagnose(rng, measured, u, [A, B], thresholds)
        false_alarms += decision.reason != dg.NO_DISCREPANCY
        named += decision.named_cause is not None
        decisive += any(r.evidence.log10_bayes >= thresholds.decisive_log10_bayes for r in results)
    print(f"\nnull data, {draws} draws: discrepancy found in {false_alarms} ({false_alarms / draws:.1%}; "
          f"nominal {thresholds.discrepancy_p:.0%}), a candidate with decisive evidence in {decisive}, named {named}")
    # nominal 1 %; the simulation's spread estimated from 4 seeds inflates it (measured 3 %)
    assert false_alarms <= 0.05 * draws
    assert decisive <= 0.05 * draws
    assert named == 0


# --------------------------------------------------------------------------- (f) no candidate can do it


def test_a_discrepancy_no_candidate_produces_is_not_explained(thresholds):
    for seed in range(3):
        rng = np.random.default_rng(200 + seed)
        # every angle 2 deg below the baseline: A can only raise angles, B does not touch them
        truth = expected(QUANTITIES) - np.array([2.0 if o == "angle" else 0.0 for o, _ in QUANTITIES])
        measured, u = measure(rng, QUANTITIES, truth)
        base, (ra, rb), decision = diagnose(rng, measured, u, [A, B], thresholds)
        assert base.p_value < thresholds.discrepancy_p
        assert ra.fit.kind == "upper bound" and ra.fit.best < 0.05          # pinned at the baseline end
        assert ra.evidence.log10_bayes < 0 and rb.evidence.log10_bayes < thresholds.decisive_log10_bayes
        # the best candidate is itself rejected by the gate the baseline failed: a verdict, not a footnote
        assert ra.fit.rejected and rb.fit.rejected
        assert decision.named_cause is None and decision.reason == dg.MISSPECIFIED


def test_decisive_evidence_that_no_other_condition_supports_is_not_named(thresholds):
    # E acts on one condition alone (the angle of the 90 % heap), planted at x = 0.5 (+5 deg, about
    # 8 noise units): its evidence from every measurement is decisive, but held out, that condition
    # is predicted from E's prior (mean +20 deg): no other condition informs E, so it is consistent
    # with the data but not testable with them
    rng = np.random.default_rng(51)
    measured, u = measure(rng, QUANTITIES, expected(QUANTITIES, E, 0.5))
    base, (re, _), decision = diagnose(rng, measured, u, [E, B], thresholds)
    print(f"\nE decisive on every measurement (log10 BF {re.evidence.log10_bayes:.1f}), "
          f"held-out gain {re.heldout.gain:.2f}")
    assert base.p_value < thresholds.discrepancy_p
    assert re.evidence.log10_bayes >= thresholds.decisive_log10_bayes
    assert re.fit.low <= 0.5 <= re.fit.high
    assert re.heldout.gain < 1.0
    assert decision.named_cause is None and decision.reason == dg.NOT_TESTABLE
    assert decision.verdicts[0].untestable == (0.9,)


def test_bayes_factor_penalises_the_range_of_an_idle_parameter(thresholds):
    """On data the baseline explains, a candidate's log10 BF is about log10(posterior width / range):
    the wider the range it could be tuned over, the more negative."""
    rng = np.random.default_rng(61)
    measured, u = measure(rng, QUANTITIES, expected(QUANTITIES))
    all_in = np.ones(10, bool)
    narrow = Physics("C", 0.0, 1.0, 0.0, 6)
    wide = Physics("C", 0.0, 4.0, 0.0, 6)
    out = []
    for physics in (narrow, wide):
        design, surrogates = surrogates_of(np.random.default_rng(62), physics)
        out.append(dg.evidence(surrogates, measured, u, all_in, design))
    assert out[0].log10_bayes < 0 and out[1].log10_bayes < out[0].log10_bayes - 0.3
    assert all(e.log10_occam < 0 for e in out)


# --------------------------------------------------------------------------- (g) next measurement


def test_next_measurement_weighs_the_difference_by_the_noise():
    preds = {"A": ([1.0, 2.0, 3.0], [0.0, 0.0, 0.0]), "B": ([1.0, 2.5, 5.0], [0.0, 0.0, 0.0])}
    pair, ranked = dg.next_measurement(preds, ["c0", "c1", "c2"], noise=[0.1, 0.1, 10.0])
    assert pair == ("A", "B")
    assert [p.condition for p in ranked] == ["c1", "c2", "c0"]
    assert ranked[0].separation == pytest.approx(5.0)
    _, ranked = dg.next_measurement(preds, ["c0", "c1", "c2"], noise=0.1)
    assert ranked[0].condition == "c2" and ranked[0].separation == pytest.approx(20.0)


def test_next_measurement_finds_where_two_fitted_candidates_part(thresholds):
    """A and D raise the angles alike, so angle data cannot tell them apart; D also raises Cs near the
    50/50 heap. Fitted to angles only, the measurement that separates them is Cs at 0.5."""
    rng = np.random.default_rng(71)
    angles = tuple(q for q in QUANTITIES if q[0] == "angle")
    measured, u = measure(rng, angles, expected(angles, A, 0.6))
    possible = tuple((o, c) for o in ("angle", "Cs") for c in (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8))
    noise = np.array([MEASURED_SD[o] for o, _ in possible])
    predictions, fitted = {}, {}
    for physics in (A, D):
        design, surrogates = surrogates_of(rng, physics, angles, seeds=8)
        fit = dg.fit_parameter(surrogates, measured, u, np.ones(len(angles), bool), design,
                               confidence=thresholds.confidence)
        _, at_possible = surrogates_of(rng, physics, possible, seeds=8)
        predictions[physics.name] = dg.predictive(at_possible, fit)
        fitted[physics.name] = fit.best
    pair, ranked = dg.next_measurement(predictions, possible, noise=noise)
    # the truth of the two fitted models: where do they part most, in units of the noise?
    gap = np.abs(expected(possible, A, fitted["A"]) - expected(possible, D, fitted["D"])) / noise
    print(f"\nfitted A {fitted['A']:.3f}, D {fitted['D']:.3f}; first three "
          f"{[(p.condition, round(p.separation, 2)) for p in ranked[:3]]}")
    assert pair == ("A", "D")
    assert ranked[0].condition == possible[int(np.argmax(gap))] == ("Cs", 0.5)
    assert ranked[0].separation > 2.0
    assert all(p.separation < 1.0 for p in ranked if p.condition[0] == "angle")   # angles cannot separate them


def test_a_size_artefact_needs_a_significant_shift_towards_the_measurement():
    moved = {"z": -5.0, "z_large": -1.0, "shift_significant": True}
    assert dg.size_artefact(1e-6, 0.2, [moved], 0.01)
    # the larger heaps' p rose, but no simulated value moved significantly: absence of evidence
    noisy = {"z": -5.0, "z_large": -2.0, "shift_significant": False}
    assert not dg.size_artefact(1e-6, 0.2, [noisy], 0.01)
    # a significant shift away from the measurement is not the discrepancy's cause
    away = {"z": -5.0, "z_large": -6.0, "shift_significant": True}
    assert not dg.size_artefact(1e-6, 0.2, [away, noisy], 0.01)
    # discrepant at both sizes, or at neither: no artefact
    assert not dg.size_artefact(1e-6, 1e-4, [moved], 0.01)
    assert not dg.size_artefact(0.3, 0.5, [moved], 0.01)


# --------------------------------------------------------------------------- two candidates together


def _pair_world(rng, truth_a, truth_b):
    """A dataset in which A (angles) and B (Cs) both act, their effects adding; each candidate's
    design around the shared baseline runs, as the workflow runs them."""
    truth = expected(QUANTITIES) + (expected(QUANTITIES, A, truth_a) - expected(QUANTITIES)) \
        + (expected(QUANTITIES, B, truth_b) - expected(QUANTITIES))
    y, u = measure(rng, QUANTITIES, truth)
    baseline_runs = simulate(rng, QUANTITIES)
    design_a, sur_a = surrogates_of(rng, A, baseline_samples=baseline_runs)
    design_b, sur_b = surrogates_of(rng, B, baseline_samples=baseline_runs)
    return y, u, design_a, sur_a, design_b, sur_b


def test_the_additive_pair_adds_each_candidates_effect_to_the_baseline():
    rng = np.random.default_rng(5)
    _, _, design_a, sur_a, design_b, sur_b = _pair_world(rng, 0.5, 1500.0)
    mean, var = dg.pair_predictions(sur_a, design_a, [0.0, 0.7], sur_b, design_b, [1100.0, 1700.0])
    a = np.array([s.predict([0.0, 0.7])[0] for s in sur_a]).T       # (2, N)
    b = np.array([s.predict([1100.0, 1700.0])[0] for s in sur_b]).T
    se_a = np.array([s.predict([0.0, 0.7])[1] for s in sur_a]).T
    # at b's baseline the pair is candidate a alone, mean and variance
    assert mean[:, 0] == pytest.approx(a) and var[:, 0] == pytest.approx(se_a**2)
    assert mean[1, 1] == pytest.approx(a[1] + b[1] - b[0])
    # b's effect carries less error than its two predictions apart (they share their errors)
    se_effect = np.array([s.effect([1700.0], 1100.0)[1][0] for s in sur_b])
    se_b = np.array([s.predict([1100.0, 1700.0])[1] for s in sur_b]).T
    assert var[1, 1] == pytest.approx(se_a[1] ** 2 + se_effect**2)
    assert (se_effect**2 < se_b[0] ** 2 + se_b[1] ** 2).all()


def test_a_planted_pair_is_recovered_and_beats_each_candidate_alone(thresholds):
    """Both effects planted: the pair's intervals hold both truths, it fits to its degrees of
    freedom, and held out it predicts better than the baseline; each alone leaves the other's
    misfit, and the gate rejects each alone (20 datasets). Each alone is weighed with its fitted
    discrepancy, which raises its marginal likelihood: the pair's lead over the better one alone was
    1.2-2.2 log10 units (5th percentile, median) over 60 datasets, above 0 in all, and each alone was
    rejected in 58 of 60."""
    rng = np.random.default_rng(11)
    labels = [c for _, c in QUANTITIES]
    covered_a, covered_b, fits, gains, better, rejected = 0, 0, 0, 0, 0, 0
    for _ in range(20):
        y, u, design_a, sur_a, design_b, sur_b = _pair_world(rng, 0.6, 1500.0)
        pair = dg.fit_pair(("A", "B"), sur_a, design_a, sur_b, design_b, y, u, labels,
                           confidence=thresholds.confidence, grid_points=121)
        (lo_a, hi_a), (lo_b, hi_b) = pair.intervals
        covered_a += lo_a <= 0.6 <= hi_a
        covered_b += lo_b <= 1500.0 <= hi_b
        fits += pair.p_value > 0.01
        gains += pair.heldout.gain >= thresholds.min_heldout_gain
        alone = [dg.assess_candidate(n, s, y, u, labels, d, thresholds)
                 for n, s, d in (("A", sur_a, design_a), ("B", sur_b, design_b))]
        better += all(pair.log10_marginal > r.evidence.log10_marginal for r in alone)
        rejected += all(r.fit.rejected for r in alone)
    # each 95 % interval: at least 16 of 20 (P(fewer) = 0.003 at the nominal rate; measured 97 and 96 of 100)
    assert covered_a >= 16 and covered_b >= 16 and fits >= 17 and gains >= 18 and better >= 19 and rejected >= 17, \
        (covered_a, covered_b, fits, gains, better, rejected)


def test_the_pair_refuses_too_few_measurements():
    rng = np.random.default_rng(2)
    _, _, design_a, sur_a, design_b, sur_b = _pair_world(rng, 0.5, 1500.0)
    with pytest.raises(ValueError, match="no degree of freedom"):
        dg.fit_pair(("A", "B"), sur_a[:2], design_a, sur_b[:2], design_b, [31.0, 32.0], [0.5, 0.5], [0.1, 0.3],
                    confidence=0.95)


def test_a_second_candidate_that_moves_nothing_adds_no_decisive_evidence(thresholds):
    """A candidate that acts on no measured condition renders the baseline's decks at every design
    point, so its design is the baseline's runs again. The pair then leaves its parameter
    unconstrained; the variance of its effect, zero at its baseline, widens the covariance away from
    it, and the normalised likelihood charges for that (ln det): the pair's marginal likelihood is
    the first candidate's alone to within a tenth of a log10 unit, the two grids' rounding (measured
    -0.12 to +0.05 over these 20 datasets; before the normalisation it was 0.09-0.64 log10 higher
    over 50, a free gain from the idle candidate's uncertainty)."""
    rng = np.random.default_rng(2024)
    labels = [c for _, c in QUANTITIES]
    idle = B.design()
    covered, gains = 0, []
    for _ in range(20):
        y, u = measure(rng, QUANTITIES, expected(QUANTITIES, A, 0.6))
        baseline_runs = simulate(rng, QUANTITIES)
        design_a, sur_a = surrogates_of(rng, A, baseline_samples=baseline_runs)
        sur_idle = [dg.fit_surrogate(idle.points, [baseline_runs[i]] * len(idle.points))
                    for i in range(len(QUANTITIES))]
        pair = dg.fit_pair(("A", "idle"), sur_a, design_a, sur_idle, idle, y, u, labels, confidence=0.95,
                           grid_points=121)
        alone = dg.assess_candidate("A", sur_a, y, u, labels, design_a, thresholds)
        assert pair.intervals[1] == pytest.approx((B.low, B.high))
        covered += pair.intervals[0][0] <= 0.6 <= pair.intervals[0][1]
        gains.append(pair.log10_marginal - alone.evidence.log10_marginal)
    assert covered >= 16
    print(f"\nidle second candidate: the pair's log10 marginal minus the first's alone, {min(gains):.3f} to "
          f"{max(gains):.3f}")
    assert max(gains) < 0.1, gains


def test_the_pairs_prediction_of_a_new_condition_covers_its_truth(thresholds):
    """A measurement not yet made (two quantities at compositions the data lack): the pair fitted
    to the data predicts it, each candidate's surrogate of it from its own design runs (sharing the
    baseline's runs there). Over 20 planted pairs the truth lies within 1.96 predictive sds at least
    16 times per quantity (P(fewer) = 0.003 at the nominal 95 %), and the prediction lies nearer the
    truth than the baseline's expected value does."""
    rng = np.random.default_rng(23)
    new = (("angle", 0.2), ("Cs", 0.6))
    truth_new = expected(new) + (expected(new, A, 0.6) - expected(new)) + (expected(new, B, 1500.0) - expected(new))
    inside, nearer = np.zeros(len(new), dtype=int), np.zeros(len(new), dtype=int)
    for _ in range(20):
        y, u, design_a, sur_a, design_b, sur_b = _pair_world(rng, 0.6, 1500.0)
        base_new = simulate(rng, new)
        _, new_a = surrogates_of(rng, A, new, baseline_samples=base_new)
        _, new_b = surrogates_of(rng, B, new, baseline_samples=base_new)
        m, sd = dg.pair_predictive(sur_a, design_a, sur_b, design_b, y, u, new_a, new_b, grid_points=121)
        inside += np.abs(m - truth_new) <= 1.96 * sd
        nearer += np.abs(m - truth_new) < np.abs(expected(new) - truth_new)
    print(f"\ntruth within 1.96 sd: {inside.tolist()} of 20; nearer than the baseline: {nearer.tolist()}")
    assert (inside >= 16).all() and (nearer >= 18).all(), (inside, nearer)


def test_the_pairs_prediction_refuses_mismatched_new_quantities():
    rng = np.random.default_rng(3)
    y, u, design_a, sur_a, design_b, sur_b = _pair_world(rng, 0.6, 1500.0)
    with pytest.raises(ValueError, match="surrogates of the new quantities"):
        dg.pair_predictive(sur_a, design_a, sur_b, design_b, y, u, sur_a[:2], sur_b[:3])


def test_a_proposed_settings_observables_combine_by_root_sum_of_squares():
    from post.diagnosis_pair import combined_by_setting

    rows = [{"setting": "heap 0.75", "observable": "angle", "separation_in_noise": {"base": 3.0, "a": 0.0}},
            {"setting": "heap 0.75", "observable": "circle", "separation_in_noise": {"base": 4.0, "a": 1.0}},
            {"setting": "drop", "observable": "rebound", "separation_in_noise": {"base": 2.0, "a": 2.0}}]
    out = combined_by_setting(rows)
    # the drop tells the pair from both by 2; the heap from the baseline by 5 but from "a" by 1 only
    assert [r["setting"] for r in out] == ["drop", "heap 0.75"]
    assert out[1]["separation_in_noise"] == pytest.approx({"base": 5.0, "a": 1.0})
    assert out[1]["least_separation"] == pytest.approx(1.0) and out[1]["observables"] == ["angle", "circle"]
