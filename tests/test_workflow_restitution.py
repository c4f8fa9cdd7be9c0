"""The restitution study end to end: a real Snakemake run of the smoke scale with real LIGGGHTS."""

import numpy as np
import pandas as pd
import pytest

from post import config, restitution
from tests.conftest import RESTITUTION_TARGETS, report_entries, report_gaps

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

REPORT_PAGES = ["results/smoke/restitution/calibration.html", "results/smoke/restitution/damping_consistency.html"]


@pytest.fixture(scope="module")
def smoke_run(smoke_restitution):
    # the session's one smoke restitution run (tests/conftest.py), shared with the heap studies
    assert set(REPORT_PAGES) <= set(RESTITUTION_TARGETS)
    return smoke_restitution / "results" / "smoke" / "restitution"


def test_alpha_vs_zeta_follows_e_squared_not_eq1(smoke_run):
    sweep = pd.read_csv(smoke_run / "alpha_vs_zeta.csv")
    for column in ("contact_model", "density", "youngs_modulus", "zeta", "e", "alpha_sim"):
        assert column in sweep
    assert set(sweep["contact_model"]) == {"hertz", "hooke"}
    assert set(sweep["density"]) == {1300, 2600}
    damped = sweep[(sweep["zeta"] > 0.1) & (sweep["zeta"] < 0.5)]
    assert len(damped) >= 8
    # the simulated height ratio is e^2 (within a few percent), far below Eq. (1)'s alpha = e
    assert np.allclose(damped["alpha_sim"], damped["e"] ** 2, rtol=0.06)
    assert (damped["alpha_sim"] < 0.6 * damped["e"]).all()


def test_calibration_table(smoke_run, tmp_path):
    cal = pd.read_csv(smoke_run / "calibration.csv").set_index(["material", "mapping"])
    for column in ("measured_rebound_mm", "e_input", "simulated_rebound_mm", "rel_error",
                   "zeta_from_rebound", "zeta_paper_reading", "zeta_input"):
        assert column in cal
    # the paper's mapping misses the measured sand rebound by about half
    assert -0.6 < cal.loc[("sand", "paper"), "rel_error"] < -0.4
    assert cal.loc[("sand", "paper"), "e_input"] == pytest.approx(0.4925, abs=1e-3)
    # reported damping ratios: the correct reading (about 0.11 and 0.37) and the paper's beside it
    assert cal.loc[("sand", "calibrated"), "zeta_from_rebound"] == pytest.approx(0.111, abs=0.01)
    assert cal.loc[("rubber", "calibrated"), "zeta_from_rebound"] == pytest.approx(0.367, abs=0.01)
    assert cal.loc[("sand", "paper"), "zeta_paper_reading"] == pytest.approx(0.220, abs=0.002)
    assert cal.loc[("rubber", "paper"), "zeta_paper_reading"] == pytest.approx(0.626, abs=0.002)
    # "calibrated within 2 %" checked against an independent drop at half the time step (the
    # table's own simulated_rebound_mm is the run the root-finder converged on)
    tables = config.load_tables(smoke_run.parents[2], "smoke")
    drop = dict(tables["restitution"]["drop_test"])
    drop["timestep"] = {k: 0.5 * v for k, v in drop["timestep"].items()}
    mats = tables["materials"]["materials"]
    for material in ("sand", "rubber"):
        row = cal.loc[(material, "calibrated")]
        e = restitution.alpha_from_zeta(row["zeta_from_rebound"])
        check = restitution.simulate_drop(tmp_path / material, mats[material], mats["wall"], e, drop, drop["contact"])
        assert abs(check.rebound_height_m * 1e3 - row["measured_rebound_mm"]) < 0.02 * row["measured_rebound_mm"]
        assert abs(check.rebound_height_m * 1e3 - row["measured_rebound_mm"]) <= row["measured_rebound_u_mm"]


def test_damping_ratio_swap_is_flagged(smoke_run):
    check = pd.read_csv(smoke_run / "damping_consistency.csv")
    table1 = check[check["source"] == "zeta_table1"]
    text = check[check["source"] == "zeta_text"]
    assert not table1["consistent"].any() and table1["message"].str.contains("swapped").all()
    assert text["consistent"].all()


def test_figures_and_benchmarks_exist(smoke_run):
    assert (smoke_run / "alpha_vs_zeta.png").stat().st_size > 10_000
    assert (smoke_run / "rebound_heights.png").stat().st_size > 10_000
    benchmarks = list((smoke_run.parent / "benchmarks" / "restitution").rglob("*.tsv"))
    assert len(benchmarks) >= 12  # 8 sweep series + 4 calibration jobs


def test_the_report_holds_every_restitution_figure_with_its_caption(smoke_run):
    targets = ["results/smoke/restitution/calibration.csv", "results/smoke/restitution/alpha_vs_zeta.csv", *REPORT_PAGES]
    figures, gaps = report_gaps(smoke_run.parents[2], targets, ["restitution"])
    assert {"alpha_vs_zeta.png", "rebound_heights.png", "calibration.html"} <= {f.rsplit("/", 1)[-1] for f in figures}
    assert gaps == []
    # this run's numbers, read here from the calibration table
    caption = report_entries(smoke_run.parents[2], targets)["results/smoke/restitution/rebound_heights.png"]["caption"]
    for _, row in pd.read_csv(smoke_run / "calibration.csv").iterrows():
        assert f"{row['material']}, {row['mapping']} mapping: input e {row['e_input']:.3f}" in caption
        assert f"zeta_from_rebound {row['zeta_from_rebound']:.3f}" in caption
