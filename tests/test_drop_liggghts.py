"""Bead drops with the real LIGGGHTS binary (one bead, about a second each)."""

from pathlib import Path

import pytest

from post import config, liggghts, restitution

pytestmark = pytest.mark.liggghts

ROOT = Path(__file__).resolve().parent.parent
TABLES = config.load_tables(ROOT, "smoke")
DROP = TABLES["restitution"]["drop_test"]          # the study's own drop procedure
HERTZ = {"model": "hertz", "rolling": "epsd2"}
# Stiff enough that gravity during the short contact is negligible: the height ratio is e^2.
STIFF = {"density": 2600.0, "youngs_modulus": 1.0e9, "poisson_ratio": 0.3, "sliding_friction": 0.3, "rolling_friction": 0.0}
SAND = TABLES["materials"]["materials"]["sand"]
WALL = TABLES["materials"]["materials"]["wall"]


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
    check = restitution.simulate_drop(tmp_path / "check", SAND, WALL, e, DROP, HERTZ)
    assert check.rebound_height_m * 1e3 == pytest.approx(target_mm, rel=0.02)
    assert len(history) >= 3  # found by iteration, not by a formula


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
