"""The restitution study end to end: a real Snakemake run of the smoke scale with real LIGGGHTS."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tests.conftest import copy_project

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory, root):
    work = tmp_path_factory.mktemp("restitution")
    copy_project(work)
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "--cores", "2",
         "results/smoke/restitution/calibration.csv", "results/smoke/restitution/alpha_vs_zeta.csv",
         "--config", "scale=smoke"],
        cwd=work, capture_output=True, text=True, timeout=900,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return work / "results" / "smoke" / "restitution"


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


def test_calibration_table(smoke_run):
    cal = pd.read_csv(smoke_run / "calibration.csv").set_index(["material", "mapping"])
    for column in ("measured_rebound_mm", "e_input", "simulated_rebound_mm", "rel_error"):
        assert column in cal
    # the paper's mapping misses the measured sand rebound by about half; calibrated within 2 %
    assert -0.6 < cal.loc[("sand", "paper"), "rel_error"] < -0.4
    assert abs(cal.loc[("sand", "calibrated"), "rel_error"]) < 0.02
    assert abs(cal.loc[("rubber", "calibrated"), "rel_error"]) < 0.02
    assert cal.loc[("sand", "paper"), "e_input"] == pytest.approx(0.4925, abs=1e-3)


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
