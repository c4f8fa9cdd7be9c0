"""The wall's table parameters: how Table 1's k_w is read, and the particle-wall rolling friction."""

import copy
from pathlib import Path

import pytest
import yaml

from post import config, heap, liggghts, materials, restitution, tables

TABLES = config.load_tables(Path(__file__).resolve().parent.parent, "smoke")
MATS = TABLES["materials"]
WALL = MATS["materials"]["wall"]
SAND = MATS["materials"]["sand"]
DROP = TABLES["restitution"]["drop_test"]
HEAP = TABLES["repose"]["heap"]


def test_pfc_reading_converts_newton_per_metre_to_pascal():
    # k_w = 1e6 N/m; E = k / (4 R): 5e7 Pa at the 5 mm bead, 2.5e8-3.2e8 Pa over the 1.54-2 mm particles
    assert materials.wall_youngs_modulus(1.0e6, "pfc_contact_stiffness", 5.0e-3) == pytest.approx(5.0e7)
    assert materials.wall_youngs_modulus(1.0e6, "pfc_contact_stiffness", 1.0e-3) == pytest.approx(2.5e8)
    assert materials.wall_youngs_modulus(1.0e6, "pfc_contact_stiffness", 0.77e-3) == pytest.approx(3.247e8, rel=1e-3)
    assert materials.wall_youngs_modulus(1.0e6, "youngs_modulus") == 1.0e6
    with pytest.raises(ValueError, match="needs the particle radius"):
        materials.wall_youngs_modulus(1.0e6, "pfc_contact_stiffness")
    with pytest.raises(ValueError, match="unknown wall stiffness reading"):
        materials.wall_youngs_modulus(1.0e6, "pfc")


def test_table_defaults_keep_the_previous_wall():
    # the default reading and factor are the behaviour the decks were built with
    assert WALL["stiffness_reading"] == "youngs_modulus" and WALL["rolling_friction_factor"] == 1.0
    assert materials.youngs_modulus_of(WALL) == 1.0e6
    props = materials.contact_properties(["sand", "wall"], MATS["materials"], MATS["pair_rules"], restitution={"sand": 0.7})
    assert props["per_type"]["youngsModulus"] == [1.0e7, 1.0e6]
    assert props["per_pair"]["coefficientRollingFriction"] == [0.7, 0.7, 0.7, 0.7]


def test_drop_deck_follows_the_reading(tmp_path):
    pfc = dict(WALL, stiffness_reading="pfc_contact_stiffness")
    decks = {}
    for name, wall in (("youngs", WALL), ("pfc", pfc)):
        context = restitution.drop_context(SAND, wall, 0.7, DROP, DROP["contact"])
        decks[name] = liggghts.render_deck("drop.in.j2", context, tmp_path / f"{name}.in").read_text()
    assert "youngsModulus peratomtype 10000000.0 1000000.0" in decks["youngs"]
    assert "youngsModulus peratomtype 10000000.0 50000000.0" in decks["pfc"]
    # a stiffer base shortens the impact: the derived time step follows
    steps = [restitution.drop_context(SAND, w, 0.7, DROP, DROP["contact"])["timestep"] for w in (WALL, pfc)]
    assert steps[1] < steps[0]


def test_rolling_friction_factor_scales_only_particle_wall_pairs():
    mats = copy.deepcopy(MATS["materials"])
    mats["wall"]["rolling_friction_factor"] = 0.5
    props = materials.contact_properties(["sand", "rubber", "wall"], mats, MATS["pair_rules"],
                                         restitution={"sand": 0.7, "rubber": 0.3})
    m = props["per_pair"]["coefficientRollingFriction"]
    sand, rubber = mats["sand"]["rolling_friction"], mats["rubber"]["rolling_friction"]
    assert m[0] == sand and m[4] == rubber and m[1] == pytest.approx(0.5 * (sand + rubber))
    assert m[2] == pytest.approx(0.5 * sand) and m[5] == pytest.approx(0.5 * rubber)
    assert m[6] == m[2] and m[7] == m[5]
    # sliding friction is untouched: the wall's own 0.405
    assert props["per_pair"]["coefficientFriction"][2] == WALL["sliding_friction"]
    mats["wall"]["rolling_friction"] = 0.1
    with pytest.raises(ValueError, match="not both"):
        materials.contact_properties(["sand", "wall"], mats, MATS["pair_rules"], restitution={"sand": 0.7})


def test_heap_deck_follows_the_factor(tmp_path):
    case = next(c for c in TABLES["repose"]["cases"] if c["id"] == "sand")
    table = copy.deepcopy(MATS)
    table["materials"]["wall"]["rolling_friction_factor"] = 0.5
    context = heap.heap_context(case, HEAP, TABLES["repose"]["funnel"], table, {"sand": 0.7}, 500, 0)
    deck = liggghts.render_deck("heap.in.j2", context, tmp_path / "heap.in").read_text()
    assert "coefficientRollingFriction peratomtypepair 2 0.7 0.35 0.35 0.7" in deck


@pytest.mark.parametrize("edit, words", [
    ({"stiffness_reading": "pfc"}, ["stiffness_reading", "pfc"]),
    ({"rolling_friction_factor": -0.5}, ["rolling_friction_factor", "-0.5"]),
    ({"stiffnes": 1.0e6}, ["stiffnes"]),
])
def test_bad_wall_entries_are_rejected(tmp_path, root, edit, words):
    data = tables.load_yaml(root / "decks" / "materials.yaml")
    data["materials"]["wall"].update(edit)
    path = tmp_path / "materials.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(tables.TableError) as err:
        tables.load_table(path, "materials")
    for word in words:
        assert word in str(err.value)
