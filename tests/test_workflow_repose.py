"""The repose and segregation studies end to end at the smoke scale: real Snakemake, real LIGGGHTS
heaps on 2 ranks, real renderings through OpenCV.

Smoke heaps (1500 particles) are too small for a meaningful angle; this checks the plumbing:
every case over every seed, both methods, intervals, and the outputs a user opens.
"""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tests.conftest import copy_project, reran_restitution, report_entries, report_gaps

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

SMOKE_TARGETS = ["results/smoke/repose/summary.csv", "results/smoke/segregation/summary.csv",
                 "results/smoke/repose/animations/mixture.gif",
                 # the summary tables as pages of the report
                 "results/smoke/repose/summary.html", "results/smoke/repose/method_differences.html",
                 "results/smoke/segregation/summary_stats.html"]

@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory, smoke_restitution):
    work = copy_project(tmp_path_factory.mktemp("repose"), restitution_from=smoke_restitution)
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "--cores", "2", *SMOKE_TARGETS, "--config", "scale=smoke"],
        cwd=work, capture_output=True, text=True, timeout=1500,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert not reran_restitution(proc), "the shared restitution results were not reused"
    return work / "results" / "smoke" / "repose"


def test_summary_columns_and_seeds(smoke_run):
    summary = pd.read_csv(smoke_run / "summary.csv").set_index("case")
    for column in ("material", "rolling_friction", "angle_slicing_deg", "angle_slicing_ci95", "angle_lab_deg",
                   "angle_slicing_c2max_deg", "angle_conefit_deg", "measured_deg", "measured_operator",
                   "n_seeds", "n_no_slope"):
        assert column in summary
    assert list(summary.index) == ["sand", "rubber", "mixture"]
    assert (summary["n_seeds"] >= 3).all()
    # smoke sand heaps (1500 particles) are one or two layers high: flagged, never an angle
    assert summary.loc["sand", "n_no_slope"] == summary.loc["sand", "n_seeds"]
    assert summary.loc["sand", ["angle_slicing_deg", "angle_lab_deg", "angle_conefit_deg"]].isna().all()
    sloped = summary[summary["n_no_slope"] == 0]
    assert "mixture" in sloped.index
    for key in ("angle_slicing_deg", "angle_lab_deg", "angle_conefit_deg", "angle_slicing_c2max_deg"):
        assert np.isfinite(sloped[key]).all() and (sloped[key.replace("_deg", "_ci95")] > 0).all()
    assert summary.loc["sand", "measured_deg"] == 31.1 and summary.loc["sand", "measured_operator"] == "lab"
    methods = pd.read_csv(smoke_run / "method_differences.csv")
    assert set(methods["pair"]) == {"slicing - conefit", "slicing - lab", "conefit - lab", "slicing - slicing_c2max"}
    assert (methods.loc[methods["case"] == "sand", "n_heaps"] == 0).all()


def test_every_heap_settled_with_particles_accounted_for(smoke_run):
    runs = [json.loads(p.read_text()) for p in (smoke_run / "heaps").rglob("seed*.json")]
    assert len(runs) == 9  # 3 cases x 3 seeds
    for run in runs:
        # LIGGGHTS's count on the base (its screen) against the heap/scattered split of the dump
        assert run["n_on_base"] == run["n_heap"] + run["n_scattered"]
        assert run["n_rolled_off"] < 0.05 * run["n_inserted"]
        assert run["n_inserted"] >= 0.97 * run["n_requested"]
    assert (smoke_run / "angles.png").stat().st_size > 10_000
    assert list((smoke_run / "runs").rglob("slicing.png"))


def test_calibration_reports_its_outcome(smoke_run):
    cal = json.loads((smoke_run / "calibration" / "sand.json").read_text())
    # smoke heaps (1500 particles) are a few layers high: no rolling friction reaches 31.1 degrees
    assert cal["status"] == "unreachable" and cal["operator"] == "lab"
    for evaluation in cal["evaluations"]:
        # a heap without a slope gives no angle: never a placeholder number in a mean
        if evaluation["n_no_slope"]:
            assert evaluation["angle_lab_deg"] is None
            assert all(a is None for a in evaluation["angles"])
        else:
            assert 0 < evaluation["angle_lab_deg"] < 90
    # a bracket's end is never reported as calibrated; the reachable range is
    assert cal["rolling_friction"] is None and "reaches" in cal["message"]
    assert (smoke_run / "calibration" / "sand.png").stat().st_size > 10_000
    summary = pd.read_csv(smoke_run / "summary.csv").set_index("case")
    assert summary.loc["sand", "calibration"] == "sand=unreachable"
    assert summary.loc["rubber", "calibration"] == "rubber=table value"


def test_segregation_by_particles_and_by_dip_of_renderings(smoke_run):
    rows = pd.read_csv(smoke_run.parent / "segregation" / "summary.csv")
    for column in ("case", "seed", "method", "sand_fraction_inner", "sand_fraction_outer", "Cs"):
        assert column in rows
    assert {"particles", "dip_render"} <= set(rows["method"])
    assert rows["seed"].nunique() >= 3
    wide = rows.pivot(index="seed", columns="method", values=["sand_fraction_inner", "sand_fraction_outer"])
    for region in ("sand_fraction_inner", "sand_fraction_outer"):
        error = (wide[region]["dip_render"] - wide[region]["particles"]).abs()
        assert (error < 0.05).all(), error  # DIP of the rendering agrees with the particle data
    assert np.isfinite(rows["Cs"]).all()
    images = smoke_run.parent / "segregation" / "images" / "mixture" / "seed0"
    for name in ("elevation_paper", "plan_paper", "truncated_plan_paper", "truncated_plan_photo"):
        assert (images / f"{name}.png").stat().st_size > 10_000


def test_the_report_holds_every_figure_the_run_wrote_with_its_caption(smoke_run):
    # every figure of the repose and segregation studies, the animation included, outside the
    # per-heap run directories (whose slicing plots are diagnostics of one heap)
    work = smoke_run.parent.parent.parent
    figures, gaps = report_gaps(work, SMOKE_TARGETS, ["repose", "segregation"])
    assert any("segregation/images" in f for f in figures) and any(f.endswith("angles.png") for f in figures)
    assert any(f.endswith(".gif") for f in figures)
    assert {"summary.html", "method_differences.html", "summary_stats.html"} <= {f.rsplit("/", 1)[-1] for f in figures}
    assert gaps == []


def test_the_captions_carry_this_runs_numbers(smoke_run):
    # the numbers are read here from the summary tables, independently of the caption templates
    work = smoke_run.parent.parent.parent
    entries = report_entries(work, SMOKE_TARGETS)
    angles = entries["results/smoke/repose/angles.png"]["caption"]
    summary = pd.read_csv(smoke_run / "summary.csv").set_index("case")
    sloped = summary[summary["n_no_slope"] < summary["n_seeds"]]
    assert len(sloped) > 0
    for case, row in sloped.iterrows():
        assert f"{row['angle_lab_deg']:.1f} ± {row['angle_lab_ci95']:.1f}" in angles, (case, angles)
    fractions = entries["results/smoke/segregation/fractions.png"]["caption"]
    stats = pd.read_csv(smoke_run.parent / "segregation" / "summary_stats.csv")
    for _, row in stats.iterrows():
        assert f"{row['method']} ({row['n_seeds']} heaps)" in fractions
        assert f"Cs {row['Cs_mean']:.3f} ± {row['Cs_ci95']:.3f}" in fractions
    assert "0.699" in fractions  # the paper's measured circle (decks/measured/segregation.yaml: 0.6986)
    page = (smoke_run / "summary.html").read_text()
    assert page.count("<tr>") == len(summary) + 1  # a header and one row per case
