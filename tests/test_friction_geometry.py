"""The parametric study's friction decomposition (``post.parametric_study.friction_decomposition``)
on synthetic geometry records of known friction effects (no simulation)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from post import parametric_study

MAIN = Path(__file__).resolve().parents[1]

QUANTITIES = list(parametric_study.FRICTION_QUANTITIES)


def synthetic_geometry(effects: dict, seeds=range(4), noise=0.005, rng_seed=0, seed_offset_sd=0.05):
    """Rows like ``grid_geometry``'s: ratios 1-3, frictions 0.3-0.5, two estimators; each quantity is
    a seed's shared offset (the packing) + 0.02 ratio + ``effects[q]`` per unit friction + noise."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    offsets = {s: rng.normal(0, seed_offset_sd, len(QUANTITIES)) for s in seeds}
    for seed in seeds:
        for ratio in (1, 2, 3):
            for friction in (0.3, 0.4, 0.5):
                for estimator in ("volume", "plan_view"):
                    row = {"key": f"r{ratio}f{friction}", "seed": seed, "estimator": estimator,
                           "density_ratio": ratio, "sliding_friction": friction}
                    for k, q in enumerate(QUANTITIES):
                        row[q] = offsets[seed][k] + 0.02 * ratio + effects.get(q, 0.0) * friction + rng.normal(0, noise)
                    rows.append(row)
    return pd.DataFrame(rows)


def test_a_planted_friction_effect_is_found_in_its_part_and_nowhere_else():
    table = parametric_study.friction_decomposition(synthetic_geometry({"Cs_remainder": 0.2, "sand_shell0": -0.1}))
    by = table.set_index(["estimator", "quantity"])
    for estimator in ("volume", "plan_view"):
        remainder = by.loc[(estimator, "Cs_remainder")]
        assert remainder["ci95_low"] <= 0.2 <= remainder["ci95_high"]
        assert remainder["p_value"] < 0.01
        depth = by.loc[(estimator, "Cs_depth_mean")]
        assert depth["ci95_low"] <= 0.0 <= depth["ci95_high"]
    shell = by.loc[("heap", "sand_shell0")]
    assert shell["ci95_low"] <= -0.1 <= shell["ci95_high"] and shell["ci95_high"] < 0
    # heap-level quantities appear once, not once per estimator
    assert (table["estimator"] == "heap").sum() == sum(k == "heap" for k, _ in parametric_study.FRICTION_QUANTITIES.values())


def test_the_seeds_shared_offset_cancels():
    # a large packing offset per seed, no friction effect: the per-seed fit removes it, so the
    # interval stays narrow (a pooled fit would carry the offset's spread)
    table = parametric_study.friction_decomposition(synthetic_geometry({}, seed_offset_sd=1.0))
    widths = table["ci95_high"] - table["ci95_low"]
    assert (widths < 0.2).all(), table


def test_the_interval_covers_the_truth_at_its_rate():
    covered = []
    for k in range(120):
        table = parametric_study.friction_decomposition(synthetic_geometry({"Cs": 0.1}, seeds=range(3), rng_seed=k,
                                                                           noise=0.02))
        row = table[(table["estimator"] == "volume") & (table["quantity"] == "Cs")].iloc[0]
        covered.append(row["ci95_low"] <= 0.1 <= row["ci95_high"])
    # 95 % nominal; for 120 draws below 0.88 has probability 0.001, above 0.99 (119 or 120) 0.016
    assert 0.88 <= np.mean(covered) <= 0.99


def test_an_incomplete_seed_is_left_out_and_a_single_friction_refused():
    geometry = synthetic_geometry({"Cs": 0.1})
    # seed 3 lost a heap of ratio 2 (refused by the geometry: no Cs)
    lost = (geometry["seed"] == 3) & (geometry["key"] == "r2f0.4")
    geometry.loc[lost, "Cs"] = np.nan
    table = parametric_study.friction_decomposition(geometry)
    row = table[(table["estimator"] == "volume") & (table["quantity"] == "Cs")].iloc[0]
    assert row["n_seeds"] == 3
    assert table[table["quantity"] == "Cs_depth_mean"]["n_seeds"].eq(4).all()
    with pytest.raises(ValueError, match="two sliding frictions"):
        parametric_study.friction_decomposition(geometry[geometry["sliding_friction"] == 0.3])


def test_one_complete_seed_gives_no_interval():
    table = parametric_study.friction_decomposition(synthetic_geometry({}, seeds=[0]))
    assert table["per_unit_friction"].isna().all()
    assert table["note"].str.contains("no interval").all()


def test_ingredient_a_is_the_type_the_grid_geometry_counts(tmp_path):
    # a synthetic heap (no simulation) whose core is all type 1 and whose ring is type 2: A is the
    # deck's type 1, so A's Cs is positive; with the types swapped it turns negative
    from post import config
    from tests.test_repose_geometry import _write_dump, synthetic_heap

    tables = config.load_tables(MAIN, "default")
    key = next(c["key"] for c in parametric_study.study_configurations(tables) if c["study"] == "density_friction")
    positions, radii, _ = synthetic_heap(33.0, seed=5, n_scattered=0)
    core = np.hypot(positions[:, 0], positions[:, 1]) < 0.4 * 0.040
    signs = {}
    for name, types in (("a_core", np.where(core, 1, 2)), ("a_ring", np.where(core, 2, 1))):
        workdir = tmp_path / name / "seed0"
        workdir.mkdir(parents=True)
        _write_dump(workdir / "final.vtk", positions, radii, types.astype(np.int32))
        heaps = pd.DataFrame([{"key": key, "seed": 0, "workdir": str(workdir)}])
        rows = parametric_study.grid_geometry(tables, heaps, n_shuffles=20)
        assert set(rows["estimator"]) >= {"volume", "plan_view"}
        assert (rows["has_core"] == True).all(), rows["core_problem"].tolist()  # noqa: E712
        signs[name] = np.sign(rows["Cs"]).unique().tolist()
        # the remainder is Cs minus the depth profile's Cs, row by row
        assert np.allclose(rows["Cs_remainder"], rows["Cs"] - rows["Cs_depth_mean"])
    assert signs == {"a_core": [1.0], "a_ring": [-1.0]}


def test_grid_geometry_refuses_heaps_outside_the_grid():
    from post import config

    tables = config.load_tables(MAIN, "default")
    with pytest.raises(ValueError, match="density-friction grid"):
        parametric_study.grid_geometry(tables, pd.DataFrame([{"key": "nope", "seed": 0, "workdir": "x"}]))


def test_heaps_without_a_core_give_no_number_and_the_figure_still_draws(tmp_path):
    # smoke heaps are refused by the geometry (no core): every quantity but the shape is NaN
    geometry = synthetic_geometry({"Cs": 0.1})
    refused = [q for q in QUANTITIES if not q.endswith(("_mm", "_deg", "face_ratio"))]
    geometry[refused] = np.nan
    table = parametric_study.friction_decomposition(geometry)
    composition = table[table["quantity"].isin(refused)]
    assert composition["per_unit_friction"].isna().all() and (composition["n_seeds"] == 0).all()
    assert composition["note"].str.contains("no interval").all()
    parametric_study.plot_friction_decomposition(table, tmp_path / "figure.png")
    assert (tmp_path / "figure.png").stat().st_size > 10_000
