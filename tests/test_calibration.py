"""The rolling-friction calibration's logic with the heap run stubbed, and its interval on planted data.

The heaps are replaced by a known angle-against-rolling-friction curve plus seed noise, so every
branch (calibrated, not converged, unreachable, saturating, no slope at an end) is reached on
purpose; the physics of the heaps is tested elsewhere with real LIGGGHTS runs.
"""

import copy
import math

import numpy as np
import pytest
from scipy import stats

from post import config
from post.calibration import inverse_prediction
from post.repose_study import calibrate_rolling


@pytest.fixture(scope="module")
def tables(root):
    return config.load_tables(root, "default")


def _stub(curve, seed_offsets, no_slope_below=None):
    """A heap run whose laboratory angle is ``curve(rf) + seed_offsets[seed]`` (deg)."""
    calls = []

    def run(tables, case_id, seed, restitution, runs_root, rolling):
        (rf,) = rolling.values()
        calls.append(rf)
        flat = no_slope_below is not None and rf < no_slope_below
        angle = None if flat else float(curve(rf) + seed_offsets[seed])
        return {"no_slope": flat, "angle_lab_deg": angle, "angle_slicing_deg": None if flat else angle + 7.0,
                "angle_conefit_deg": None if flat else angle + 6.5, "angle_slicing_c2max_deg": None if flat else angle + 9}

    run.calls = calls
    return run


def _with(tables, target=31.1, tolerance=1.0, max_evaluations=5, seeds=3):
    t = copy.deepcopy(tables)
    t["measured_repose"]["angles_deg"]["sand"].update(value=target, operator="lab")
    t["repose"]["calibration"].update(angle_tolerance_deg=tolerance, max_evaluations=max_evaluations)
    t["scale"]["repose"]["seeds"] = seeds
    return t


OFFSETS = [0.4, -0.3, -0.1, 0.2, -0.25, 0.05]


def test_regula_falsi_converges_on_a_known_curve(tables, tmp_path):
    curve = lambda rf: 18.0 + 12.0 * rf  # noqa: E731  (31.1 deg at rf = 1.0917 - mean offset / 12)
    run = _stub(curve, OFFSETS)
    result = calibrate_rolling(_with(tables, tolerance=0.05), "sand", {}, tmp_path, run=run)
    assert result["status"] == "calibrated" and result["operator"] == "lab"
    truth = (31.1 - 18.0 - np.mean(OFFSETS[:3])) / 12.0
    assert result["rolling_friction"] == pytest.approx(truth, abs=0.05 / 12 + 1e-9)
    # beyond the scan (0.2, the table's 0.7 and 1.2) the iteration ran
    assert len(result["evaluations"]) > 3
    low, high = result["ci95_seed_noise"]
    assert low < result["rolling_friction"] < high  # a linear curve with small noise: a two-sided interval
    assert result["ci95"][0] <= low and (result["ci95"][1] is None or result["ci95"][1] >= high)


def test_not_converged_reports_the_best_value(tables, tmp_path):
    curve = lambda rf: 18.0 + 25.0 * math.sqrt(rf)  # noqa: E731
    result = calibrate_rolling(_with(tables, target=40.0, tolerance=0.001, max_evaluations=4), "sand", {}, tmp_path,
                               run=_stub(curve, OFFSETS))
    assert result["status"] == "not_converged"
    assert len(result["evaluations"]) == 4
    assert abs(result["angle_lab_deg"] - 40.0) < 1.0


def test_unreachable_target_reports_the_range(tables, tmp_path):
    result = calibrate_rolling(_with(tables, target=60.0), "sand", {}, tmp_path,
                               run=_stub(lambda rf: 20.0 + 5.0 * rf, OFFSETS))
    assert result["status"] == "unreachable" and result["rolling_friction"] is None
    assert "21.0-26.0 deg" in result["message"]


def test_a_saturating_angle_gives_a_one_sided_interval(tables, tmp_path):
    # the angle grows until rf = 0.6 and is flat beyond: a target on the plateau's edge is met
    # at about 0.6 or anywhere above it, so the interval has no upper end
    curve = lambda rf: 20.0 + 18.0 * min(rf, 0.6)  # noqa: E731
    noisy = [1.5, -1.2, 0.3, -0.8, 1.0, -0.4]
    result = calibrate_rolling(_with(tables, target=30.6, tolerance=0.3, seeds=6), "sand", {}, tmp_path,
                               run=_stub(curve, noisy))
    assert result["status"] in ("calibrated", "not_converged")
    low, high = result["ci95"]
    assert high is None and low is not None and low < 0.7, result["ci95"]
    assert "at least" in result["interval_text"]


def test_no_slope_at_the_low_end_bisects(tables, tmp_path):
    curve = lambda rf: 18.0 + 12.0 * rf  # noqa: E731
    run = _stub(curve, OFFSETS, no_slope_below=0.3)
    result = calibrate_rolling(_with(tables, target=24.0, tolerance=0.2), "sand", {}, tmp_path, run=run)
    first = result["evaluations"][0]
    assert first["rolling_friction"] == 0.2 and first["n_no_slope"] == 3
    assert math.isnan(first["angle_lab_deg"])  # never a placeholder number
    # the step after the scan, between 0.2 (no slope) and 0.7, is the midpoint
    assert result["evaluations"][3]["rolling_friction"] == pytest.approx(0.45)
    assert result["status"] == "calibrated"
    assert result["rolling_friction"] == pytest.approx((24.0 - 18.0 - np.mean(OFFSETS[:3])) / 12.0, abs=0.02)


def test_fieller_interval_covers_the_truth_at_its_level():
    # planted: angle = 20 + 10 x + seed effect + noise at three inputs, six seeds (paired)
    rng = np.random.default_rng(3)
    x = np.repeat([0.4, 0.7, 1.0], 6)
    seed = np.tile(np.arange(6), 3)
    truth = (27.0 - 20.0) / 10.0
    hits = 0
    trials = 400
    for _ in range(trials):
        y = 20.0 + 10.0 * x + rng.normal(0, 2.0, 6)[seed] + rng.normal(0, 0.8, len(x))
        low, high = inverse_prediction(x, y, seed, 27.0, bounds=(0.2, 1.2)).ci95
        hits += (low or 0.2) <= truth <= (high or 1.2)
    # 95 % nominal: the binomial 99.9 % range for 400 trials is about 0.91-0.98
    assert 0.91 <= hits / trials <= 0.985, hits / trials


def test_pairing_removes_the_seed_offset():
    # a seed effect of sd 3 deg would swamp a 1-deg-per-0.1 slope without the blocks
    rng = np.random.default_rng(5)
    x = np.repeat([0.5, 0.6], 5)
    seed = np.tile(np.arange(5), 2)
    y = 25.0 + 10.0 * x + rng.normal(0, 3.0, 5)[seed] + rng.normal(0, 0.2, 10)
    blocked = inverse_prediction(x, y, seed, 30.5, bounds=(0.2, 1.2))
    unpaired = stats.linregress(x, y)
    assert blocked.slope_se < 0.3 * unpaired.stderr
    # the level is not sharpened by pairing: a new set of packings shifts the whole curve, so
    # the interval is wider than the slope alone would make it
    same_level = inverse_prediction(x, y - np.array([y[seed == s].mean() for s in seed]) + y.mean(), seed, 30.5,
                                    bounds=(0.2, 1.2))
    width = lambda ci: (ci[1] or 1.2) - (ci[0] or 0.2)  # noqa: E731
    assert width(same_level.ci95) < 0.5 * width(blocked.ci95)


def test_refuses_degenerate_designs():
    with pytest.raises(ValueError, match="two distinct inputs"):
        inverse_prediction([0.5, 0.5], [20, 21], [0, 1], 20.5)
    with pytest.raises(ValueError, match="balanced"):
        inverse_prediction([0.5, 0.5, 0.7], [20, 21, 22], [0, 1, 0], 20.5)
    with pytest.raises(ValueError, match="finite"):
        inverse_prediction([0.5, 0.7], [20, math.nan], [0, 0], 20.5)


def test_the_calibration_figure_is_drawn(tables, tmp_path):
    from post.repose_study import plot_calibration

    curve = lambda rf: 20.0 + 18.0 * min(rf, 0.6)  # noqa: E731
    result = calibrate_rolling(_with(tables, target=30.6, tolerance=0.3, seeds=6), "sand", {}, tmp_path,
                               run=_stub(curve, [1.5, -1.2, 0.3, -0.8, 1.0, -0.4], no_slope_below=0.25))
    plot_calibration(result, tmp_path / "calibration.png")
    assert (tmp_path / "calibration.png").stat().st_size > 10_000
