"""The equivalence study at the smoke scale through real Snakemake and LIGGGHTS: every case and
seed run with the shortcut decks and with the reference decks, compared paired by TOST.

Smoke heaps (1500 particles) have little or no slope: the scale triples the margins
(``decks/scales/smoke.yaml``), so this checks the plumbing and the deck differences, and that
the shortcuts really save steps; the default-scale result is quoted in the README.
"""

import json
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from post import config, repose_study
from post.equivalence_study import OBSERVABLES
from tests.conftest import copy_project, reran_restitution, report_entries, report_gaps

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory, smoke_restitution):
    work = copy_project(tmp_path_factory.mktemp("equivalence"), restitution_from=smoke_restitution)
    # the decks keep the reference's time step (only the bins differ); a larger one here makes the
    # shortcut differ in both, so that the time-step checks below can fail
    repose_table = work / "decks" / "repose.yaml"
    text = repose_table.read_text()
    assert text.count("rayleigh_fraction: 0.15") == 1, "test setup: the heap's time step moved in decks/repose.yaml"
    repose_table.write_text(text.replace("rayleigh_fraction: 0.15", "rayleigh_fraction: 0.2"))
    # two values per sweep (with the reference, three points: a line and its lack of fit) and the
    # powered test on one case: 12 heaps fewer than the table's, every check below as strict
    table = work / "decks" / "equivalence.yaml"
    text = table.read_text()
    for old, new in (("rayleigh_fraction: [0.2, 0.25, 0.3, 0.4]", "rayleigh_fraction: [0.2, 0.3]"),
                     ("youngs_modulus_cap: [3.0e6, 1.0e6, 3.0e5, 1.0e5]", "youngs_modulus_cap: [1.0e6, 1.0e5]"),
                     ("cases: [mixture, sand]}", "cases: [mixture]}")):
        assert text.count(old) == 1, f"test setup: {old!r} moved in decks/equivalence.yaml"
        text = text.replace(old, new)
    table.write_text(text)
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "--cores", "2", "equivalence", "--config", "scale=smoke"],
        cwd=work, capture_output=True, text=True, timeout=1500,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert not reran_restitution(proc), "the shared restitution results were not reused"
    return work


def test_every_case_and_observable_is_tested(smoke_run):
    tables = config.load_tables(smoke_run, "smoke")
    table = pd.read_csv(smoke_run / "results/smoke/equivalence/heap_shortcuts.csv")
    mixture_only = {k for k, v in OBSERVABLES.items() if v}
    expected = {(c, o) for c in tables["equivalence"]["cases"] for o in OBSERVABLES
                if o not in mixture_only or c == "mixture"}
    assert set(zip(table["case"], table["observable"])) == expected
    assert set(table["verdict"]) <= {"equivalent", "not resolved", "different", "no slope: not tested"}
    assert (table["n_seeds"] == tables["scale"]["equivalence"]["seeds"]).all()
    factor = tables["scale"]["equivalence"]["margin_factor"]
    margins = table.set_index(["case", "observable"])["margin"]
    assert margins[("mixture", "Cs_volume")] == pytest.approx(factor * tables["equivalence"]["margins"]["Cs_volume"])
    # smoke sand heaps have no slope: their angles cannot be tested, so nothing is accepted
    sand_angles = table[(table["case"] == "sand") & table["observable"].str.startswith("angle")]
    assert ((sand_angles["verdict"] == "no slope: not tested") | (sand_angles["n_excluded_no_slope"] > 0)).any()
    assert not table["shortcuts_accepted"].any()
    assert (smoke_run / "results/smoke/equivalence/heap_shortcuts.png").stat().st_size > 10_000


def test_variants_ran_different_decks_on_the_same_packings(smoke_run):
    runs = smoke_run / "results/smoke/equivalence/runs"
    ref = (runs / "reference/sand/n1500/rf-sand0.7000/seed0/heap.in").read_text()
    new = (runs / "shortcut/sand/n1500/rf-sand0.7000/seed0/heap.in").read_text()
    seeds = lambda deck: [line.split()[5] for line in deck.splitlines() if "insert/pack seed" in line]  # noqa: E731
    assert seeds(ref) == seeds(new)  # the same seed, the same packing
    tables = config.load_tables(smoke_run, "smoke")
    heap = tables["repose"]["heap"]
    step = lambda deck: float(next(line.split()[1] for line in deck.splitlines() if line.startswith("timestep")))  # noqa: E731
    assert heap["timestep"]["rayleigh_fraction"] == 0.2  # the fixture's
    assert step(new) / step(ref) == pytest.approx(
        heap["timestep"]["rayleigh_fraction"] / tables["equivalence"]["reference"]["timestep"]["rayleigh_fraction"], rel=1e-9)
    assert "binsize" in new and "binsize" not in ref


def test_steps_follow_the_time_step(smoke_run):
    tables = config.load_tables(smoke_run, "smoke")
    cost = pd.read_csv(smoke_run / "results/smoke/equivalence/heap_shortcuts_cost.csv")
    step_ratio = (cost["timestep_s_shortcut"] / cost["timestep_s_reference"]).to_numpy()
    assert step_ratio == pytest.approx(0.2 / 0.15)  # the fixture's time step against the reference's
    # the steps fall with the time step: the settling time is unchanged within 25 % (smoke heaps settle irregularly)
    assert (cost["speedup_steps"].to_numpy() > 0.75 * step_ratio).all(), cost
    assert (cost["speedup_steps"].to_numpy() < 1.25 * step_ratio).all(), cost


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
    # the 1-rank angle lies in the 95 % prediction interval of the 2-rank heaps; three seeds estimate
    # a spread poorly, so the reference variant's 2-rank heaps of the same case and scale join them
    reference = [json.loads(p.read_text()) for p in
                 sorted((smoke_run / "results/smoke/equivalence/heaps/reference/mixture").glob("seed*.json"))]
    angles = np.array([r["angle_slicing_deg"] for r in two + reference])
    n = len(angles)
    half = sps.t.ppf(0.975, n - 1) * angles.std(ddof=1) * np.sqrt(1 + 1 / n)
    assert abs(one["angle_slicing_deg"] - angles.mean()) <= half, (one["angle_slicing_deg"], angles)


def test_sweeps_cover_every_value_with_the_intended_time_step(smoke_run):
    tables = config.load_tables(smoke_run, "smoke")
    sweeps = tables["equivalence"]["sweeps"]
    table = pd.read_csv(smoke_run / "results/smoke/equivalence/sweeps.csv")
    limits = pd.read_csv(smoke_run / "results/smoke/equivalence/sweep_limits.csv").set_index("setting")
    assert set(limits.index) == {"rayleigh_fraction", "youngs_modulus_cap"}
    reference = tables["equivalence"]["reference"]["timestep"]["rayleigh_fraction"]
    mats = tables["materials"]["materials"]

    def rayleigh(cap):  # the mixture's smallest Rayleigh time over its materials, per unit radius
        return min(np.sqrt(mats[m]["density"] * 2 * (1 + mats[m]["poisson_ratio"]) / min(mats[m]["youngs_modulus"], cap))
                   / (0.1631 * mats[m]["poisson_ratio"] + 0.8766) for m in ("sand", "rubber"))
    for setting in ("rayleigh_fraction", "youngs_modulus_cap"):
        sub = table[table["setting"] == setting]
        assert sorted(set(sub["value"])) == sorted(sweeps[setting])
        assert set(sub["observable"]) == set(sweeps["observables"])
        ratio = sub["timestep_s"] / sub["timestep_reference_s"]
        expected = (sub["value"] / reference if setting == "rayleigh_fraction"
                    else sub["value"].map(rayleigh) / rayleigh(np.inf))
        assert ratio.to_numpy() == pytest.approx(expected.to_numpy(), rel=1e-6)
    assert (smoke_run / "results/smoke/equivalence/sweeps.png").stat().st_size > 10_000


def test_bisect_tests_each_physical_shortcut_alone(smoke_run):
    tables = config.load_tables(smoke_run, "smoke")
    table = pd.read_csv(smoke_run / "results/smoke/equivalence/bisect.csv")
    assert set(table["variant"]) == {f"{k}-{v:g}" for k, v in tables["equivalence"]["bisect"].items()}
    assert set(table["case"]) == {tables["equivalence"]["sweeps"]["case"]}
    # one case of decks/equivalence.yaml's cases: a bisection locates, it accepts nothing
    assert not table["shortcuts_accepted"].any()


def test_the_report_holds_every_equivalence_figure_and_table_with_this_runs_numbers(smoke_run):
    figures, gaps = report_gaps(smoke_run, ["equivalence"], ["equivalence"])
    names = {f.rsplit("/", 1)[-1] for f in figures}
    assert {"heap_shortcuts.png", "bisect.png", "sweeps.png", "heap_shortcuts.html", "sweep_limits.html"} <= names
    assert gaps == []
    entries = report_entries(smoke_run, ["equivalence"])
    out = smoke_run / "results" / "smoke" / "equivalence"
    caption = entries["results/smoke/equivalence/sweeps.png"]["caption"]
    for _, row in pd.read_csv(out / "sweep_limits.csv").iterrows():
        trend = row["last_value_that_holds_trend"]
        expected = "none" if pd.isna(trend) else f"{trend:.3g}"
        assert f"by the trend\n{expected}" in caption or f"by the trend {expected}" in caption, caption
    caption = entries["results/smoke/equivalence/heap_shortcuts.png"]["caption"]
    tests = pd.read_csv(out / "heap_shortcuts.csv")
    for _, row in tests.iterrows():
        assert f"{row['variant']}, {row['case']}, {row['observable']}: <strong>{row['verdict']}</strong>" in caption



def test_the_power_table_plans_the_pairs_from_the_pilots(smoke_run):
    # each row's spread, margin and pilot size are those of its pilot's own table (the files the
    # rule read), every pilot observable with a spread has rows, and more pairs give more power
    out = smoke_run / "results" / "smoke" / "equivalence"
    power = pd.read_csv(out / "power.csv")
    pilots = {"bisect": pd.read_csv(out / "bisect.csv"), "shortcut": pd.read_csv(out / "heap_shortcuts.csv")}
    assert set(power["pilot"]) == set(pilots)
    key = ["variant", "case", "observable"]
    for name, pilot in pilots.items():
        spread = pilot[np.isfinite(pilot["sd_difference"]) & (pilot["sd_difference"] > 0)]
        rows = power[power["pilot"] == name]
        assert set(map(tuple, rows[key].to_numpy())) == set(map(tuple, spread[key].to_numpy()))
        merged = rows.merge(spread, on=key, validate="many_to_one")
        assert len(merged) == len(rows)
        assert np.allclose(merged["pilot_sd"], merged["sd_difference"])
        assert np.allclose(merged["margin_x"], merged["margin_y"])
        assert (merged["pilot_pairs"] == merged["n_pairs"]).all()
        assert np.allclose(merged["pilot_mean"], merged["mean_difference"])
    for _, rows in power.groupby(["pilot", "variant", "case", "observable"]):
        assert (np.diff(rows["power_at_zero"]) > -1e-6).all()  # more pairs, more power (quadrature's rounding aside)
        # a wider spread than the margin's scale needs more pairs: at 0 difference the power is at
        # least that at the pilot's mean (the TOST is most powerful at a true difference of 0)
        assert (rows["power_at_zero"] >= rows["power_at_pilot_mean"] - 1e-6).all()
        enough = rows[rows["power_at_zero"] >= rows["target"]]
        expected = enough["pairs"].min() if len(enough) else np.nan
        assert (rows["pairs_for_target"].fillna(-1) == (-1 if np.isnan(expected) else expected)).all()


def test_the_powered_test_pairs_only_new_seeds(smoke_run):
    # the pilots' seeds (equivalence.seeds) are left out: only seeds from there to powered_seeds run
    tables = config.load_tables(smoke_run, "smoke")
    eq = tables["scale"]["equivalence"]
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", "powered", "--config", "scale=smoke"],
                          cwd=smoke_run, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    ran = re.findall(r"wildcards: variant=([^,]+), case=(\w+), seed=(\d+)", proc.stdout + proc.stderr)
    new_seeds = [str(s) for s in range(eq["seeds"], eq["powered_seeds"])]
    assert new_seeds and sorted(ran) == sorted((v, c, s) for v in ("rayleigh_fraction-0.2", "reference")
                                               for c in tables["equivalence"]["powered"]["cases"] for s in new_seeds)
    out = smoke_run / "results" / "smoke" / "equivalence"
    powered = pd.read_csv(out / "powered.csv")
    assert set(powered["variant"]) == {"rayleigh_fraction-0.2"}
    assert set(powered["case"]) == set(tables["equivalence"]["powered"]["cases"]) == {"mixture"}  # the fixture's
    assert (powered["n_seeds"] == len(new_seeds)).all()
    assert "This run" in (out / "powered.caption.rst").read_text()
