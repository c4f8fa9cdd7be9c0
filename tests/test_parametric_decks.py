"""The parametric study's configurations and the decks they generate (no simulation)."""

import math

import pytest

from post import config, liggghts, parametric, restitution


@pytest.fixture(scope="module")
def tables(root):
    return config.load_tables(root, "smoke")


@pytest.fixture(scope="module")
def configs(tables):
    return {c["id"]: c for c in parametric.configurations(tables["parametric"])}


def test_twenty_configurations_nineteen_distinct(configs):
    studies = [c for c in configs.values() if c["study"] != "stiffness_check"]
    assert len(studies) == 5 + 15
    # Table 3's case 1 (2600/1300, sliding 0.3) is the density-friction grid's ratio 2 at 0.3
    assert configs["case1"]["key"] == configs["rho2-fs0.3"]["key"]
    assert len({c["key"] for c in studies}) == 19


def test_stiffness_scaling_keeps_the_ratio_and_shares_the_grid_scale(tables):
    table = tables["parametric"]
    check_scales = [1e-2, 1e-1]
    scaled = {c["id"]: c for c in parametric.configurations(table, 1e-3, check_scales)}
    assert scaled["case3"]["A"]["youngs_modulus"] == 1e7 and scaled["case3"]["B"]["youngs_modulus"] == 1e5
    # the check's factors plus the grid's own; the grid's one is the Table 3 case itself
    check = [c for c in scaled.values() if c["study"] == "stiffness_check"]
    factors = sorted(c["stiffness_scale"] for c in check)
    assert factors == [1e-3, 1e-2, 1e-1]
    same = next(c for c in check if c["stiffness_scale"] == 1e-3)
    assert same["key"] == scaled[table["stiffness_check"]["case"]]["key"]
    assert len({c["key"] for c in check}) == len(check)
    # what is simulated: one entry per key, listing every id that shares it
    keys = parametric.by_key(list(scaled.values()))
    assert sorted(keys[scaled["case1"]["key"]]["ids"]) == ["case1", "case1-stiffness0.001", "rho2-fs0.3"]


def test_equal_values_written_differently_are_one_configuration():
    table = {"ingredient": {"density": 1300, "damping_ratio": 0.2, "youngs_modulus": 1e8, "poisson_ratio": 0.3,
                            "rolling_friction": 0.6, "sliding_friction": 0.3},
             "table3": [{"id": "equal", "A": {}, "B": {"density": 1300.0}}],
             "density_friction": {"density_ratios": [1], "sliding_frictions": [0.3]}}
    configs = parametric.configurations(table, 0.01)
    assert configs[0]["key"] == configs[1]["key"]
    assert parametric.differing_properties(configs[0]) == []


def test_one_property_differs_per_table3_case(configs):
    for case_id in ("case1", "case2", "case3", "case4", "case5"):
        a, b = configs[case_id]["A"], configs[case_id]["B"]
        assert len([k for k in a if a[k] != b[k]]) == 1, case_id


def test_stiff_case_needs_hard_particles_and_a_smaller_step(configs, tables, tmp_path):
    soft = parametric.heap_context(configs["case1"], tables, 1500, 0)
    stiff = parametric.heap_context(configs["case3"], tables, 1500, 0)
    assert stiff["props"]["hard_particles"] and not soft["props"]["hard_particles"]
    # the Rayleigh time scales as 1/sqrt(E): 1e10 against 1e8 Pa is a 10x smaller time step
    assert soft["timestep"] / stiff["timestep"] == pytest.approx(10.0, rel=1e-6)
    deck = liggghts.render_deck("heap.in.j2", stiff, tmp_path / "heap.in").read_text()
    assert "hard_particles yes" in deck
    assert "youngsModulus peratomtype 10000000000.0 100000000.0 1000000.0" in deck  # A, B, wall


def test_damping_ratio_sets_the_input_restitution(configs, tables):
    context = parametric.heap_context(configs["case2"], tables, 1500, 0)
    e = context["props"]["per_pair"]["coefficientRestitution"]
    e_b = restitution.alpha_from_zeta(0.4)
    assert e[3 + 1] == pytest.approx(e_b)  # B-B entry of the 3 x 3 matrix (A, B, wall)
    assert e[0] == pytest.approx(restitution.alpha_from_zeta(0.2))
    assert not math.isclose(e[0], e[4])
