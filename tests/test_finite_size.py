"""post.finite_size: the heap-size series' fit, its extrapolation and the finite-size verdict, on
planted series (a known line in N^(-1/3) plus Gaussian seed noise, generated here)."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from post import finite_size as fs

ROOT = Path(__file__).resolve().parents[1]

SIZES = (6000, 12000, 24000)


def series(rng, m_inf=32.0, slope=-130.0, sd=0.9, seeds=3, sizes=SIZES):
    n = np.repeat(sizes, seeds)
    return n, m_inf + slope * n ** (-1 / 3) + rng.normal(0.0, sd, len(n))


def test_the_extrapolation_covers_the_planted_limit_at_its_nominal_rate():
    rng = np.random.default_rng(1)
    draws, covered, covered_shift = 400, 0, 0
    for _ in range(draws):
        n, v = series(rng)
        e = fs.extrapolate(n, v)
        value, se = e.value(None)
        q = sps.t.ppf(0.975, e.dof)
        covered += abs(value - 32.0) <= q * se
        shift, se_s = e.shift(6000, 12000)
        covered_shift += abs(shift - (-130.0) * (12000 ** (-1 / 3) - 6000 ** (-1 / 3))) <= q * se_s
    print(f"\nlimit inside its 95 % t interval in {covered}/{draws}; the 6000 -> 12,000 shift in {covered_shift}/{draws}")
    # nominal 95 %: at least 92 % of 400 (P(fewer) about 0.006 at the nominal rate)
    assert covered >= 0.92 * draws and covered_shift >= 0.92 * draws


def test_the_shift_to_a_heap_of_the_same_size_is_zero():
    rng = np.random.default_rng(2)
    e = fs.extrapolate(*series(rng))
    assert e.shift(6000, 6000) == (0.0, 0.0)
    assert e.value(6000)[0] == pytest.approx(e.intercept + e.slope * 6000 ** (-1 / 3))


def test_a_series_of_two_sizes_or_without_replicates_is_refused():
    rng = np.random.default_rng(3)
    with pytest.raises(ValueError, match="at least three heap sizes"):
        fs.extrapolate(*series(rng, sizes=(6000, 12000)))
    with pytest.raises(ValueError, match="two or more seeds"):
        fs.extrapolate(*series(rng, seeds=1))
    with pytest.raises(ValueError, match="NaN"):
        fs.extrapolate([6000, 6000, 12000, 24000], [1.0, math.nan, 2.0, 3.0])


def test_a_curved_series_fails_its_lack_of_fit_test():
    rng = np.random.default_rng(4)
    n = np.repeat((3000, 6000, 12000, 24000), 4)
    t = n ** (-1 / 3)
    v = 30.0 + 4e4 * (t - 0.045) ** 2 + rng.normal(0.0, 0.1, len(n))   # strongly curved in N^(-1/3)
    assert fs.extrapolate(n, v).lack_of_fit_p < 0.01
    straight = fs.extrapolate(*series(rng, sizes=(3000, 6000, 12000, 24000), seeds=4))
    assert straight.lack_of_fit_p > 0.001


def test_the_verdict_needs_a_significant_shift_towards_the_measurement():
    towards = [{"shift": 3.0, "shift_se": 0.6, "residual": -6.0}]
    away = [{"shift": -3.0, "shift_se": 0.6, "residual": -6.0}]
    noisy = [{"shift": 3.0, "shift_se": 2.0, "residual": -6.0}]
    assert fs.size_verdict(1e-6, 0.2, towards, 0.01).artefact
    assert not fs.size_verdict(1e-6, 0.2, away, 0.01).artefact
    assert not fs.size_verdict(1e-6, 0.2, noisy, 0.01).artefact      # a larger p from noise alone
    assert not fs.size_verdict(1e-6, 0.001, towards, 0.01).artefact  # still discrepant when corrected
    assert not fs.size_verdict(0.3, 0.5, towards, 0.01).artefact     # nothing to explain


def test_a_series_table_is_fitted_drawn_and_a_two_size_table_refused(tmp_path, capsys):
    import pandas as pd

    from post import size_series

    rng = np.random.default_rng(5)
    n, v = series(rng)
    table = pd.DataFrame({"setting": "heap rubber_fraction 0", "rubber_fraction": 0.0, "particles": n, "seed": 0,
                          "angle_lab": v, "angle_slicing": v + 1.0})
    path = tmp_path / "series.csv"
    table.to_csv(path, index=False)
    out = tmp_path / "fits.csv"
    assert size_series.main(["fit", "--table", str(path), "--out", str(out), "--figure", str(tmp_path / "s.png")]) == 0
    fits = pd.read_csv(out)
    direct = fs.extrapolate(n, v).value(None)
    row = fits[fits["observable"] == "angle_lab"].iloc[0]
    assert row["at_target"] == pytest.approx(direct[0]) and row["at_target_se"] == pytest.approx(direct[1])
    assert (tmp_path / "s.png").stat().st_size > 10_000
    table[table["particles"] != 24000].to_csv(path, index=False)
    assert size_series.main(["fit", "--table", str(path), "--out", str(out)]) == 2
    assert "at least three heap sizes" in capsys.readouterr().err


def test_a_target_beyond_the_series_is_measured_in_spans():
    rng = np.random.default_rng(3)
    n, v = series(rng)
    fit = fs.extrapolate(n, v)
    ts = fs.size_variable(fit.sizes)
    span = ts.max() - ts.min()
    assert fit.spans_beyond(int(fit.sizes[1])) == 0.0                      # inside the series
    assert fit.spans_beyond(None) == pytest.approx(ts.min() / span)        # the limit: N^-1/3 = 0
    # a size one span below the smallest N^-1/3: (t_min - span)^-3 particles
    assert fit.spans_beyond((ts.min() - span) ** -3.0) == pytest.approx(1.0)
    assert fit.spans_beyond((ts.max() + 0.5 * span) ** -3.0) == pytest.approx(0.5)  # smaller than the smallest


def test_an_extrapolation_beyond_the_allowed_spans_separates_nothing():
    towards = [{"shift": 3.0, "shift_se": 0.6, "residual": -6.0}]
    inside = fs.size_verdict(1e-6, 0.2, towards, 0.01, spans_beyond=0.8, max_spans=1.0)
    assert inside.artefact and inside.supported and not inside.unseparated
    beyond = fs.size_verdict(1e-6, 0.2, towards, 0.01, spans_beyond=1.7, max_spans=1.0)
    assert not beyond.artefact and not beyond.supported and beyond.unseparated
    # beyond, but heap size does not move the misfit towards the measurement: nothing to separate
    away = [{"shift": -3.0, "shift_se": 0.6, "residual": -6.0}]
    assert not fs.size_verdict(1e-6, 0.2, away, 0.01, spans_beyond=1.7, max_spans=1.0).unseparated


def test_the_size_power_finds_a_planted_size_and_not_a_null():
    """The paper's sand series (docs/data/size_series_sand_default.csv: its lines and seed
    covariance) as emulator, drawn at the truth of tests/truths/sand-heap-12000.yaml (twice the
    diagnosis's heap; measured at 2000 datasets by ``python -m post.size_series power``: named 0.928,
    CP 95 % 0.916-0.939, docs/diagnosis-rule.md), names finite heap size in most datasets, at the
    diagnosis's own size almost never, and with the size unstated (the limit, beyond the series)
    never: then it is 'not separated'."""
    import pandas as pd

    from post import diagnosis, size_series
    from post.stats import clopper_pearson

    table = pd.read_csv(ROOT / "docs" / "data" / "size_series_sand_default.csv")
    emulator = size_series.emulator_from_table(table, ["angle_lab", "angle_slicing"])
    assert emulator.seed_cov.shape == (2, 2) and emulator.seed_cov[0, 0] > 0
    thresholds = diagnosis.load_thresholds(ROOT / "decks" / "diagnosis.yaml")
    rng = np.random.default_rng(11)
    args = dict(layout=[6000] * 3 + [12000, 24000], diagnosis_particles=6000, noise=np.array([1.0, 1.0]),
                replicates=3, thresholds=thresholds, datasets=300)
    planted = size_series.size_power(emulator, truth_particles=12000, stated=True, rng=rng, **args)
    null = size_series.size_power(emulator, truth_particles=6000, stated=True, rng=rng, **args)
    unstated = size_series.size_power(emulator, truth_particles=12000, stated=False, rng=rng, **args)
    print(f"named: planted {planted['named']:.3f} {clopper_pearson(round(planted['named'] * 300), 300)}, "
          f"null {null['named']:.3f}, unstated {unstated['named']:.3f} (not separated {unstated['not_separated']:.3f})")
    assert planted["named"] >= 0.8
    assert null["named"] <= 0.02
    assert unstated["named"] == 0.0 and unstated["not_separated"] >= 0.8


def test_the_size_checks_shift_is_welchs_and_refuses_a_single_heap():
    small, large = np.array([24.0, 25.0, 26.0]), np.array([28.0, 28.5, 29.0])
    shift, se, significant = fs.shift_between(small, large)
    assert shift == pytest.approx(3.5)
    assert se == pytest.approx(math.sqrt(1.0 / 3 + 0.25 / 3))
    assert significant
    assert not fs.shift_between(small, small + 0.1)[2]
    with pytest.raises(ValueError, match="two or more heaps"):
        fs.shift_between(small, large[:1])
