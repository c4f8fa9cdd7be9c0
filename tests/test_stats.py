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
