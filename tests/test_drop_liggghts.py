"""Bead drops with the real LIGGGHTS binary (one bead, about a second each)."""

from pathlib import Path

import pytest

import pandas as pd

from post import config, liggghts, restitution, restitution_study

pytestmark = pytest.mark.liggghts

ROOT = Path(__file__).resolve().parent.parent
TABLES = config.load_tables(ROOT, "smoke")
DROP = TABLES["restitution"]["drop_test"]          # the study's own drop procedure
HERTZ = {"model": "hertz", "rolling": "epsd2"}
# Stiff enough that gravity during the short contact is negligible: the height ratio is e^2.
STIFF = {"density": 2600.0, "youngs_modulus": 1.0e9, "poisson_ratio": 0.3, "sliding_friction": 0.3, "rolling_friction": 0.0}
SAND = TABLES["materials"]["materials"]["sand"]
WALL = TABLES["materials"]["materials"]["wall"]
# An independent check of a calibrated drop runs at another time step (half the study's), so it
# is not the simulation the root-finder converged on.
FINER = dict(DROP, timestep={k: 0.5 * v for k, v in DROP["timestep"].items()})


@pytest.mark.parametrize("e", [0.3, 0.5, 0.7, 0.9])
def test_height_ratio_is_e_squared_hertz(tmp_path, e):
    result = restitution.simulate_drop(tmp_path, STIFF, STIFF, e, DROP, HERTZ)
    assert result.alpha == pytest.approx(e**2, rel=0.02)
    # and not Eq. (1)'s reading alpha = e
    assert abs(result.alpha - e) > 0.05
    # the sampled apex agrees with the ballistic apex computed from the take-off velocity
    assert result.apex_sampled_m == pytest.approx(result.rebound_height_m, abs=2e-3)


def test_calibrated_mapping_reproduces_a_rebound(tmp_path):
    target_mm = 120.0
    target_alpha = restitution.alpha_from_heights(target_mm, 340.0, 5.0)
    runs = iter(range(100))

    def alpha_of(e):
        return restitution.simulate_drop(tmp_path / f"r{next(runs)}", SAND, WALL, e, DROP, HERTZ).alpha

    e, history = restitution.calibrate_restitution(alpha_of, target_alpha, xtol=1e-4)
    # not the converged run itself: an independent drop at half the time step
    check = restitution.simulate_drop(tmp_path / "check", SAND, WALL, e, FINER, HERTZ)
    assert check.timestep_s < 0.6 * restitution.simulate_drop(tmp_path / "same", SAND, WALL, e, DROP, HERTZ).timestep_s
    assert check.rebound_height_m * 1e3 == pytest.approx(target_mm, rel=0.02)
    assert len(history) >= 3  # found by iteration, not by a formula


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    """The study's own calibrated rows (sand and rubber beads on the wall), as summarize reports them."""
    work = tmp_path_factory.mktemp("calibration")
    rows = [restitution_study.run_calibration(TABLES, case, "calibrated", work / case)[0] for case in ("sand", "rubber")]
    return restitution_study.reported_damping(pd.concat(rows, ignore_index=True)).set_index("material")


@pytest.mark.parametrize("material", ["sand", "rubber"])
def test_reported_damping_ratio_reproduces_the_measured_rebound(tmp_path, calibration, material):
    row = calibration.loc[material]
    # the correct reading: about 0.11 (sand) and 0.37 (rubber); the paper's reading beside it
    assert row["zeta_from_rebound"] == pytest.approx({"sand": 0.111, "rubber": 0.367}[material], abs=0.01)
    assert row["zeta_paper_reading"] == pytest.approx({"sand": 0.220, "rubber": 0.626}[material], abs=0.002)
    mats = TABLES["materials"]["materials"]
    # the reported damping ratio, turned back into LIGGGHTS's input e (Eq. 1 is e(zeta)), in an
    # independent drop at half the time step, gives the measured rebound within its uncertainty
    e = restitution.alpha_from_zeta(row["zeta_from_rebound"])
    drop = restitution.simulate_drop(tmp_path / "reported", mats[material], WALL, e, FINER, HERTZ)
    assert abs(drop.rebound_height_m * 1e3 - row["measured_rebound_mm"]) <= row["measured_rebound_u_mm"]
    # the paper's reading, converted the same way, misses it by many uncertainties
    e_paper = restitution.alpha_from_zeta(row["zeta_paper_reading"])
    paper = restitution.simulate_drop(tmp_path / "paper", mats[material], WALL, e_paper, FINER, HERTZ)
    assert abs(paper.rebound_height_m * 1e3 - row["measured_rebound_mm"]) > 5 * row["measured_rebound_u_mm"]


def test_unreachable_rebound_is_reported(tmp_path):
    runs = iter(range(100))

    def alpha_of(e):
        return restitution.simulate_drop(tmp_path / f"r{next(runs)}", SAND, WALL, e, DROP, HERTZ).alpha

    with pytest.raises(ValueError, match="outside the reachable range"):
        restitution.calibrate_restitution(alpha_of, 1.2)


def test_time_step_above_limit_fails(tmp_path):
    too_coarse = dict(DROP, timestep={"rayleigh_fraction": 0.5, "contact_fraction": 0.5}, rayleigh_limit=0.2)
    with pytest.raises(liggghts.LiggghtsError, match="Rayleigh time"):
        restitution.simulate_drop(tmp_path, SAND, WALL, 0.5, too_coarse, HERTZ)


def test_liggghts_error_is_reported_with_its_message(tmp_path):
    deck = tmp_path / "bad.in"
    deck.write_text("units si\natom_style granular\nthis_is_not_a_command 1\n")
    with pytest.raises(liggghts.LiggghtsError, match="ERROR"):
        liggghts.run_liggghts(deck)


def test_no_apex_within_time_limit_fails(tmp_path):
    short = dict(DROP, max_time=0.05)
    with pytest.raises(liggghts.LiggghtsError, match="no rebound apex"):
        restitution.simulate_drop(tmp_path, SAND, WALL, 0.5, short, HERTZ)
