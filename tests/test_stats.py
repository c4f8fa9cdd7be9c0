"""post.stats against scipy, and on planted paired data."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from post import stats


def test_tost_matches_two_one_sided_t_tests_of_scipy():
    rng = np.random.default_rng(1)
    a = rng.normal(30.0, 1.0, 6)
    b = a + rng.normal(0.3, 0.5, 6)
    margin = 1.0
    test = stats.tost_paired(a, b, margin)
    d = b - a
    p_lower = sps.ttest_1samp(d, -margin, alternative="greater").pvalue
    p_upper = sps.ttest_1samp(d, margin, alternative="less").pvalue
    assert test.p_lower == pytest.approx(p_lower, rel=1e-9)
    assert test.p_upper == pytest.approx(p_upper, rel=1e-9)
    assert test.p_tost == pytest.approx(max(p_lower, p_upper), rel=1e-9)
    low, high = sps.t.interval(0.90, len(d) - 1, loc=d.mean(), scale=sps.sem(d))
    assert (test.ci_low, test.ci_high) == pytest.approx((low, high), rel=1e-9)
    # TOST at alpha passes exactly when the (1 - 2 alpha) interval lies inside the margins
    assert (test.verdict == "equivalent") == (-margin < low and high < margin)


@pytest.mark.parametrize("seed", range(5))
def test_planted_effects_inside_and_outside_the_margin(seed):
    rng = np.random.default_rng(seed)
    base = rng.normal(30.0, 2.0, 12)             # the packings: shared by both members of a pair
    noise = lambda: rng.normal(0.0, 0.2, 12)     # noqa: E731
    inside = stats.tost_paired(base + noise(), base + 0.1 + noise(), margin=1.0)
    outside = stats.tost_paired(base + noise(), base + 2.5 + noise(), margin=1.0)
    assert inside.verdict == "equivalent"
    assert outside.verdict == "different"
    assert outside.ci_low > 1.0


def test_shared_seed_offset_is_removed_by_pairing():
    rng = np.random.default_rng(7)
    base = rng.normal(0.0, 5.0, 6)  # seed-to-seed spread far above the margin
    a = base + rng.normal(0.0, 0.1, 6)
    b = base + 0.2 + rng.normal(0.0, 0.1, 6)
    paired = stats.tost_paired(a, b, margin=0.5)
    assert paired.verdict == "equivalent"
    # the same numbers analysed as independent samples resolve nothing near the margin
    welch = sps.ttest_ind(b, a, equal_var=False)
    low, high = welch.confidence_interval(0.90)
    assert high - low > 4.0


def test_too_few_seeds_leave_the_effect_unresolved():
    rng = np.random.default_rng(3)
    a = rng.normal(0.0, 1.0, 3)
    b = a + rng.normal(0.0, 1.0, 3)
    test = stats.tost_paired(a, b, margin=0.5)
    assert test.verdict == "not resolved"
    assert test.resolved_below == pytest.approx(max(abs(test.ci_low), abs(test.ci_high)))
    assert test.resolved_below > 0.5


def test_constant_differences_give_a_point_interval():
    zero = stats.tost_paired([0, 0, 0], [0, 0, 0], margin=0.01)
    assert zero.verdict == "equivalent" and zero.ci_low == zero.ci_high == 0.0
    shifted = stats.tost_paired([0, 0, 0], [1, 1, 1], margin=0.5)
    assert shifted.verdict == "different"


@pytest.mark.parametrize("a, b, margin, message", [
    ([1.0], [1.0], 1.0, "at least 2 pairs"),
    ([1.0, 2.0], [1.0], 1.0, "equal"),
    ([1.0, math.nan], [1.0, 2.0], 1.0, "NaN"),
    ([1.0, 2.0], [1.0, 2.0], 0.0, "margin must be positive"),
])
def test_degenerate_inputs_are_refused(a, b, margin, message):
    with pytest.raises(ValueError, match=message):
        stats.tost_paired(a, b, margin)


def test_paired_ratio_is_the_geometric_mean_of_ratios():
    a = np.array([100.0, 200.0, 400.0])
    b = np.array([25.0, 40.0, 100.0])
    ratio, low, high = stats.paired_ratio(a, b)
    assert ratio == pytest.approx(np.exp(np.mean(np.log(b / a))))
    assert low < ratio < high
    with pytest.raises(ValueError):
        stats.paired_ratio([1.0, 0.0], [1.0, 1.0])


def test_mean_ci95_matches_scipy():
    x = np.array([31.2, 30.1, 32.8, 31.9])
    mean, half = stats.mean_ci95(x)
    low, high = sps.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sps.sem(x))
    assert mean == pytest.approx(x.mean()) and half == pytest.approx((high - low) / 2)
    assert math.isnan(stats.mean_ci95([1.0])[1])


# ------------------------------------------------------------ paired designs and claims


@pytest.mark.parametrize("confidence", [0.95, 0.90])
def test_paired_interval_is_scipys_ttest_rel_interval(confidence):
    rng = np.random.default_rng(11)
    a = rng.normal(0.1, 0.05, 5)
    b = a + rng.normal(0.02, 0.01, 5)
    mean, low, high = stats.paired_interval(a, b, confidence)
    ref = sps.ttest_rel(b, a).confidence_interval(confidence)
    assert mean == pytest.approx((b - a).mean())
    assert (low, high) == pytest.approx((ref.low, ref.high), rel=1e-9)


@pytest.mark.parametrize("seed", range(10))
def test_pairing_removes_a_shared_seed_offset_that_an_unpaired_interval_keeps(seed):
    rng = np.random.default_rng(seed)
    packings = rng.normal(0.0, 0.08, 3)          # seed k: one packing for both configurations
    a = packings + rng.normal(0.0, 0.003, 3)
    b = packings + 0.03 + rng.normal(0.0, 0.003, 3)  # a planted effect of 3 points
    mean, low, high = stats.paired_interval(a, b)
    assert 0 < low and high - low < 0.03 and low < 0.03 < high
    welch = sps.ttest_ind(b, a, equal_var=False).confidence_interval(0.95)
    assert welch.low < 0 < welch.high             # unpaired: the effect is not even resolved from 0
    assert welch.high - welch.low > 2.5 * (high - low)
    assert stats.direction_test(b - a, +1).verdict == "supported"


def test_tost_one_sample_matches_scipy_and_is_the_paired_test_against_a_constant():
    rng = np.random.default_rng(12)
    x = rng.normal(0.19, 0.01, 4)
    test = stats.tost_one_sample(x, 0.1797, margin=0.05)
    assert test.p_lower == pytest.approx(sps.ttest_1samp(x, 0.1797 - 0.05, alternative="greater").pvalue, rel=1e-9)
    assert test.p_upper == pytest.approx(sps.ttest_1samp(x, 0.1797 + 0.05, alternative="less").pvalue, rel=1e-9)
    low, high = sps.t.interval(0.90, len(x) - 1, loc=x.mean() - 0.1797, scale=sps.sem(x))
    assert (test.ci_low, test.ci_high) == pytest.approx((low, high), rel=1e-9)
    assert test.mean_a == 0.1797 and test.mean_difference == pytest.approx(x.mean() - 0.1797)
    with pytest.raises(ValueError, match="finite"):
        stats.tost_one_sample(x, math.nan, 0.05)


@pytest.mark.parametrize("seed", range(5))
def test_one_sample_effects_inside_and_outside_the_margin(seed):
    rng = np.random.default_rng(seed)
    reference, margin = 0.1797, 0.05
    inside = stats.tost_one_sample(reference + 0.01 + rng.normal(0, 0.005, 6), reference, margin)
    outside = stats.tost_one_sample(reference - 0.10 + rng.normal(0, 0.005, 6), reference, margin)
    wide = stats.tost_one_sample(reference + rng.normal(0, 0.08, 3), reference, margin)
    assert inside.verdict == "equivalent" and inside.resolved_below < margin
    assert outside.verdict == "different" and outside.ci_high < -margin
    assert wide.verdict == "not resolved" and wide.resolved_below > margin


def test_tost_level_at_the_margin_is_at_most_alpha():
    # a true difference exactly at the margin: "equivalent" is a false claim; 3 pairs, as the studies
    rng = np.random.default_rng(0)
    hits = sum(stats.tost_one_sample(0.05 + rng.normal(0, 0.02, 3), 0.0, 0.05).verdict == "equivalent"
               for _ in range(4000))
    assert 0.03 < hits / 4000 <= 0.06  # the nominal 5 % (binomial sd 0.35 %)


def test_direction_test_matches_scipys_one_sided_t_tests():
    x = np.array([0.051, 0.060, 0.047, 0.066])
    up, down = stats.direction_test(x, +1), stats.direction_test(-x, -1)
    assert up.p_value == pytest.approx(sps.ttest_1samp(x, 0, alternative="greater").pvalue, rel=1e-9)
    assert up.p_opposite == pytest.approx(sps.ttest_1samp(x, 0, alternative="less").pvalue, rel=1e-9)
    assert down.p_value == pytest.approx(up.p_value, rel=1e-9)
    low, high = sps.t.interval(0.90, 3, loc=x.mean(), scale=sps.sem(x))
    assert (up.ci_low, up.ci_high) == pytest.approx((low, high), rel=1e-9)
    assert up.verdict == down.verdict == "supported"
    assert stats.direction_test(x, -1).verdict == "contradicted"
    assert stats.direction_test(np.array([0.01, -0.02, 0.015]), +1).verdict == "not resolved"
    assert stats.direction_test([0.1, 0.1, 0.1], +1).verdict == "supported"
    for bad in ([1.0], [1.0, math.nan]):
        with pytest.raises(ValueError):
            stats.direction_test(bad)
    with pytest.raises(ValueError, match="sign"):
        stats.direction_test([1.0, 2.0], 0)


def test_linear_fit_matches_scipy_linregress():
    rng = np.random.default_rng(1)
    x = rng.uniform(1, 5, 30)
    y = 0.05 * x + rng.normal(0, 0.02, 30)
    fit = stats.linear_fit(x, y)
    ref = sps.linregress(x, y)
    assert fit["beta"][1] == pytest.approx(ref.slope)
    assert fit["ci95"][1] == pytest.approx(sps.t.ppf(0.975, 28) * ref.stderr)


def test_block_coefficients_are_per_block_fits_and_resolve_through_block_offsets():
    rng = np.random.default_rng(4)
    ratios = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    offsets = rng.normal(0.0, 0.3, 3)  # a packing shifts all of its seed's heaps, far above the slope's effect
    x = np.tile(ratios, 3)
    blocks = np.repeat([0, 1, 2], 5)
    y = 0.02 * x + offsets[blocks] + rng.normal(0.0, 0.004, 15)
    labels, beta = stats.block_coefficients(x, y, blocks)
    assert list(labels) == [0, 1, 2] and beta.shape == (3, 2)
    for k in labels:
        ref = sps.linregress(ratios, y[blocks == k])
        assert beta[k] == pytest.approx([ref.intercept, ref.slope])
    # balanced blocks: the mean slope is the fixed-effects (one intercept per block) slope
    dummies = (blocks[:, None] == labels[None, :]).astype(float)
    fixed, *_ = np.linalg.lstsq(np.column_stack([dummies, x]), y, rcond=None)
    assert beta[:, 1].mean() == pytest.approx(fixed[-1])
    # the slope is resolved over blocks, while pooling the heaps as independent does not resolve it
    assert stats.direction_test(beta[:, 1], +1).verdict == "supported"
    pooled = stats.linear_fit(x, y)
    assert pooled["beta"][1] - pooled["ci95"][1] < 0
    with pytest.raises(ValueError, match="do not determine"):
        stats.block_coefficients([1.0, 1.0, 2.0, 2.0], [0.0, 1.0, 0.0, 1.0], [0, 0, 1, 1.5])


def test_holm_adjustment():
    p = np.array([0.01, 0.04, 0.03, 0.005, math.nan])
    # sorted 0.005, 0.01, 0.03, 0.04, nan(=1): x5, x4, x3, x2, x1, made monotone
    assert stats.holm(p) == pytest.approx([0.04, 0.09, 0.09, 0.025, 1.0])
    assert (stats.holm(p) >= np.nan_to_num(p, nan=1.0)).all()
    assert stats.holm([0.3]) == pytest.approx([0.3])


def test_holm_keeps_the_family_wise_error_rate_under_the_global_null():
    rng = np.random.default_rng(2)
    p = rng.uniform(size=(4000, 10))  # 10 true null hypotheses per family
    raw = (p < 0.05).any(axis=1).mean()
    adjusted = np.mean([(stats.holm(row) < 0.05).any() for row in p])
    assert raw > 0.35            # unadjusted: about 1 - 0.95^10 = 40 % of families claim something
    assert adjusted <= 0.06      # Holm: at most 5 %


def _sweep(rng, effect, noise=0.1, levels=(1.0, 2.0, 3.0, 4.0)):
    """Six reference seeds at x = 0 and the first three seeds at every level: the sweeps' design."""
    offsets = rng.normal(0.0, 1.0, 6)               # seed-to-seed spread, shared by a seed's heaps
    seeds = list(range(6)) + [s for _ in levels for s in range(3)]
    x = [0.0] * 6 + [v for v in levels for _ in range(3)]
    y = [offsets[s] + effect(v) + rng.normal(0.0, noise) for s, v in zip(seeds, x)]
    return np.array(seeds), np.array(x), np.array(y)


def _trend_replicates(effect, margin, n=200, seed=10):
    rng = np.random.default_rng(seed)
    return [stats.trend_equivalence(*_sweep(rng, effect), x_ref=0.0, margin=margin) for _ in range(n)]


def test_trend_equivalence_holds_everywhere_without_an_effect():
    results = _trend_replicates(lambda v: 0.0, margin=1.0)
    # a true line is refused by either of two 5 % tests (lack of fit, seeds' slopes), about
    # 1 - 0.95^2 = 9.75 % of datasets; 200 datasets: binomial 3-sigma band 0.063
    assert np.mean([not r.linear for r in results]) <= 0.0975 + 0.063
    assert np.mean([r.holds == (True, True, True, True) for r in results]) >= 0.9025 - 0.063
    assert np.mean([r.lack_of_fit_p < 0.05 for r in results]) <= 0.05 + 0.047
    assert np.mean([r.slope_heterogeneity_p < 0.05 for r in results]) <= 0.05 + 0.047


def test_trend_equivalence_refuses_seeds_whose_slopes_differ():
    # no mean shift, but each seed has its own slope (sd 0.3 per unit, three times the within-seed
    # noise per unit of x): one common slope's interval would be too narrow, and the line is refused
    rng = np.random.default_rng(12)
    refused = []
    for _ in range(200):
        slopes = rng.normal(0.0, 0.3, 6)
        seeds, x, _ = _sweep(rng, lambda v: 0.0)
        y = np.array([slopes[s] * v + rng.normal(0.0, 0.1) for s, v in zip(seeds, x)])
        fit = stats.trend_equivalence(seeds, x, y, x_ref=0.0, margin=1.0)
        refused.append(not fit.linear and not any(fit.holds) and fit.slope_heterogeneity_p < 0.05)
    assert np.mean(refused) >= 0.9


def test_trend_equivalence_stops_where_a_planted_slope_reaches_the_margin():
    # 0.5 per unit: the shift is 0.5 at x = 1 (inside +-1), 1.0 at x = 2 (on the margin), beyond it after
    results = _trend_replicates(lambda v: 0.5 * v, margin=1.0)
    linear = [r for r in results if r.linear]
    assert len(linear) >= (0.9025 - 0.063) * len(results)   # two 5 % tests (first test above)
    assert np.mean([r.holds[0] for r in linear]) >= 0.95
    # on the margin (x = 2) equivalence is declared at most at the test's level (5 %), beyond it never
    assert np.mean([r.holds[1] for r in linear]) <= 0.10
    assert not any(r.holds[2] or r.holds[3] for r in linear)
    # the interval of the shift covers the planted 0.5 at the nominal 90 %
    assert 0.85 <= np.mean([r.ci_low[0] < 0.5 < r.ci_high[0] for r in linear]) <= 0.95


def test_trend_equivalence_refuses_a_curve_it_cannot_describe():
    # flat, then a jump at the last level: no line fits, and no limit is read from one
    results = _trend_replicates(lambda v: 0.0 if v < 4 else 2.0, margin=5.0)
    assert np.mean([not r.linear and not any(r.holds) for r in results]) >= 0.95


def test_trend_equivalence_needs_three_levels_and_spare_degrees_of_freedom():
    with pytest.raises(ValueError, match="at least 2 other levels"):
        stats.trend_equivalence([0, 1, 0, 1], [0.0, 0.0, 1.0, 1.0], [1.0, 2.0, 1.1, 2.1], x_ref=0.0, margin=1.0)
    with pytest.raises(ValueError, match="no degrees of freedom"):
        stats.trend_equivalence([0, 0, 0], [0.0, 1.0, 2.0], [1.0, 2.0, 3.0], x_ref=0.0, margin=1.0)


def test_trend_equivalence_is_a_limit_under_the_line_not_model_free():
    # the limitation the README states: a concave response that reaches the margin at the first
    # level (shift sqrt(x)) mostly passes the lack-of-fit test, and the line then under-predicts
    # its shift there; with the sweeps' noise (within-seed scatter about the spread) it is declared
    # to hold at the first level in most datasets (measured about 80 %)
    rng = np.random.default_rng(14)
    held = []
    for _ in range(300):
        offsets = rng.normal(0.0, 0.3, 6)
        seeds = list(range(6)) + [s for _ in range(4) for s in range(3)]
        x = [0.0] * 6 + [v for v in (1.0, 2.0, 3.0, 4.0) for _ in range(3)]
        y = [offsets[s] + math.sqrt(v) + rng.normal(0.0, 0.95) for s, v in zip(seeds, x)]
        held.append(stats.trend_equivalence(seeds, x, y, x_ref=0.0, margin=1.0).holds[0])
    assert np.mean(held) > 0.5


@pytest.mark.parametrize("sd, margin, n, true_difference", [(1.28, 1.0, 6, 0.0), (1.28, 1.0, 18, 0.0),
                                                           (1.28, 1.0, 18, 0.5), (0.5, 0.3, 10, 0.1)])
def test_tost_power_matches_the_tests_own_rate_on_simulated_pairs(sd, margin, n, true_difference):
    # the power computed by integration against the rate at which tost_paired itself declares
    # equivalence on 4000 simulated paired samples (binomial 3-sigma band)
    rng = np.random.default_rng(7)
    hits = sum(stats.tost_paired(np.zeros(n), rng.normal(true_difference, sd, n), margin).verdict == "equivalent"
               for _ in range(4000))
    power = stats.tost_power(sd, margin, n, 0.05, true_difference)
    assert abs(hits / 4000 - power) < 3 * math.sqrt(power * (1 - power) / 4000) + 0.005


def test_tost_power_grows_with_pairs_and_falls_with_spread():
    powers = [stats.tost_power(1.0, 1.0, n) for n in (4, 8, 16, 32)]
    assert powers == sorted(powers) and powers[-1] > 0.99
    assert stats.tost_power(3.0, 1.0, 8) < stats.tost_power(1.0, 1.0, 8)
    # at a true difference on the margin the test declares equivalence at most alpha of the time
    assert stats.tost_power(1.0, 1.0, 30, true_difference=1.0) <= 0.05 + 1e-6


@pytest.mark.parametrize("sd, margin, n", [(1.0, 1.0, 1), (0.0, 1.0, 6), (1.0, 0.0, 6), (-1.0, 1.0, 6)])
def test_tost_power_refuses_degenerate_designs(sd, margin, n):
    with pytest.raises(ValueError):
        stats.tost_power(sd, margin, n)


def test_tost_power_of_a_small_spread_stays_near_one_at_many_pairs():
    # the chi2 density is narrow against the range where equivalence is possible: a quadrature over
    # the spread itself missed its peak and returned ~0 at 12+ pairs (caught by the power table's test)
    powers = [stats.tost_power(0.56, 1.0, n) for n in (6, 8, 10, 12, 15, 18, 21, 24, 30)]
    assert all(b > a - 1e-6 for a, b in zip(powers, powers[1:]))
    assert powers[0] > 0.9 and powers[-1] > 0.9999


def test_clopper_pearson_matches_its_definition_and_covers_at_its_level():
    from scipy import stats as sps

    from post.stats import clopper_pearson

    assert clopper_pearson(0, 20) == (0.0, pytest.approx(1 - 0.025 ** (1 / 20)))
    assert clopper_pearson(20, 20) == (pytest.approx(0.025 ** (1 / 20)), 1.0)
    lo, hi = clopper_pearson(7, 10)
    assert sps.binom.sf(6, 10, lo) == pytest.approx(0.025) and sps.binom.cdf(7, 10, hi) == pytest.approx(0.025)
    rng = np.random.default_rng(3)
    for p in (0.05, 0.5, 0.9):
        k = rng.binomial(30, p, 2000)
        covered = np.mean([a <= p <= b for a, b in (clopper_pearson(int(x), 30) for x in k)])
        assert covered >= 0.95
    with pytest.raises(ValueError):
        clopper_pearson(11, 10)
