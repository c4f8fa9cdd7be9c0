"""The equivalence study at the smoke scale through real Snakemake and LIGGGHTS: every case and
seed run with the shortcut decks and with the reference decks, compared paired by TOST.

Smoke heaps (1500 particles) have little or no slope: the scale triples the margins
(``decks/scales/smoke.yaml``), so this checks the plumbing and the deck differences, and that
the shortcuts really save steps; the default-scale result is quoted in the README.
"""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from post import config, repose_study
from post.equivalence_study import OBSERVABLES
from tests.conftest import copy_project

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("equivalence")
    copy_project(work)
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "--cores", "2", "results/smoke/equivalence/heap_shortcuts.csv",
         "--config", "scale=smoke"],
        cwd=work, capture_output=True, text=True, timeout=1500,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return work


def test_every_case_and_observable_is_tested(smoke_run):
    tables = config.load_tables(smoke_run, "smoke")
    table = pd.read_csv(smoke_run / "results/smoke/equivalence/heap_shortcuts.csv")
    mixture_only = {k for k, v in OBSERVABLES.items() if v}
    expected = {(c, o) for c in tables["equivalence"]["cases"] for o in OBSERVABLES
                if o not in mixture_only or c == "mixture"}
    assert set(zip(table["case"], table["observable"])) == expected
    assert set(table["verdict"]) <= {"equivalent", "not resolved", "different", "no heap: not tested"}
    assert (table["n_seeds"] == tables["scale"]["equivalence"]["seeds"]).all()
    factor = tables["scale"]["equivalence"]["margin_factor"]
    margins = table.set_index(["case", "observable"])["margin"]
    assert margins[("mixture", "Cs_volume")] == pytest.approx(factor * tables["equivalence"]["margins"]["Cs_volume"])
    # the acceptance is every test passing, not a majority
    assert table["shortcuts_accepted"].iloc[0] == bool((table["verdict"] == "equivalent").all())
    assert (smoke_run / "results/smoke/equivalence/heap_shortcuts.png").stat().st_size > 10_000


def test_variants_ran_different_decks_on_the_same_packings(smoke_run):
    runs = smoke_run / "results/smoke/equivalence/runs"
    ref = (runs / "reference/sand/n1500/rf-sand0.7000/seed0/heap.in").read_text()
    new = (runs / "shortcut/sand/n1500/rf-sand0.7000/seed0/heap.in").read_text()
    seeds = lambda deck: [line.split()[5] for line in deck.splitlines() if "insert/pack seed" in line]  # noqa: E731
    assert seeds(ref) == seeds(new)  # the same seed, the same packing
    assert "youngsModulus peratomtype 10000000.0" in ref and "youngsModulus peratomtype 1000000.0" in new
    assert "binsize" in new and "binsize" not in ref


def test_shortcuts_save_steps(smoke_run):
    cost = pd.read_csv(smoke_run / "results/smoke/equivalence/heap_shortcuts_cost.csv")
    # a 4.2x larger step (modulus cap 3.2x, Rayleigh fraction 0.2/0.15); settling time unchanged within 20 %
    assert (cost["speedup_steps"] > 3.0).all(), cost
    assert (cost["timestep_s_shortcut"] / cost["timestep_s_reference"]).to_numpy() == pytest.approx(
        np.sqrt(10.0) * 0.2 / 0.15, rel=1e-6)


def test_one_rank_heap_matches_the_two_rank_heaps(smoke_run, tmp_path):
    # the shortcut mixture heaps ran on the smoke scale's 2 ranks; the same heap on 1 rank
    tables = config.load_tables(smoke_run, "smoke")
    assert tables["scale"]["repose"]["ranks"] == 2
    two = [json.loads(p.read_text()) for p in
           sorted((smoke_run / "results/smoke/equivalence/heaps/shortcut/mixture").glob("seed*.json"))]
    tables["scale"]["repose"]["ranks"] = 1
    restitution = repose_study.restitution_of(
        sorted((smoke_run / "results/smoke/restitution/calibration").glob("*-calibrated.csv")), "calibrated")
    rolling = repose_study.rolling_frictions(tables, next(c for c in tables["repose"]["cases"] if c["id"] == "mixture"), {})
    one = repose_study.run_case(tables, "mixture", 0, restitution, tmp_path, rolling)
    assert one["n_inserted"] == two[0]["n_inserted"]  # the same packing, whatever the rank count
    # settled on the base: the same count up to the equivalence margin of particles rolled off
    rolled_two = round(two[0]["rolled_off_fraction"] * two[0]["n_inserted"])
    assert one["n_on_base"] == one["n_inserted"] - one["n_rolled_off"]
    assert abs(one["n_rolled_off"] - rolled_two) <= tables["equivalence"]["margins"]["rolled_off_fraction"] * one["n_inserted"]
    # the 1-rank angle lies in the 95 % prediction interval of the 2-rank seeds
    angles = np.array([r["angle_slicing_deg"] for r in two])
    n = len(angles)
    half = sps.t.ppf(0.975, n - 1) * angles.std(ddof=1) * np.sqrt(1 + 1 / n)
    assert abs(one["angle_slicing_deg"] - angles.mean()) <= half, (one["angle_slicing_deg"], angles)
