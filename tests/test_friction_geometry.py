"""The parametric study's friction decomposition (``post.parametric_study.friction_decomposition``)
on synthetic geometry records of known friction effects (no simulation)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from post import parametric_study

MAIN = Path(__file__).resolve().parents[1]

QUANTITIES = list(parametric_study.FRICTION_QUANTITIES)


def synthetic_geometry(effects: dict, seeds=range(4), noise=0.005, rng_seed=0, seed_offset_sd=0.05):
    """Rows like ``grid_geometry``'s: ratios 1-3, frictions 0.3-0.5, two estimators. Each part is a
    seed's shared offset (the packing) + 0.02 ratio + ``effects[q]`` per unit friction + noise, and
    Cs is built from its parts as the workflow defines them: Cs = Cs_depth + Cs_remainder."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    free = [q for q in QUANTITIES if q != "Cs"]
    offsets = {s: rng.normal(0, seed_offset_sd, len(free)) for s in seeds}
    for seed in seeds:
        for ratio in (1, 2, 3):
            for friction in (0.3, 0.4, 0.5):
                for estimator in ("volume", "plan_view"):
                    row = {"key": f"r{ratio}f{friction}", "seed": seed, "estimator": estimator,
                           "density_ratio": ratio, "sliding_friction": friction, "has_core": True}
                    for k, q in enumerate(free):
                        row[q] = offsets[seed][k] + 0.02 * ratio + effects.get(q, 0.0) * friction + rng.normal(0, noise)
                    row["Cs"] = row["Cs_depth"] + row["Cs_remainder"]
                    rows.append(row)
    return pd.DataFrame(rows)


def test_a_planted_friction_effect_is_found_in_its_part_and_nowhere_else():
    planted = {"Cs_remainder": 0.2, "Cs_depth": -0.3, "Cs_shape_channel": 0.25, "Cs_profile_channel": -0.5,
               "sand_shell0": -0.1}
    table = parametric_study.friction_decomposition(synthetic_geometry(planted))
    by = table.set_index(["estimator", "quantity"])
    truths = {**planted, "Cs": planted["Cs_depth"] + planted["Cs_remainder"]}
    # every row near its truth: within the 99.9 % interval (one 95 % interval in twenty misses by design)
    widen = stats.t.ppf(0.9995, 3) / stats.t.ppf(0.975, 3)
    for (estimator, quantity), row in by.iterrows():
        truth = truths.get(quantity, 0.0)
        half = widen * (row["ci95_high"] - row["ci95_low"]) / 2
        assert abs(row["per_unit_friction"] - truth) <= half, (estimator, quantity, row.to_dict())
        if truth:
            assert row["p_value"] < 0.05, (estimator, quantity)
    for estimator in ("volume", "plan_view"):
        # Cs's slope is its parts' (OLS is linear in the response: exactly, seed by seed)
        parts = by.loc[(estimator, "Cs_depth"), "per_unit_friction"] + by.loc[(estimator, "Cs_remainder"), "per_unit_friction"]
        assert by.loc[(estimator, "Cs"), "per_unit_friction"] == pytest.approx(parts, abs=1e-12)
    # heap-level quantities appear once, not once per estimator
    assert (table["estimator"] == "heap").sum() == sum(k == "heap" for k, _ in parametric_study.FRICTION_QUANTITIES.values())
    # Holm over the table's rows: never below the raw p-value
    assert (table["p_holm"] >= table["p_value"] - 1e-15).all()


def test_the_seeds_shared_offset_cancels():
    # a large packing offset per seed, no friction effect: the per-seed fit removes it, so the
    # interval stays narrow (a pooled fit would carry the offset's spread)
    table = parametric_study.friction_decomposition(synthetic_geometry({}, seed_offset_sd=1.0))
    widths = table["ci95_high"] - table["ci95_low"]
    assert (widths < 0.2).all(), table


def test_the_interval_covers_the_truth_at_its_rate():
    covered = []
    for k in range(120):
        table = parametric_study.friction_decomposition(synthetic_geometry({"Cs_remainder": 0.1}, seeds=range(3),
                                                                           rng_seed=k, noise=0.02))
        row = table[(table["estimator"] == "volume") & (table["quantity"] == "Cs_remainder")].iloc[0]
        covered.append(row["ci95_low"] <= 0.1 <= row["ci95_high"])
    # 95 % nominal; for 120 draws below 0.88 has probability 0.001, above 0.99 (119 or 120) 0.016
    assert 0.88 <= np.mean(covered) <= 0.99


def test_a_seed_with_a_heap_without_a_core_is_left_out_of_every_row():
    geometry = synthetic_geometry({"Cs_remainder": 0.1})
    # seed 3 lost the core of one heap of ratio 2: its Cs parts are gone, its shape stays
    lost = (geometry["seed"] == 3) & (geometry["key"] == "r2f0.4")
    geometry.loc[lost, ["Cs", "Cs_depth", "Cs_remainder", "Cs_shape_channel", "Cs_profile_channel"]] = np.nan
    geometry.loc[lost, "has_core"] = False
    table = parametric_study.friction_decomposition(geometry)
    assert (table["n_seeds"] == 3).all()  # one seed set for every row, shape rows included
    assert table["per_unit_friction"].notna().all()
    with pytest.raises(ValueError, match="two sliding frictions"):
        parametric_study.friction_decomposition(geometry[geometry["sliding_friction"] == 0.3])


def test_no_spread_gives_p_one_at_zero_and_zero_elsewhere():
    geometry = synthetic_geometry({"Cs_remainder": 0.1}, noise=0.0, seed_offset_sd=0.0)
    geometry["toe_mm"] = 0.0  # no effect and no spread: every seed's slope exactly 0
    table = parametric_study.friction_decomposition(geometry).set_index(["estimator", "quantity"])
    assert table.loc[("volume", "Cs_remainder"), "p_value"] == 0.0
    assert table.loc[("heap", "toe_mm"), "p_value"] == pytest.approx(1.0)


def test_one_complete_seed_gives_no_interval():
    table = parametric_study.friction_decomposition(synthetic_geometry({}, seeds=[0]))
    assert table["per_unit_friction"].isna().all()
    assert table["note"].str.contains("no interval").all()


def test_ingredient_a_is_the_type_counted_and_the_swaps_exchange_shape_and_profile(tmp_path):
    # synthetic heaps (no simulation) of one seed and density ratio at two frictions, of different
    # shapes (38 and 24 degrees)
    from post import config, repose, segregation_geometry
    from tests.test_repose_geometry import _write_dump, synthetic_heap

    tables = config.load_tables(MAIN, "default")
    grid = [c for c in parametric_study.study_configurations(tables) if c["study"] == "density_friction"
            and c["density_ratio"] == 2]
    low, high = min(grid, key=lambda c: c["sliding_friction"]), max(grid, key=lambda c: c["sliding_friction"])

    def write(name, angle, labels_of):
        positions, radii, _ = synthetic_heap(angle, seed=5, n_scattered=0)
        workdir = tmp_path / name / "seed0"
        workdir.mkdir(parents=True)
        _write_dump(workdir / "final.vtk", positions, radii, labels_of(positions, radii).astype(np.int32))
        return str(workdir)

    # A (type 1) in the core, B in the ring: A's Cs is positive; with the types swapped, negative
    core = lambda p, r: np.where(np.hypot(p[:, 0], p[:, 1]) < 0.4 * 0.040, 1, 2)  # noqa: E731
    ring = lambda p, r: 3 - core(p, r)  # noqa: E731
    signs = {}
    for name, labels_of in (("a_core", core), ("a_ring", ring)):
        heaps = pd.DataFrame([{"key": low["key"], "seed": 0, "workdir": write(name, 33.0, labels_of)}])
        rows = parametric_study.grid_geometry(tables, heaps, n_shuffles=20)
        assert set(rows["estimator"]) >= {"volume", "plan_view"}
        assert (rows["has_core"] == True).all(), rows["core_problem"].tolist()  # noqa: E712
        signs[name] = np.sign(rows["Cs"]).unique().tolist()
    assert signs == {"a_core": [1.0], "a_ring": [-1.0]}

    # the same composition rule in both heaps (A deeper than 3 mean diameters below the surface, on
    # the strata's edges): equal depth profiles, so the profile's channel of the steep heap is the
    # shallow heap's depth-only Cs, and its shape's channel its own
    def deep(p, r):
        return np.where(segregation_geometry.depth_below_surface(p, r) >= 3 * 2 * r.mean(), 1, 2)

    heaps = pd.DataFrame([{"key": low["key"], "seed": 0, "workdir": write("shallow", 24.0, deep)},
                          {"key": high["key"], "seed": 0, "workdir": write("steep", 38.0, deep)}])
    rows = parametric_study.grid_geometry(tables, heaps, n_shuffles=20).set_index(["key", "estimator"])
    for estimator in ("volume", "plan_view"):
        reference, other = rows.loc[(low["key"], estimator)], rows.loc[(high["key"], estimator)]
        assert reference["Cs_shape_channel"] == reference["Cs_profile_channel"] == reference["Cs_depth"]
        assert other["Cs_profile_channel"] == pytest.approx(reference["Cs_depth"], abs=0.01)
        assert other["Cs_shape_channel"] == pytest.approx(other["Cs_depth"], abs=0.01)
        assert other["Cs_remainder"] == pytest.approx(other["Cs"] - other["Cs_depth"])
    # by volume the two shapes read the one profile differently (0.68 and 0.40 here), so the
    # channels above are not equal by accident (the plan view of both is near 1: cut face against flank)
    volume = rows.xs("volume", level="estimator")
    assert abs(volume.loc[high["key"], "Cs_depth"] - volume.loc[low["key"], "Cs_depth"]) > 0.1


def test_grid_geometry_refuses_heaps_outside_the_grid():
    from post import config

    tables = config.load_tables(MAIN, "default")
    with pytest.raises(ValueError, match="density-friction grid"):
        parametric_study.grid_geometry(tables, pd.DataFrame([{"key": "nope", "seed": 0, "workdir": "x"}]))


def test_heaps_without_a_core_give_no_number_and_the_figure_still_draws(tmp_path):
    # smoke heaps are refused by the geometry (no core): their Cs parts are NaN, their shape is kept
    geometry = synthetic_geometry({"Cs_remainder": 0.1})
    parts = [q for q, (kind, _) in parametric_study.FRICTION_QUANTITIES.items() if kind == "estimator"]
    geometry[parts + ["sand_shell0", "sand_shell1", "sand_shell2"]] = np.nan
    geometry["has_core"] = False
    table = parametric_study.friction_decomposition(geometry)
    assert table["per_unit_friction"].isna().all() and (table["n_seeds"] == 0).all()
    assert table["note"].str.contains("no interval").all()
    assert set(table["estimator"]) == {"volume", "plan_view", "heap"}
    parametric_study.plot_friction_decomposition(table, tmp_path / "figure.png")
    assert (tmp_path / "figure.png").stat().st_size > 10_000
