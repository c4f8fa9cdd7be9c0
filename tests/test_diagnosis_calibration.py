"""Calibration of the diagnosis's decision rule (post.diagnosis) on a layout like the paper's data.

Pure Python: the "simulation" is a known response plus Gaussian seed noise generated here, with the
default scale's design (a baseline of 3 seeds, 4 spaced design points, 2 heaps per spaced point,
every drop seed), and the diagnosis sees only per-seed values and measured values. The layout:

    0  rebound, sand bead, 340 mm       measured 170.0 +- 1.0 mm   baseline 169.6, seed sd 0.5
    1  rebound, rubber bead, 340 mm              31.9 +- 1.0 mm             31.9,          0.5
    2  sand heap, laboratory angle               31.1 +- 1.0 deg            24.7,          0.9
    3  50/50 heap, sand fraction, circle        0.699 +- 0.02              0.555,        0.008
    4  50/50 heap, sand fraction, ring          0.321 +- 0.02              0.421,        0.020

(the paper's measurements and the default-scale baseline, docs/diagnosis.md); the
circle and ring of one heap are anti-correlated (rho = -0.6), as the two fractions of one slice are.
Each rate is printed with its Clopper-Pearson 95 % interval (pytest -s).
"""

from __future__ import annotations

import numpy as np
import pytest

from post import diagnosis as dg
from post.stats import clopper_pearson

LABELS = ("drop sand", "drop rubber", "heap 0", "heap 0.5", "heap 0.5")
MEASURED = np.array([170.0, 31.9, 31.1, 0.699, 0.321])
U = np.array([1.0, 1.0, 1.0, 0.02, 0.02])
BASELINE = np.array([169.6, 31.9, 24.7, 0.555, 0.421])
SEED_SD = np.array([0.5, 0.5, 0.9, 0.008, 0.020])
RHO = -0.6
#: the seed-noise correlation of the five quantities: circle and ring are read off the same heaps
SEED_CORRELATION = np.eye(5)
SEED_CORRELATION[3, 4] = SEED_CORRELATION[4, 3] = RHO
HEAPS = np.array([False, False, True, True, True])
BASE_SEEDS, HEAP_SEEDS, SPACED = 3, 2, 4


@pytest.fixture(scope="module")
def thresholds(root):
    return dg.load_thresholds(root / "decks" / "diagnosis.yaml")


def rate(what: str, k: int, n: int) -> str:
    lo, hi = clopper_pearson(k, n)
    return f"{what}: {k}/{n} = {k / n:.3f} (95 % CI {lo:.3f}-{hi:.3f})"


class Candidate:
    """A one-parameter candidate of known response: ``effect`` (5,) per unit of x, on [low, high]."""

    def __init__(self, name, effect, low=0.0, high=1.5, baseline=0.0):
        self.name, self.effect = name, np.asarray(effect, dtype=float)
        self.design = dg.design_points(low, high, SPACED, include=baseline)

    def expected(self, x: float) -> np.ndarray:
        return BASELINE + self.effect * (x - self.design.baseline)


IDLE = Candidate("idle", np.zeros(5))
#: acts on the heaps as the paper's misfit asks: the sand angle up, the circle up, the ring down
HEAP_CAUSE = Candidate("heap_cause", [0.0, 0.0, 6.4, 0.144, -0.100])


def draw_seeds(rng, mean: np.ndarray, n: int) -> np.ndarray:
    """(n, 5) per-seed values: ``mean`` plus correlated seed noise."""
    cov = SEED_CORRELATION * np.outer(SEED_SD, SEED_SD)
    return rng.multivariate_normal(mean, cov, size=n)


def design_runs(rng, cand: Candidate, baseline_runs: np.ndarray) -> list[list[np.ndarray]]:
    """Per quantity, per design point, the per-seed values (the baseline's runs at its point)."""
    per_point = []
    for x in cand.design.points:
        if x == cand.design.baseline:
            per_point.append([baseline_runs[:, i] for i in range(5)])
            continue
        drops = draw_seeds(rng, cand.expected(x), BASE_SEEDS)
        heaps = draw_seeds(rng, cand.expected(x), HEAP_SEEDS)
        per_point.append([heaps[:, i] if HEAPS[i] else drops[:, i] for i in range(5)])
    return [[point[i] for point in per_point] for i in range(5)]


def pooled_correlation(cand: Candidate, runs, surrogates) -> np.ndarray:
    """The surrogates' error correlation as the workflow estimates it (`dg.pooled_correlation`)."""
    return dg.pooled_correlation(cand.design.points, runs, surrogates, LABELS).matrix


def assess(rng, cand: Candidate, y: np.ndarray, thresholds, baseline_runs=None):
    baseline_runs = draw_seeds(rng, BASELINE, BASE_SEEDS) if baseline_runs is None else baseline_runs
    runs = design_runs(rng, cand, baseline_runs)
    sur = [dg.fit_surrogate(cand.design.points, runs[i]) for i in range(5)]
    rho = pooled_correlation(cand, runs, sur)
    base = dg.residuals(y, U, [baseline_runs[:, i] for i in range(5)], flag_z=thresholds.flag_z)
    return base, dg.assess_candidate(cand.name, sur, y, U, LABELS, cand.design, thresholds, correlation=rho)


def test_an_idle_candidate_under_the_papers_misfit_is_rarely_decisive_and_never_named(thresholds):
    rng = np.random.default_rng(2812)
    draws, decisive, named, at_end = 500, 0, 0, 0
    bfs = []
    for _ in range(draws):
        y = MEASURED + rng.normal(0.0, U)
        base, r = assess(rng, IDLE, y, thresholds)
        decision = dg.name_cause(base, [r], thresholds)
        bfs.append(r.evidence.log10_bayes)
        decisive += r.evidence.log10_bayes >= thresholds.decisive_log10_bayes
        named += decision.named_cause is not None
        at_end += r.fit.kind != "two-sided"
    print(f"\nidle candidate, paper-like misfit: {rate('decisive', decisive, draws)}; "
          f"{rate('named', named, draws)}; median log10 BF {np.median(bfs):.2f}, max {max(bfs):.2f}")
    assert decisive <= 0.05 * draws
    assert named == 0


def test_a_planted_heap_cause_is_named(thresholds):
    rng = np.random.default_rng(2813)
    draws, named, covered = 200, 0, 0
    for _ in range(draws):
        y = HEAP_CAUSE.expected(1.0) + rng.normal(0.0, U)
        base, r = assess(rng, HEAP_CAUSE, y, thresholds)
        decision = dg.name_cause(base, [r, assess(rng, IDLE, y, thresholds)[1]], thresholds)
        named += decision.named_cause == "heap_cause"
        covered += r.fit.low <= 1.0 <= r.fit.high
    print(f"\nplanted heap cause at x = 1: {rate('named', named, draws)}; {rate('truth in the 95 % interval', covered, draws)}")
    assert named >= 0.9 * draws
    assert covered >= 0.9 * draws


@pytest.mark.parametrize("extra", [0.0, 0.05], ids=["correct model", "unexplained ring discrepancy"])
def test_interval_coverage_with_and_without_a_discrepancy_no_candidate_has(thresholds, extra):
    """The truth x = 1 inside the 95 % interval at least 90 % of the time, also when the ring
    carries a discrepancy of 2.5 noise units that the candidate's physics cannot produce (the
    fitted discrepancy widens the interval instead of the fit bending to it)."""
    rng = np.random.default_rng(2814 + int(extra * 100))
    draws, covered, taus = 200, 0, []
    offset = np.array([0.0, 0.0, 0.0, 0.0, extra])
    for _ in range(draws):
        y = HEAP_CAUSE.expected(1.0) + offset + rng.normal(0.0, U)
        _, r = assess(rng, HEAP_CAUSE, y, thresholds)
        covered += r.fit.low <= 1.0 <= r.fit.high
        taus.append(r.fit.tau)
    print(f"\nextra ring discrepancy {extra}: {rate('truth in the 95 % interval', covered, draws)}; "
          f"fitted discrepancy tau median {np.median(taus):.2f} noise units")
    assert covered >= 0.9 * draws


# --------------------------------------------------------------------------- each naming rule is needed


def _named_case(thresholds):
    """A planted heap cause that is named under every rule (a fixed draw), and its baseline."""
    rng = np.random.default_rng(7)
    y = HEAP_CAUSE.expected(1.0) + rng.normal(0.0, U)
    base, r = assess(rng, HEAP_CAUSE, y, thresholds)
    assert dg.name_cause(base, [r], thresholds).named_cause == "heap_cause"
    return base, r


def _without(rule):
    return tuple(x for x in dg.RULES if x != rule)


def _broken(r: dg.CandidateResult, rule: str, thresholds) -> list[dg.CandidateResult]:
    """The named case with exactly the input of ``rule`` made to fail it (and a rival for the margin)."""
    import dataclasses as dc

    h = r.heldout
    if rule == "fits":
        return [dc.replace(r, fit=dc.replace(r.fit, rejected=True, p_value=1e-4))]
    if rule == "decisive":
        return [dc.replace(r, evidence=dc.replace(r.evidence, log10_bayes=thresholds.decisive_log10_bayes - 0.5))]
    if rule == "testable":
        ratio = h.prior_sd_ratio.copy()
        ratio[int(np.flatnonzero(h.moved)[0])] = 0.95
        return [dc.replace(r, heldout=dc.replace(h, prior_sd_ratio=ratio))]
    if rule == "predicts_each":
        p = h.p_condition.copy()
        p[0] = thresholds.discrepancy_p / 10
        return [dc.replace(r, heldout=dc.replace(h, p_condition=p))]
    if rule == "gain":
        return [dc.replace(r, heldout=dc.replace(h, gain=thresholds.min_heldout_gain - 0.2))]
    if rule == "margin":
        twin = dc.replace(r, name="twin", evidence=dc.replace(r.evidence, log10_marginal=r.evidence.log10_marginal - 1.0))
        return [r, twin]
    raise KeyError(rule)


@pytest.mark.parametrize("rule,reason", [("fits", dg.MISSPECIFIED), ("decisive", dg.NOT_EXPLAINED),
                                         ("testable", dg.NOT_TESTABLE), ("predicts_each", dg.NOT_PREDICTED),
                                         ("gain", dg.NOT_PREDICTED), ("margin", dg.NOT_SEPARATED)])
def test_each_naming_rule_is_needed(thresholds, rule, reason):
    """With one rule's input failing, the candidate is not named, for that rule's reason; with that
    rule removed from `name_cause`, the same candidate is named: no rule is idle."""
    base, r = _named_case(thresholds)
    broken = _broken(r, rule, thresholds)
    decision = dg.name_cause(base, broken, thresholds)
    assert decision.named_cause is None and decision.reason == reason
    assert dg.name_cause(base, broken, thresholds, rules=_without(rule)).named_cause == "heap_cause"


def test_a_misfit_rival_with_decisive_evidence_counts_for_the_margin(thresholds):
    """The margin is checked against every candidate with decisive evidence, not only those that
    would themselves qualify: a rival that fails its held-out gain still blocks the naming."""
    import dataclasses as dc

    base, r = _named_case(thresholds)
    rival = dc.replace(r, name="rival", evidence=dc.replace(r.evidence, log10_marginal=r.evidence.log10_marginal - 1.0),
                       heldout=dc.replace(r.heldout, gain=1.0))
    decision = dg.name_cause(base, [r, rival], thresholds)
    assert decision.reason == dg.NOT_SEPARATED and decision.runner_up == "rival"


#: acts on the mixture heap alone (circle up, ring down): held out there, nothing informs it
MIXTURE_ONLY = dict(effect=[0.0, 0.0, 0.0, 0.144, -0.100])


@pytest.mark.parametrize("high", [0.6, 1.2, 3.6], ids=["range/2", "range", "range x3"])
def test_a_candidate_on_one_setting_is_not_testable_whatever_its_range(thresholds, high):
    """The gaming the held-out gain allowed: a candidate moving one setting only is predicted there
    from its prior, so a range narrowed around the truth "gains". Under the rules it is consistent
    but not testable for every range; without the testability rule the narrow range is named."""
    rng = np.random.default_rng(99)
    cand = Candidate("mixture_only", low=0.0, high=high, **MIXTURE_ONLY)
    truth = 0.5
    y = BASELINE + np.array(MIXTURE_ONLY["effect"]) * truth + rng.normal(0.0, U)
    y[2] = BASELINE[2] + rng.normal(0.0, U[2])   # the sand heap as the baseline has it
    base, r = assess(rng, cand, y, thresholds)
    decision = dg.name_cause(base, [r], thresholds)
    print(f"\nmixture-only candidate on [0, {high}]: held-out gain {r.heldout.gain:.2f}, verdict {decision.reason}")
    assert base.p_value < thresholds.discrepancy_p
    assert decision.named_cause is None and decision.reason == dg.NOT_TESTABLE
    if high == 0.6:
        assert dg.name_cause(base, [r], thresholds, rules=_without("testable")).named_cause == "mixture_only"


@pytest.mark.parametrize("high", [1.2, 1.5, 4.5], ids=["narrowed", "range", "range x3"])
def test_a_testable_verdict_does_not_change_with_the_range(thresholds, high):
    """The same planted heap cause (x = 1), diagnosed over [0, 1.5], over a range narrowed to
    [0, 1.2] (the baseline and the truth still in it, as every range must hold its baseline) and
    one widened three times: named each time, its interval holding the truth."""
    rng = np.random.default_rng(123)
    y = HEAP_CAUSE.expected(1.0) + rng.normal(0.0, U)
    cand = Candidate("heap_cause", HEAP_CAUSE.effect, low=0.0, high=high)
    base, r = assess(rng, cand, y, thresholds)
    decision = dg.name_cause(base, [r], thresholds)
    print(f"\nheap cause on [0, {high}]: log10 BF {r.evidence.log10_bayes:.1f}, gain {r.heldout.gain:.2f}, "
          f"x {r.fit.best:.3f} [{r.fit.low:.3f}, {r.fit.high:.3f}]")
    assert decision.named_cause == "heap_cause", (decision.reason, decision.verdicts)
    assert r.fit.low <= 1.0 <= r.fit.high
