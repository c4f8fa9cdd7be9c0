"""The parametric study's statistics: fits and intervals against scipy, and the claims' verdicts on
synthetic per-heap Cs with and without a planted effect (no simulation)."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from post import parametric, parametric_study


def test_linear_fit_matches_scipy_linregress():
    rng = np.random.default_rng(1)
    x = rng.uniform(1, 5, 30)
    y = 0.05 * x + rng.normal(0, 0.02, 30)
    fit = parametric_study.linear_fit(x, y)
    ref = stats.linregress(x, y)
    assert fit["beta"][1] == pytest.approx(ref.slope)
    assert fit["ci95"][1] == pytest.approx(stats.t.ppf(0.975, 28) * ref.stderr)


def test_welch_difference_matches_scipy():
    a, b = np.array([0.10, 0.14, 0.12, 0.15]), np.array([0.02, -0.01, 0.04])
    diff, ci = parametric_study.welch_difference(a, b)
    ref = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert diff - ci == pytest.approx(ref.low) and diff + ci == pytest.approx(ref.high)


TABLE = {
    "ingredient": {"density": 1300, "damping_ratio": 0.2, "youngs_modulus": 1e8, "poisson_ratio": 0.3,
                   "rolling_friction": 0.6, "sliding_friction": 0.3},
    "table3": [{"id": "case1", "A": {"density": 2600}, "B": {}}, {"id": "case2", "A": {}, "B": {"damping_ratio": 0.4}}],
    "density_friction": {"density_ratios": [1, 2, 3, 4, 5], "sliding_frictions": [0.3, 0.5]},
    "stiffness_check": {"case": "case1"},
    "paper": {"Cs": {"case1": 0.1797}},
}


def synthetic_heaps(configs, cs_of, seeds=4, noise=0.02, rng_seed=0):
    """Per-heap Cs of every distinct configuration: ``cs_of(A, B)`` plus Gaussian noise."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for key, c in parametric.by_key(configs).items():
        for seed in range(seeds):
            cs = cs_of(c["A"], c["B"]) + rng.normal(0, noise)
            rows.append({"key": key, "seed": seed, "Cs": cs, "Cs_plan_view": cs, "timestep_s": 1e-5, "steps": 1,
                         "wall_time_s": 1.0, "particle_steps_per_s": 100.0, "hard_particles": False, "n_inserted": 100, "apex_height": 0.01})
    return pd.DataFrame(rows)


def verdicts(cs_of, rng_seed=0):
    configs = parametric.configurations(TABLE, 1e-3, [1e-2])
    heaps = synthetic_heaps(configs, cs_of, rng_seed=rng_seed)
    table = parametric_study.per_configuration(configs, heaps)
    claims = parametric_study.claims(table, heaps, configs, TABLE["paper"])
    return table, {row.statistic: row for row in claims.itertuples()}


def planted(a, b):
    # density drives Cs, friction damps it; nothing else matters
    return 0.06 * (a["density"] / b["density"] - 1) * (1.3 - a["sliding_friction"])


def test_planted_density_and_friction_effects_are_found():
    table, found = verdicts(planted)
    assert found["all slopes above 0"].supported
    friction = next(v for k, v in found.items() if k.startswith("dCs/d(friction)"))
    assert friction.supported and friction.high < 0
    assert found["Cs of case2 (damping_ratio)"].supported  # a non-density case stays at 0
    assert all(v.supported for k, v in found.items() if k.startswith("Cs at stiffness"))
    assert table.set_index("id").loc["case1", "n_seeds"] == 4


def test_nothing_planted_nothing_found():
    _, found = verdicts(lambda a, b: 0.0, rng_seed=3)
    assert not found["all slopes above 0"].supported
    friction = next(v for k, v in found.items() if k.startswith("dCs/d(friction)"))
    assert not friction.supported
    assert not found["this study's Cs minus the paper's 0.1797"].supported


def test_a_planted_stiffness_effect_and_a_non_density_effect_are_found():
    def stiff_and_damped(a, b):
        return 0.1 * (a["density"] > b["density"]) * (a["youngs_modulus"] > 5e5) + 0.1 * (b["damping_ratio"] > 0.3)
    _, found = verdicts(stiff_and_damped)
    assert not next(v for k, v in found.items() if k.startswith("Cs at stiffness")).supported
    assert not found["Cs of case2 (damping_ratio)"].supported
