"""When the equivalence study accepts a shortcut (post.equivalence_study.summarize), on heap
records written as the heap jobs write them: every test equivalent, on every case of
decks/equivalence.yaml, with no pair left out for a heap without a slope."""

import json
from pathlib import Path

import numpy as np
import pytest

from post import config
from post.equivalence_study import COST, OBSERVABLES, summarize

ROOT = Path(__file__).resolve().parents[1]
SEEDS = 8


@pytest.fixture(scope="module")
def tables():
    return config.load_tables(ROOT, "default")


def _heap(variant, case, seed, rng, shift=0.0, no_slope=False):
    """A heap record with every observable near a fixed value (seed-to-seed noise a tenth of the
    margins, so an unshifted shortcut is equivalent) and ``shift`` added to the slicing angle."""
    values = {"angle_slicing_deg": 31.0 + shift, "angle_conefit_deg": 31.5, "angle_lab_deg": 25.0,
              "apex_height_mm": 16.0, "base_radius_mm": 35.0, "rolled_off_fraction": 0.0,
              "scattered_fraction": 0.02, "Cs_plan_view": 0.12, "Cs_volume": 0.08}
    spread = {"angle_slicing_deg": 0.1, "angle_conefit_deg": 0.1, "angle_lab_deg": 0.1, "apex_height_mm": 0.1,
              "base_radius_mm": 0.1, "rolled_off_fraction": 0.0005, "scattered_fraction": 0.001,
              "Cs_plan_view": 0.003, "Cs_volume": 0.003}
    heap = {k: v + spread[k] * rng.standard_normal() for k, v in values.items()}
    if no_slope:
        heap.update({k: float("nan") for k in ("angle_slicing_deg", "angle_conefit_deg", "angle_lab_deg")})
    if case != "mixture":
        heap.update(Cs_plan_view=float("nan"), Cs_volume=float("nan"))
    cost = {"steps": 1.0e5 if variant == "reference" else 0.75e5, "wall_time_s": 300.0, "particle_steps_per_s": 2e6,
            "timestep_s": 1e-5}
    assert set(heap) == set(OBSERVABLES) and set(cost) == set(COST)
    return {"variant": variant, "case": case, "seed": seed, "no_slope": no_slope, **heap, **cost}


def _write(tmp_path, records):
    paths = []
    for r in records:
        p = tmp_path / f"{r['variant']}-{r['case']}-{r['seed']}.json"
        p.write_text(json.dumps(r))
        paths.append(str(p))
    return paths


def _records(tables, cases, rng, shift=0.0, lost_slopes=0):
    out = []
    for case in cases:
        for seed in range(SEEDS):
            out.append(_heap("reference", case, seed, rng))
            out.append(_heap("shortcut", case, seed, rng, shift=shift, no_slope=seed < lost_slopes and case == "sand"))
    return out


def test_equivalent_on_every_case_is_accepted(tables, tmp_path):
    rng = np.random.default_rng(1)
    table, _ = summarize(tables, _write(tmp_path, _records(tables, tables["equivalence"]["cases"], rng)))
    assert (table["verdict"] == "equivalent").all(), table[["case", "observable", "verdict"]]
    assert table["shortcuts_accepted"].all()


def test_a_shift_beyond_the_margin_is_not_accepted(tables, tmp_path):
    rng = np.random.default_rng(2)
    margin = tables["equivalence"]["margins"]["angle_slicing_deg"]
    table, _ = summarize(tables, _write(tmp_path, _records(tables, tables["equivalence"]["cases"], rng,
                                                           shift=1.5 * margin)))
    slicing = table[table["observable"] == "angle_slicing_deg"]
    assert (slicing["verdict"] == "different").all()
    assert not table["shortcuts_accepted"].any()


def test_a_shortcut_that_costs_heaps_their_slope_is_not_accepted(tables, tmp_path):
    # the remaining pairs pass, but 3 of 8 sand heaps lost their slope under the shortcut
    rng = np.random.default_rng(3)
    table, _ = summarize(tables, _write(tmp_path, _records(tables, tables["equivalence"]["cases"], rng,
                                                           lost_slopes=3)))
    sand_angles = table[(table["case"] == "sand") & table["observable"].str.startswith("angle")]
    assert (sand_angles["n_excluded_no_slope"] == 3).all() and (sand_angles["verdict"] == "equivalent").all()
    assert not table["shortcuts_accepted"].any()


def test_a_test_of_some_cases_accepts_nothing(tables, tmp_path):
    rng = np.random.default_rng(4)
    assert len(tables["equivalence"]["cases"]) > 1
    table, _ = summarize(tables, _write(tmp_path, _records(tables, ["mixture"], rng)), cases=["mixture"])
    assert (table["verdict"] == "equivalent").all()
    assert not table["shortcuts_accepted"].any()
