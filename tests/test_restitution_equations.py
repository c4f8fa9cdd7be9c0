"""Eq. (1) and Eq. (2) of the paper, their inverses, and the measured-data derivations."""

import math

import numpy as np
import pytest

from post import config, restitution


def test_eq1_known_values():
    assert restitution.alpha_from_zeta(0.0) == 1.0
    # the paper's own pairs: zeta 0.22 -> alpha 0.49, zeta 0.63 -> alpha 0.078
    assert restitution.alpha_from_zeta(0.22) == pytest.approx(0.4924, abs=5e-4)
    assert restitution.alpha_from_zeta(0.63) == pytest.approx(0.0782, abs=5e-4)
    assert restitution.alpha_from_zeta(0.5) == pytest.approx(math.exp(-0.5 * math.pi / math.sqrt(0.75)))


def test_eq1_inverse_round_trip():
    zeta = np.linspace(0.0, 0.95, 50)
    assert np.allclose(restitution.zeta_from_alpha(restitution.alpha_from_zeta(zeta)), zeta, atol=1e-12)


def test_eq1_is_liggghts_damping_relation():
    # LIGGGHTS: beta = -ln e / sqrt(ln^2 e + pi^2); Eq. (1)'s inverse is the same function of e
    for e in (0.078, 0.3, 0.49, 0.9):
        beta = -math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi**2)
        assert restitution.zeta_from_alpha(e) == pytest.approx(beta, rel=1e-12)


@pytest.mark.parametrize("bad", [-0.1, 1.0, 1.5])
def test_eq1_rejects_out_of_range(bad):
    with pytest.raises(ValueError):
        restitution.alpha_from_zeta(bad)


def test_eq2_and_inverse():
    assert restitution.alpha_from_heights(170.0, 340.0, 5.0) == pytest.approx(165.0 / 335.0)
    assert restitution.rebound_from_alpha(165.0 / 335.0, 340.0, 5.0) == pytest.approx(170.0)
    with pytest.raises(ValueError):
        restitution.alpha_from_heights(1.0, 5.0, 5.0)


def test_mapping_names():
    assert restitution.restitution_for_mapping("paper", 0.49) == 0.49
    assert restitution.restitution_for_mapping("calibrated", 0.49, 0.7) == 0.7
    with pytest.raises(ValueError, match="unknown restitution mapping"):
        restitution.restitution_for_mapping("papr", 0.49)


def test_measured_rebound_matches_paper_alpha(root):
    tables = config.load_tables(root, "smoke")
    silica = config.measured_rebound(tables["measured_restitution"], "silica")
    rubber = config.measured_rebound(tables["measured_restitution"], "rubber")
    assert silica["alpha"] == pytest.approx(0.49, abs=0.005)
    # the paper's 0.078 is 2.3 thousandths below Eq. (2) of its own 31.9 mm: (26.9/335)
    assert rubber["alpha"] == pytest.approx(26.9 / 335.0, rel=1e-9)
    # 1 mm reading uncertainty on h over H - r = 335 mm dominates alpha's uncertainty
    assert silica["alpha_u"] == pytest.approx(1.0 / 335.0, rel=0.15)


def test_swapped_damping_ratios_are_detected():
    alphas = {"silica": 0.4925, "rubber": 0.0803}
    u = {"silica": 0.006, "rubber": 0.008}
    swapped = restitution.damping_consistency({"silica": 0.63, "rubber": 0.22}, alphas, u)
    assert [r["consistent"] for r in swapped] == [False, False]
    assert "swapped" in swapped[0]["message"] and "silica" in swapped[0]["message"]
    right = restitution.damping_consistency({"silica": 0.22, "rubber": 0.63}, alphas, u)
    assert all(r["consistent"] for r in right)
