"""The diagnosis's held-out design: leave-one-condition-out predictions (post.diagnosis.cross_validated).

Planted problems on a known linear response plus Gaussian seed noise, no simulation: the held-out
prediction of a condition must come from a fit that never saw it.
"""

import numpy as np
import pytest

from post import diagnosis

DESIGN = diagnosis.design_points(0.0, 3.0, 4, include=0.0)


def surrogates(slopes, rng, sd=0.01, seeds=3):
    """One quadratic surrogate per measurement of the response slope * x, from noisy seeds."""
    return [diagnosis.fit_surrogate(DESIGN.points, [a * x + sd * rng.standard_normal(seeds) for x in DESIGN.points])
            for a in slopes]


def test_each_condition_is_predicted_by_a_fit_that_never_saw_it():
    rng = np.random.default_rng(4)
    sur = surrogates([1.0, 1.0, 1.0], rng)
    u = np.full(3, 0.05)
    consistent = np.array([1.5, 1.5, 1.5])
    held = diagnosis.cross_validated(sur, consistent, u, ["a", "b", "c"], DESIGN, 0.95)
    assert held.rmse_fitted < 1.5 < held.rmse_baseline     # the baseline x = 0 is 30 noise units off
    assert held.gain > 10
    # condition c alone says x = 3: the others' fit (x = 1.5) predicts it badly; an in-sample fit
    # would have absorbed part of it
    outlier = np.array([1.5, 1.5, 3.0])
    held = diagnosis.cross_validated(sur, outlier, u, ["a", "b", "c"], DESIGN, 0.95)
    assert abs(held.z_fitted[2]) > 20
    in_sample = diagnosis.fit_parameter(sur, outlier, u, np.ones(3, bool), DESIGN, confidence=0.95)
    mean, sd = diagnosis.predictive(sur, in_sample)
    assert abs(held.z_fitted[2]) > 1.3 * abs((mean[2] - 3.0) / np.hypot(0.05, sd[2]))   # 24 against 17


def test_measurements_of_one_condition_are_held_out_together():
    rng = np.random.default_rng(5)
    # two measurements at condition "a" respond, the one at "b" does not: holding out "a" leaves only
    # "b", which cannot fix x, so both of "a" are predicted from the prior (uniform on [0, 3]: mean
    # 1.5), 1.3 off, against u = 0.05 and a seed noise of 0.01; held out one at a time, the other
    # "a" would pin x = 2.8 and z = 0
    sur = surrogates([1.0, 1.0, 0.0], rng)
    u = np.full(3, 0.05)
    held = diagnosis.cross_validated(sur, np.array([2.8, 2.8, 0.0]), u, ["a", "a", "b"], DESIGN, 0.95)
    assert held.z_fitted[0] == pytest.approx(held.z_fitted[1], rel=0.05)
    assert held.z_fitted[0] == pytest.approx(-1.3 / 0.05, rel=0.1)


def test_a_vague_prediction_earns_no_gain_from_its_spread():
    # the candidate moves only condition "a" (slope 10); "b" and "c" say nothing about it. Held out,
    # "a" is predicted from the prior: mean 15 against the measured 3, worse than the baseline's 0.
    # Scored with the parameter's spread (sd 10 x 3 / sqrt(12) = 8.7) that prediction would have
    # z = 1.4 against the baseline's 60, and a candidate that nothing else constrains would "gain" 40
    rng = np.random.default_rng(7)
    sur = surrogates([10.0, 0.0, 0.0], rng)
    u = np.full(3, 0.05)
    held = diagnosis.cross_validated(sur, np.array([3.0, 0.0, 0.0]), u, ["a", "b", "c"], DESIGN, 0.95)
    assert abs(held.z_baseline[0]) == pytest.approx(60, rel=0.05)
    assert abs(held.z_fitted[0]) > abs(held.z_baseline[0])
    assert held.gain < 1.0


def test_a_single_condition_has_nothing_to_hold_out():
    rng = np.random.default_rng(6)
    sur = surrogates([1.0, 1.0], rng)
    assert diagnosis.cross_validated(sur, np.array([1.5, 1.5]), np.full(2, 0.05), ["a", "a"], DESIGN, 0.95) is None


def test_unmoved_measurements_dilute_the_gain_but_not_the_gain_over_moved_ones():
    """Three responding conditions, then the same with six measurements no candidate moves (slope
    0, measured at the baseline within noise): ``gain`` falls towards 1, ``gain_moved`` (the
    reported statistic over the moved measurements) does not change."""
    rng = np.random.default_rng(11)
    u_moved = np.full(3, 0.05)
    y_moved = np.array([1.5, 1.5, 1.5])
    sur = surrogates([1.0, 1.0, 1.0], rng)
    alone = diagnosis.cross_validated(sur, y_moved, u_moved, ["a", "b", "c"], DESIGN, 0.95)
    idle = surrogates([0.0] * 6, np.random.default_rng(12))
    y_idle = 0.05 * np.random.default_rng(13).standard_normal(6)
    labels = ["a", "b", "c", "a", "b", "c", "a", "b", "c"]
    both = diagnosis.cross_validated(sur + idle, np.concatenate([y_moved, y_idle]), np.full(9, 0.05), labels,
                                     DESIGN, 0.95)
    assert list(both.moved_measurements) == [True] * 3 + [False] * 6
    assert alone.gain > 10 and both.gain < alone.gain / 1.5
    assert both.gain_moved == pytest.approx(alone.gain_moved, rel=0.05)
    assert alone.gain_moved == pytest.approx(alone.gain)
