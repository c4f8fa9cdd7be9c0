"""The parametric study's claims on synthetic per-heap Cs (no simulation): the design's pairing by
seed, planted effects found and absent ones not, verdicts of the claims of no effect against their
margins, Holm's family verdicts, and the summary step end to end on synthetic heap JSON files."""

import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from post import parametric, parametric_study
from post.tables import load_table

TABLE = {
    "ingredient": {"density": 1300, "damping_ratio": 0.2, "youngs_modulus": 1e8, "poisson_ratio": 0.3,
                   "rolling_friction": 0.6, "sliding_friction": 0.3},
    "table3": [{"id": "case1", "A": {"density": 2600}, "B": {}}, {"id": "case2", "A": {}, "B": {"damping_ratio": 0.4}}],
    "density_friction": {"density_ratios": [1, 2, 3, 4, 5], "sliding_frictions": [0.3, 0.5]},
    "stiffness_check": {"case": "case1"},
    "paper": {"Cs": {"case1": 0.1797}},
}
MARGINS = {"marginal": 0.05, "stiffness": 0.03, "paper": 0.05}
CONFIGS = parametric.configurations(TABLE, 1e-3, [1e-2])


def synthetic_heaps(configs, cs_of, seeds=4, noise=0.01, offset=0.0, rng_seed=0):
    """Per-heap Cs of every distinct configuration: ``cs_of(A, B)``, plus an offset per seed shared
    by every configuration (seed k is one packing for all, as ``heap.case_seeds``), plus noise."""
    rng = np.random.default_rng(rng_seed)
    shared = rng.normal(0, offset, seeds) if offset else np.zeros(seeds)
    rows = []
    for key, c in parametric.by_key(configs).items():
        for seed in range(seeds):
            cs = cs_of(c["A"], c["B"]) + shared[seed] + rng.normal(0, noise)
            rows.append({"key": key, "seed": seed, "Cs": cs, "Cs_plan_view": cs, "timestep_s": 1e-5, "steps": 1,
                         "wall_time_s": 1.0, "particle_steps_per_s": 100.0, "hard_particles": False, "n_inserted": 100,
                         "apex_height": 0.01})
    return pd.DataFrame(rows)


def claims_of(heaps, margins=MARGINS, configs=CONFIGS):
    table = parametric_study.per_configuration(configs, heaps)
    return table, parametric_study.claims(table, heaps, configs, TABLE["paper"], "Cs", margins)


def row(claims, start, role=None):
    hits = claims[claims["statistic"].str.startswith(start) & ((claims["role"] == role) if role else True)]
    assert len(hits) == 1, (start, list(claims["statistic"]))
    return hits.iloc[0]


def planted(a, b):
    # density drives Cs, friction damps it; nothing else matters
    return 0.06 * (a["density"] / b["density"] - 1) * (1.3 - a["sliding_friction"])


def test_planted_density_and_friction_effects_are_found_through_a_shared_seed_offset():
    # the seeds' packings shift every configuration alike by far more than the per-heap noise
    table, claims = claims_of(synthetic_heaps(CONFIGS, planted, offset=0.05, noise=0.005))
    density = row(claims, "all 2 friction levels' slopes above 0", "claim")
    assert density.verdict == "supported" and density.p_value < 0.05
    friction = row(claims, "dCs/d(friction)", "claim")
    assert friction.verdict == "supported" and friction.high < 0
    # the non-density case is equivalent to identical ingredients (paired by seed), the stiffness factor to the grid's
    marginal = row(claims, "Cs of case2 (damping_ratio) minus identical ingredients", "claim")
    assert marginal.verdict == "equivalent" and marginal.margin == 0.05
    assert row(claims, "Cs at stiffness x0.01 minus x0.001", "claim").verdict == "equivalent"
    assert table.set_index("id").loc["case1", "n_seeds"] == 4


def test_per_seed_slopes_are_the_pooled_slope_with_the_interval_of_the_seeds():
    heaps = synthetic_heaps(CONFIGS, planted, offset=0.05, noise=0.005, rng_seed=2)
    _, claims = claims_of(heaps)
    part = row(claims, "slope dCs/d(ratio) at sliding friction 0.3", "part")
    level = [c for c in CONFIGS if c["study"] == "density_friction" and c["sliding_friction"] == 0.3]
    ratio = {c["key"]: c["density_ratio"] for c in level}
    sub = heaps[heaps["key"].isin(ratio)].assign(ratio=lambda h: h["key"].map(ratio))
    slopes = [stats.linregress(g["ratio"], g["Cs"]).slope for _, g in sub.groupby("seed")]
    assert part.estimate == pytest.approx(np.mean(slopes))
    assert part.estimate == pytest.approx(stats.linregress(sub["ratio"], sub["Cs"]).slope)  # balanced: the same point estimate
    low, high = stats.t.interval(0.90, len(slopes) - 1, loc=np.mean(slopes), scale=stats.sem(slopes))
    assert (part.low, part.high) == pytest.approx((low, high))
    assert part.p_value == pytest.approx(stats.ttest_1samp(slopes, 0, alternative="greater").pvalue)


def test_nothing_planted_nothing_found():
    _, claims = claims_of(synthetic_heaps(CONFIGS, lambda a, b: 0.0, offset=0.05, rng_seed=3))
    assert row(claims, "all 2 friction levels' slopes above 0", "claim").verdict != "supported"
    assert row(claims, "dCs/d(friction)", "claim").verdict != "supported"
    # the paper's 17.97 % is far outside this study's Cs of 0: different, not "not contained"
    assert row(claims, "this study's Cs of case1 minus the paper's 0.1797", "claim").verdict == "different"


def test_planted_stiffness_and_non_density_effects_are_different():
    def stiff_and_damped(a, b):
        return 0.1 * (a["density"] > b["density"]) * (a["youngs_modulus"] > 5e5) + 0.1 * (b["damping_ratio"] > 0.3)
    _, claims = claims_of(synthetic_heaps(CONFIGS, stiff_and_damped, offset=0.05, noise=0.005))
    assert row(claims, "Cs at stiffness x0.01", "claim").verdict == "different"
    assert row(claims, "Cs of case2 (damping_ratio)", "claim").verdict == "different"


def test_pairing_resolves_what_an_unpaired_analysis_cannot():
    # the study's 3 seeds; their packings move every configuration by ~8 points alike; case 2 has no effect
    heaps = synthetic_heaps(CONFIGS, planted, seeds=3, offset=0.08, noise=0.003, rng_seed=5)
    _, claims = claims_of(heaps)
    paired = row(claims, "Cs of case2 (damping_ratio) minus identical ingredients", "part")
    assert paired.verdict == "equivalent"
    assert abs(paired.estimate) < 0.01  # the common offset cancels seed by seed
    keys = {c["id"]: c["key"] for c in CONFIGS}
    case2 = heaps.loc[heaps["key"] == keys["case2"], "Cs"].to_numpy()
    equal = heaps.loc[heaps["key"] == keys["rho1-fs0.3"], "Cs"].to_numpy()
    welch = stats.ttest_ind(case2, equal, equal_var=False).confidence_interval(0.90)
    alone = stats.ttest_1samp(case2, 0.0).confidence_interval(0.90)
    # the same numbers analysed as independent samples do not resolve the 5-point margin
    assert max(abs(welch.low), abs(welch.high)) > 0.05
    assert max(abs(alone.low), abs(alone.high)) > 0.05
    # nor, for the stiffness check, its 3-point margin; paired by seed it is resolved
    assert row(claims, "Cs at stiffness x0.01 minus x0.001", "part").verdict == "equivalent"
    stiff = heaps.loc[heaps["key"] == keys["case1-stiffness0.01"], "Cs"].to_numpy()
    grid = heaps.loc[heaps["key"] == keys["case1"], "Cs"].to_numpy()
    welch = stats.ttest_ind(stiff, grid, equal_var=False).confidence_interval(0.90)
    assert max(abs(welch.low), abs(welch.high)) > 0.03


def test_identical_ingredients_show_the_shared_offset_and_are_no_claim():
    heaps = synthetic_heaps(CONFIGS, planted, offset=0.05, noise=0.002, rng_seed=1)
    _, claims = claims_of(heaps)
    offsets = np.random.default_rng(1).normal(0, 0.05, 4)  # what synthetic_heaps drew first
    reference = row(claims, "Cs of rho1-fs0.3 (identical ingredients", "reference")
    assert reference.estimate == pytest.approx(offsets.mean(), abs=0.003)
    assert reference.verdict == "reference" and math.isnan(reference.p_value)
    assert not any("bias" in str(v) for v in claims.to_numpy().ravel())


def test_swapped_ingredient_types_pass_the_equal_check_but_not_the_dense_sign():
    # a heap that measured Cs of B instead of A (types swapped) flips every Cs' sign
    heaps = synthetic_heaps(CONFIGS, planted, offset=0.005, noise=0.005, rng_seed=4)
    swapped = heaps.assign(Cs=-heaps["Cs"], Cs_plan_view=-heaps["Cs_plan_view"])
    table, claims = claims_of(swapped)
    equal = row(claims, "Cs of rho1-fs0.3 (identical ingredients", "reference")
    assert equal.low < 0 < equal.high  # identical ingredients cannot tell A from B
    dense = table.set_index("id").loc["case1"]
    assert dense["Cs_mean"] + dense["Cs_ci95"] < 0  # the dense ingredient's sign can
    assert row(claims, "all 2 friction levels' slopes above 0", "claim").verdict == "contradicted"


def test_without_margins_no_claim_of_no_effect_is_made():
    _, claims = claims_of(synthetic_heaps(CONFIGS, planted, offset=0.05, noise=0.005), margins=None)
    for start in ("Cs of case2", "Cs at stiffness", "this study's Cs of case1"):
        verdict = row(claims, start, "claim").verdict
        assert verdict.startswith("not resolved below") and verdict.endswith("(no margin stated)")


def test_a_claim_not_resolved_below_its_margin_states_the_bound():
    heaps = synthetic_heaps(CONFIGS, planted, seeds=3, offset=0.0, noise=0.03, rng_seed=6)
    _, claims = claims_of(heaps, margins={**MARGINS, "stiffness": 0.005})
    stiffness = row(claims, "Cs at stiffness x0.01", "claim")
    assert stiffness.verdict == f"not resolved below {stiffness.resolved_below:.3g}"
    assert stiffness.resolved_below == pytest.approx(max(abs(stiffness.low), abs(stiffness.high)))
    assert stiffness.resolved_below > 0.005


def test_holm_over_the_family_of_claims_can_withdraw_a_single_claims_verdict():
    heaps = synthetic_heaps(CONFIGS, planted, offset=0.05, noise=0.005, rng_seed=0)
    keys = {c["id"]: c["key"] for c in CONFIGS}
    matrix = heaps.pivot(index="seed", columns="key", values="Cs")
    d = (matrix[keys["case1-stiffness0.01"]] - matrix[keys["case1"]]).to_numpy()
    se = d.std(ddof=1) / math.sqrt(len(d))
    # the stiffness margin at which this TOST's p-value is 0.02: equivalent alone, not in a family of 10
    margin = abs(d.mean()) - stats.t.ppf(0.02, len(d) - 1) * se
    table = parametric_study.per_configuration(CONFIGS, heaps)
    out = parametric_study.claims_table(table, heaps, CONFIGS, TABLE["paper"], {**MARGINS, "stiffness": margin})
    claims = out[out["role"] == "claim"]
    assert (out["family_size"] == 10).all() and len(claims) == 10  # 5 claims x 2 estimators
    assert claims["p_holm"].to_numpy() == pytest.approx(holm_by_hand(claims["p_value"].to_numpy()))
    stiffness = claims[claims["statistic"].str.startswith("Cs at stiffness")]
    assert stiffness["p_value"].to_numpy() == pytest.approx([0.02, 0.02])
    assert (stiffness["verdict"] == "equivalent").all()
    assert stiffness["verdict_family"].str.startswith("not resolved at the family level").all()
    strong = claims[claims["p_holm"] < 0.05]
    assert len(strong) >= 4 and (strong["verdict_family"] == strong["verdict"]).all()
    assert (out.loc[out["role"] != "claim", "verdict_family"] == "").all()


def holm_by_hand(p):
    order = np.argsort(p)
    m, adjusted, running = len(p), np.empty(len(p)), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * (1.0 if np.isnan(p[i]) else p[i])))
        adjusted[i] = running
    return adjusted


def test_missing_seeds_leave_only_complete_blocks():
    heaps = synthetic_heaps(CONFIGS, planted, seeds=4, offset=0.05, noise=0.005)
    case2 = next(c["key"] for c in CONFIGS if c["id"] == "case2")
    heaps = heaps[~((heaps["key"] == case2) & (heaps["seed"] == 3))]
    _, claims = claims_of(heaps)
    assert row(claims, "Cs of case2", "claim").n_seeds == 3
    with pytest.raises(ValueError, match="same seed"):
        parametric_study.seed_matrix(pd.concat([heaps, heaps.iloc[:1]]), [heaps["key"].iloc[0]])


def test_summarize_end_to_end_on_synthetic_heap_files(tmp_path, monkeypatch):
    # the project's parametric deck (validated by its schema) at the smoke scale; heap JSON files as
    # the heap step writes them
    tables = {"scale": load_table("decks/scales/smoke.yaml", "scale"),
              "parametric": load_table("decks/parametric.yaml", "parametric"),
              "segregation": load_table("decks/segregation.yaml", "segregation")}
    configs = parametric_study.study_configurations(tables)
    heaps = synthetic_heaps(configs, planted, seeds=3, offset=0.03, noise=0.005)
    paths = []
    for key, c in parametric.by_key(configs).items():
        for r in heaps[heaps["key"] == key].to_dict("records"):
            path = tmp_path / "heaps" / key / f"seed{r['seed']}.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({**r, "ids": c["ids"], "A": c["A"], "B": c["B"], "workdir": str(path.parent)}))
            paths.append(str(path))
    # the heaps figure renders final.vtk dumps, which synthetic heaps do not have
    monkeypatch.setattr(parametric_study, "plot_heaps", lambda *args, **kwargs: None)
    out = parametric_study.summarize(tables, paths, tmp_path / "out")
    for name in ("table3", "density_friction", "stiffness_check", "claims", "heaps"):
        assert (tmp_path / "out" / f"{name}.csv").stat().st_size > 0
    claims = pd.read_csv(tmp_path / "out" / "claims.csv")
    assert set(claims["estimator"]) == {"Cs", "Cs_plan_view"}
    verdicts = claims[claims["role"] == "claim"].set_index(["estimator", "claim"])["verdict_family"]
    assert (claims["family_size"] == 10).all()
    assert verdicts["Cs", "Cs grows with the density ratio"] == "supported"
    assert verdicts["Cs", "property differences other than density are marginal"] == "equivalent"
    assert (claims.loc[claims["margin"].notna(), "margin"].isin(tables["parametric"]["claim_margins"].values())).all()
    assert out["claims"].shape[0] == claims.shape[0]


def test_a_table_without_testable_claims_gives_references_only_or_nothing():
    # the workflow test's two cases: identical ingredients (also the grid's one point) and a dense A
    two = {**TABLE, "table3": [{"id": "equal", "A": {}, "B": {}}, {"id": "dense", "A": {"density": 2600}, "B": {}}],
           "density_friction": {"density_ratios": [1], "sliding_frictions": [0.3]}, "paper": {}}
    del two["stiffness_check"]
    configs = parametric.configurations(two, 1e-3, [])
    heaps = synthetic_heaps(configs, planted, seeds=3, offset=0.03)
    table = parametric_study.per_configuration(configs, heaps)
    out = parametric_study.claims_table(table, heaps, configs, {}, MARGINS)
    assert list(out["role"]) == ["reference", "reference"] and (out["family_size"] == 0).all()
    assert list(out["statistic"].str.split(" ").str[2]) == ["equal", "equal"]
    dense_only = {**two, "table3": two["table3"][1:], "density_friction": {"density_ratios": [2], "sliding_frictions": [0.3]}}
    configs = parametric.configurations(dense_only, 1e-3, [])
    heaps = synthetic_heaps(configs, planted, seeds=3)
    assert parametric_study.claims_table(parametric_study.per_configuration(configs, heaps), heaps, configs, {}).empty
