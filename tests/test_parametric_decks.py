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
    assert len(configs) == 5 + 15
    # Table 3's case 1 (2600/1300, sliding 0.3) is the density-friction grid's ratio 2 at 0.3
    assert configs["case1"]["key"] == configs["rho2-fs0.3"]["key"]
    assert len({c["key"] for c in configs.values()}) == 19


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
