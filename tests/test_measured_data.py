"""Measured data of every study in one form (post/measured.py), and truth files of planted effects.

The paper's data (decks/measured/paper.yaml) loads and holds exactly the values its text states;
every bad file is rejected before any simulation with the file, the measurement and the field named.
"""

import copy
import math
import subprocess
import sys

import pytest
import yaml

from post import config, measured, tables
from post.measured import MeasuredDataError, load_measured, load_truth
from tests.conftest import ROOT

PAPER = ROOT / "decks" / "measured" / "paper.yaml"

# One valid measurement of every kind; bad cases edit one of them.
GOOD = {
    "dataset": "lab",
    "source": "a test laboratory",
    "measurements": [
        {"study": "restitution", "observable": "rebound_height",
         "conditions": {"material": "sand", "drop_height": 340.0},
         "value": 170.0, "uncertainty": 1.0, "unit": "mm"},                                              # 0
        {"study": "restitution", "observable": "rebound_height",
         "conditions": {"material": "rubber", "drop_height": 170.0},
         "value": 0.016, "uncertainty": 0.001, "unit": "m"},                                             # 1
        {"study": "repose", "observable": "angle_lab", "conditions": {"rubber_fraction": 0.0},
         "value": 31.1, "uncertainty": 1.0, "unit": "deg"},                                              # 2
        {"study": "repose", "observable": "heap_height", "conditions": {"rubber_fraction": 0.5},
         "value": 18.0, "uncertainty": 0.5, "unit": "mm"},                                               # 3
        {"study": "segregation", "observable": "sand_fraction_inner", "conditions": {"rubber_fraction": 0.5},
         "value": 69.86, "uncertainty": 2.0, "unit": "percent"},                                         # 4
        {"study": "segregation", "observable": "Cs", "conditions": {"rubber_fraction": 0.25},
         "value": 0.2, "uncertainty": 0.05, "unit": "1"},                                                # 5
    ],
}


def write(tmp_path, doc, name="lab.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def edited(index, **changes):
    """GOOD with measurement ``index`` updated (a value of None deletes the field)."""
    doc = copy.deepcopy(GOOD)
    item = doc["measurements"][index]
    for key, value in changes.items():
        if value is None:
            item.pop(key)
        else:
            item[key] = value
    return doc


def appended(*items):
    """GOOD with ``items`` added at its end."""
    doc = copy.deepcopy(GOOD)
    doc["measurements"] += list(items)
    return doc


def rejection(tmp_path, doc) -> str:
    """The message of loading ``doc``, which must fail; every line starts with the file."""
    path = write(tmp_path, doc)
    with pytest.raises(MeasuredDataError) as err:
        load_measured(path, root=ROOT)
    message = str(err.value)
    for line in message.splitlines():
        assert line.startswith(f"{path}: "), line
    return message


# ----------------------------------------------------------------------------- the paper's data


def test_paper_holds_exactly_the_stated_values():
    data = load_measured(PAPER, root=ROOT)
    assert data.dataset == "paper"
    got = sorted((m.study, m.observable, tuple(sorted(m.conditions.items())), m.value, m.unit)
                 for m in data.measurements)
    assert got == sorted([
        ("restitution", "rebound_height", (("drop_height", 340.0), ("material", "sand")), 170.0, "mm"),
        ("restitution", "rebound_height", (("drop_height", 340.0), ("material", "rubber")), 31.9, "mm"),
        ("repose", "angle_lab", (("rubber_fraction", 0.0),), 31.1, "deg"),
        ("segregation", "sand_fraction_inner", (("rubber_fraction", 0.5),), 0.6986, "fraction"),
        ("segregation", "sand_fraction_outer", (("rubber_fraction", 0.5),), 0.3209, "fraction"),
    ])
    assert all(m.basis and "paper text" in m.basis for m in data.measurements)
    assert not any(m.observable == "Cs" for m in data.measurements)  # Eq. (5) of the two fractions


def test_paper_agrees_with_the_study_tables():
    """paper.yaml is derived from decks/measured/*.yaml: same values, same uncertainties."""
    data = {(m.study, m.observable, tuple(sorted(m.conditions.items()))): m
            for m in load_measured(PAPER, root=ROOT).measurements}
    rest = tables.load_table(ROOT / "decks/measured/restitution.yaml", "measured_restitution")
    drop = rest["drop_height_mm"]["value"]
    for bead, material in (("silica", "sand"), ("rubber", "rubber")):
        m = data[("restitution", "rebound_height", (("drop_height", drop), ("material", material)))]
        assert m.value == rest["beads"][bead]["rebound_mm"]["value"]
        # the standard uncertainty of the mean as the calibration combines it (post.config.measured_rebound)
        assert m.uncertainty_si == pytest.approx(config.measured_rebound(rest, bead)["rebound_u_m"], abs=1e-7)
    sand = tables.load_table(ROOT / "decks/measured/repose.yaml", "measured_repose")["angles_deg"]["sand"]
    m = data[("repose", f"angle_{sand['operator']}", (("rubber_fraction", 0.0),))]
    assert (m.value, m.uncertainty) == (sand["value"], sand["uncertainty"])
    seg = tables.load_table(ROOT / "decks/measured/segregation.yaml", "measured_segregation")["measured"]
    for name, entry in seg.items():
        m = data[("segregation", name, (("rubber_fraction", 0.5),))]
        assert (m.value, m.uncertainty) == (entry["value"], entry["uncertainty"])


def test_units_convert_to_the_base_unit(tmp_path):
    m = load_measured(write(tmp_path, GOOD), root=ROOT).measurements
    assert m[0].value_si == pytest.approx(0.170) and m[0].uncertainty_si == pytest.approx(1e-3)
    assert m[0].si_unit == "m"
    assert m[1].value_si == pytest.approx(0.016) and m[1].unit == "m"
    assert m[1].conditions_si == {"material": "rubber", "drop_height": pytest.approx(0.170)}
    assert m[2].value_si == 31.1 and m[2].si_unit == "deg"
    assert m[4].value == 69.86 and m[4].value_si == pytest.approx(0.6986)
    assert m[4].uncertainty_si == pytest.approx(0.02)
    assert "ruler_reading" in m[2].operator and "plan_view" in m[4].operator


def test_replicates_give_the_mean_and_its_standard_uncertainty(tmp_path):
    reps = [30.6, 31.1, 31.6]
    m = load_measured(write(tmp_path, edited(2, value=None, uncertainty=reps)), root=ROOT).measurements[2]
    assert m.value == pytest.approx(31.1)
    assert m.uncertainty == pytest.approx(0.5 / math.sqrt(3))  # sample sd 0.5 over sqrt(n)
    assert m.replicates == tuple(reps)
    # a value given with its replicates may differ from their mean by its rounding only
    assert load_measured(write(tmp_path, edited(2, value=31.1, uncertainty=[31.0, 31.14])), root=ROOT)
    assert load_measured(write(tmp_path, edited(2, value=31, uncertainty=[30.6, 31.1, 31.6])), root=ROOT)


# ----------------------------------------------------------------------------- bad measured data

_INNER_025 = {"study": "segregation", "observable": "sand_fraction_inner", "conditions": {"rubber_fraction": 0.25},
              "value": 0.45, "uncertainty": 0.02, "unit": "fraction"}
_OUTER_025 = dict(_INNER_025, observable="sand_fraction_outer", value=0.3)
_ANGLE = "measurement 2 (repose/angle_lab)"
_INNER = "measurement 4 (segregation/sand_fraction_inner)"
_REBOUND = "measurement 0 (restitution/rebound_height)"

# name: (document, words the message must contain)
BAD = {
    "unknown study": (edited(0, study="restitutoin"),
                      ["measurement 0 (restitutoin/rebound_height)", "field 'study'", "unknown study 'restitutoin'"]),
    "unknown observable": (edited(2, observable="angle"),
                           ["measurement 2 (repose/angle)", "field 'observable'", "unknown observable 'angle'",
                            "angle_lab"]),
    "observable of another study": (edited(2, observable="rebound_height"),
                                    ["measurement 2 (repose/rebound_height)", "field 'observable'",
                                     "unknown observable"]),
    "unknown condition": (edited(2, conditions={"rubber_fraction": 0.0, "drop_height": 60.0}),
                          [_ANGLE, "field 'conditions.drop_height'", "unknown condition"]),
    "misspelled condition": (edited(2, conditions={"rubber_fracton": 0.0}),
                             [_ANGLE, "field 'conditions.rubber_fracton'", "unknown condition",
                              "field 'conditions.rubber_fraction': required condition is missing"]),
    "unknown material": (edited(0, conditions={"material": "silica", "drop_height": 340.0}),
                         [_REBOUND, "field 'conditions.material'", "unknown material 'silica'"]),
    "missing uncertainty": (edited(2, uncertainty=None),
                            [_ANGLE, "field 'uncertainty'", "required field is missing"]),
    "zero uncertainty": (edited(2, uncertainty=0.0), [_ANGLE, "field 'uncertainty'", "greater than 0"]),
    "negative uncertainty": (edited(4, uncertainty=-2.0), [_INNER, "field 'uncertainty'", "greater than 0"]),
    "fraction above 1": (edited(4, value=1.2, unit="fraction"), [_INNER, "field 'value'", "[0, 1]"]),
    "negative fraction": (edited(4, value=-0.1, unit="fraction"), [_INNER, "field 'value'", "[0, 1]"]),
    "percent above 100": (edited(4, value=120.0),
                          [_INNER, "field 'value'", "120 percent is outside the physical range [0, 100] percent"]),
    "percent written as a fraction": (edited(4, unit="1"),
                                      [_INNER, "field 'value'", "69.86 is outside the physical range [0, 1] of"]),
    "Cs above 1": (edited(5, value=1.5), ["measurement 5 (segregation/Cs)", "field 'value'", "[-1, 1]"]),
    "angle 0": (edited(2, value=0.0), [_ANGLE, "field 'value'", "(0, 90)"]),
    "angle 90": (edited(2, value=90.0), [_ANGLE, "field 'value'", "(0, 90)"]),
    "angle above 90": (edited(2, value=95.0), [_ANGLE, "field 'value'", "(0, 90)"]),
    "negative heap height": (edited(3, value=-18.0),
                             ["measurement 3 (repose/heap_height)", "field 'value'", "-18 mm", "(0, inf)"]),
    "negative rebound": (edited(0, value=-5.0), [_REBOUND, "field 'value'", "(0, inf)"]),
    "rebound above the release": (edited(0, value=400.0),
                                  [_REBOUND, "field 'value'", "exceeds the drop height 340 mm"]),
    "negative drop height": (edited(0, conditions={"material": "sand", "drop_height": -340.0}),
                             [_REBOUND, "field 'conditions.drop_height'", "(0, inf)"]),
    "rubber fraction above 1": (edited(2, conditions={"rubber_fraction": 1.5}),
                                [_ANGLE, "field 'conditions.rubber_fraction'", "[0, 1]"]),
    "segregation of one material": (edited(4, conditions={"rubber_fraction": 0.0}),
                                    [_INNER, "field 'conditions.rubber_fraction'", "needs a mixture"]),
    "length unit for an angle": (edited(2, unit="mm"),
                                 [_ANGLE, "field 'unit'", "'mm' does not fit angle_lab", "allowed: deg"]),
    "radians": (edited(2, unit="rad"), [_ANGLE, "field 'unit'", "'rad' does not fit"]),
    "angle unit for a height": (edited(0, unit="deg"), [_REBOUND, "field 'unit'", "'deg' does not fit", "mm"]),
    "length unit for a fraction": (edited(4, unit="mm"), [_INNER, "field 'unit'", "'mm' does not fit"]),
    "unit written as a number": (edited(5, unit=1), ["measurement 5 (segregation/Cs)", "field 'unit'", "not a string"]),
    "quoted value": (edited(2, value="31.1"), [_ANGLE, "field 'value'", "'31.1' is a string", "quoted number"]),
    "quoted uncertainty": (edited(2, uncertainty="1.0"), [_ANGLE, "field 'uncertainty'", "quoted number"]),
    "quoted replicate": (edited(2, value=None, uncertainty=[30.6, "31.1"]),
                         [_ANGLE, "field 'uncertainty.1'", "quoted number"]),
    "quoted condition": (edited(2, conditions={"rubber_fraction": "0.0"}),
                         [_ANGLE, "field 'conditions.rubber_fraction'", "quoted number"]),
    "duplicated measurement": (appended(dict(GOOD["measurements"][2], value=32.0)),
                               ["measurement 6 (repose/angle_lab)", "field 'conditions'", "duplicated measurement",
                                "measurement 2 has"]),
    "replicates of one value": (edited(2, value=None, uncertainty=[31.1, 31.1, 31.1]),
                                [_ANGLE, "field 'uncertainty'", "all 31.1", "standard deviation is 0"]),
    "a single replicate": (edited(2, value=None, uncertainty=[31.1]), [_ANGLE, "field 'uncertainty'", "at least 2"]),
    "value not the mean of its replicates": (edited(2, value=31.3, uncertainty=[30.6, 31.1, 31.6]),
                                             [_ANGLE, "field 'value'", "not the mean 31.1"]),
    "replicate out of range": (edited(2, value=None, uncertainty=[30.0, 95.0]),
                               [_ANGLE, "field 'uncertainty.1'", "(0, 90)"]),
    "missing value": (edited(2, value=None), [_ANGLE, "field 'value'", "required field is missing"]),
    "unknown field": (edited(2, uncertainity=1.0), [_ANGLE, "field 'uncertainity'", "unknown field"]),
    "Cs with both of its fractions": (appended(_INNER_025, _OUTER_025),
                                      ["measurement 5 (segregation/Cs)", "field 'observable'",
                                       "measurements 6 and 7", "twice"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_measured_data_is_rejected(tmp_path, case):
    doc, words = BAD[case]
    message = rejection(tmp_path, doc)
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"


def test_cs_with_one_fraction_is_accepted(tmp_path):
    """Cs is dependent only on both fractions together: one of them alone does not determine it."""
    assert load_measured(write(tmp_path, appended(_INNER_025)), root=ROOT)


def test_bad_top_level_fields_are_named(tmp_path):
    doc = copy.deepcopy(GOOD)
    del doc["source"]
    doc["dataset"] = "a lab/with a slash"
    message = rejection(tmp_path, doc)
    assert "field 'source': required field is missing" in message
    assert "field 'dataset'" in message
    assert "field 'measurements'" in rejection(tmp_path, dict(GOOD, measurements=[]))


def test_every_problem_is_reported_at_once(tmp_path):
    doc = edited(2, unit="mm")
    doc["measurements"][4]["value"] = 150.0
    lines = rejection(tmp_path, doc).splitlines()
    assert len(lines) == 2
    assert f"{_ANGLE}: field 'unit'" in lines[0]
    assert f"{_INNER}: field 'value'" in lines[1]


def test_yaml_errors_name_the_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("dataset: lab\nsource: x\nmeasurements: [\n")
    with pytest.raises(MeasuredDataError, match=f"^{path}: YAML syntax error"):
        load_measured(path, root=ROOT)
    assert issubclass(MeasuredDataError, ValueError)


# ----------------------------------------------------------------------------- truth files


def test_candidates_are_one_list():
    assert set(measured.CANDIDATES) == {"size_ratio", "polydispersity", "rubber_density", "cross_friction",
                                        "cohesion", "pp_restitution", "speed_dependent_restitution"}
    # at least one candidate can show in the drop test
    assert any("restitution" in c.acts_on for c in measured.CANDIDATES.values())


def test_truth_defaults_hold_conditions_out(tmp_path):
    doc = {"dataset": "planted", "extension": "rubber_density", "value": 1100, "seed": 7}
    truth = load_truth(write(tmp_path, doc), root=ROOT)
    assert (truth.extension, truth.value, truth.seed) == ("rubber_density", 1100.0, 7)
    assert truth.candidate.unit == "kg/m3"
    assert truth.conditions["rubber_fraction"] == (0.0, 0.25, 0.5, 0.75, 1.0)
    assert len(truth.conditions["drop_height"]) == 2 and 340.0 in truth.conditions["drop_height"]
    assert truth.conditions["material"] == ("rubber", "sand")
    doc = {"dataset": "null", "extension": "none", "value": None, "seed": 0,
           "conditions": {"rubber_fraction": [0.0, 0.5]}}
    none = load_truth(write(tmp_path, doc), root=ROOT)
    assert none.extension is None and none.value is None and none.candidate is None
    assert none.conditions["rubber_fraction"] == (0.0, 0.5)       # given: replaces the default
    assert none.conditions["drop_height"] == (340.0, 170.0)       # not given: the default


TRUTH = {"dataset": "planted", "extension": "cross_friction", "value": 0.4, "seed": 3}
BAD_TRUTH = {
    "unknown extension": ({"extension": "density"}, ["field 'extension'", "unknown extension 'density'"]),
    "value given for none": ({"extension": "none"}, ["field 'value'", "extension none", "null"]),
    "null value for a candidate": ({"value": None}, ["field 'value'", "cross_friction needs its parameter"]),
    "value out of range": ({"extension": "pp_restitution", "value": -0.5}, ["field 'value'", "(0, inf)"]),
    "unknown observable": ({"observables": ["rebound_height", "angle"]},
                           ["field 'observables.1'", "unknown observable 'angle'"]),
    "Cs counted twice": ({"observables": ["Cs", "sand_fraction_inner", "sand_fraction_outer"]},
                         ["field 'observables'", "twice"]),
    "quoted value": ({"value": "0.4"}, ["field 'value'", "quoted number"]),
    "boolean value": ({"value": True}, ["field 'value'"]),
    "negative seed": ({"seed": -1}, ["field 'seed'", "at least 0"]),
    "quoted seed": ({"seed": "3"}, ["field 'seed'", "'3' is a string", "quoted number"]),
    "fractional seed": ({"seed": 3.5}, ["field 'seed'"]),
    "unknown condition": ({"conditions": {"rubber_fracton": [0.5]}},
                          ["field 'conditions.rubber_fracton'", "unknown condition"]),
    "condition out of range": ({"conditions": {"rubber_fraction": [0.0, 1.5]}},
                               ["field 'conditions.rubber_fraction.1'", "[0, 1]"]),
    "quoted condition": ({"conditions": {"drop_height": [340.0, "170"]}},
                         ["field 'conditions.drop_height.1'", "quoted number"]),
    "unknown material": ({"conditions": {"material": ["sand", "glass"]}},
                         ["field 'conditions.material.1'", "unknown material 'glass'"]),
    "repeated condition value": ({"conditions": {"drop_height": [340.0, 340.0]}}, ["field 'conditions.drop_height'"]),
    "unknown field": ({"seeds": 3}, ["field 'seeds'", "unknown field"]),
}


@pytest.mark.parametrize("case", sorted(BAD_TRUTH))
def test_bad_truth_is_rejected(tmp_path, case):
    changes, words = BAD_TRUTH[case]
    path = write(tmp_path, {**TRUTH, **changes}, "truth.yaml")
    with pytest.raises(MeasuredDataError) as err:
        load_truth(path, root=ROOT)
    message = str(err.value)
    assert message.startswith(f"{path}: ")
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"


def test_missing_value_for_a_candidate_is_rejected(tmp_path):
    path = write(tmp_path, {k: v for k, v in TRUTH.items() if k != "value"}, "truth.yaml")
    with pytest.raises(MeasuredDataError, match="field 'value': required field is missing"):
        load_truth(path, root=ROOT)


# ----------------------------------------------------------------------------- command line


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "post.measured", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_cli_prints_the_paper_table():
    out = run_cli("decks/measured/paper.yaml")
    assert out.returncode == 0, out.stderr
    assert "dataset 'paper'" in out.stdout and "5 measurements" in out.stdout
    assert "material=rubber drop_height=340 mm" in out.stdout and "0.0319 m" in out.stdout
    assert "sand_fraction_outer" in out.stdout and "0.3209" in out.stdout


def test_cli_rejects_a_bad_file_in_one_line(tmp_path):
    doc = edited(2, unit="mm")
    doc["measurements"][4]["value"] = 150.0
    path = write(tmp_path, doc)
    out = run_cli(path)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"{path}: {_ANGLE}: field 'unit'")
    assert f"{_INNER}: field 'value'" in lines[0]  # the other problem is on the same line


def test_cli_validates_truth_files(tmp_path):
    good = run_cli(write(tmp_path, TRUTH, "truth.yaml"))
    assert good.returncode == 0, good.stderr
    assert "extension cross_friction = 0.4" in good.stdout and "seed 3" in good.stdout
    bad = run_cli(write(tmp_path, {**TRUTH, "seed": -1}, "bad_truth.yaml"))
    assert bad.returncode == 2 and "field 'seed'" in bad.stderr


def test_the_measured_heaps_size_is_read_and_a_bad_one_refused(tmp_path):
    """``heap_particles`` (grains in a measured heap) is optional: absent for the paper (the
    diagnosis's size series then extrapolates to the large-heap limit), read when given, refused
    when it is no count; a truth file's ``particles`` likewise."""
    assert load_measured(PAPER, ROOT).heap_particles is None
    doc = yaml.safe_load(PAPER.read_text())
    path = tmp_path / "sized.yaml"
    path.write_text(yaml.safe_dump({**doc, "heap_particles": 24000}))
    assert load_measured(path, ROOT).heap_particles == 24000
    for bad in (2.5, "many", 0):
        path.write_text(yaml.safe_dump({**doc, "heap_particles": bad}))
        with pytest.raises(MeasuredDataError, match="heap_particles"):
            load_measured(path, ROOT)
    truth = tmp_path / "truth.yaml"
    truth.write_text(yaml.safe_dump({"dataset": "t", "extension": "none", "value": None, "seed": 1, "particles": 12000}))
    assert load_truth(truth, ROOT).particles == 12000
