"""Bad case tables stop the workflow before any job runs, naming the file, the case and the field.

Each case edits one table of a copy of the project and runs the real ``snakemake -n``.
"""

import subprocess
import sys

import pytest

from post import config, tables
from tests.conftest import copy_project

pytestmark = pytest.mark.workflow

# (table, text to replace, replacement, words the message must contain)
BAD_TABLES = {
    "unknown key": ("decks/restitution.yaml", "{id: sand, material: sand,", "{id: sand, materail: sand,",
                    ["decks/restitution.yaml", "case 'sand'", "materail", "unknown field"]),
    "quoted number": ("decks/restitution.yaml", "density: 1300, youngs_modulus: 1.0e7", 'density: 1300, youngs_modulus: "1e7"',
                      ["decks/restitution.yaml", "case 'hooke-rho1300-E1e7'", "youngs_modulus", "string"]),
    "negative height": ("decks/restitution.yaml", "drop_height: 0.340", "drop_height: -0.340",
                        ["decks/restitution.yaml", "drop_test.drop_height", "-0.34"]),
    "restitution out of range": ("decks/materials.yaml", "pairs: []", "pairs:\n  - {between: [sand, rubber], restitution: 1.5}",
                                 ["decks/materials.yaml", "case 'sand-rubber'", "restitution", "1.5"]),
    "drop height differs from the measurement": ("decks/restitution.yaml", "drop_height: 0.340", "drop_height: 0.300",
                                                 ["decks/restitution.yaml", "drop_test.drop_height", "measured"]),
    "heap mapping not calibrated": ("decks/restitution.yaml", "mappings: [paper, calibrated]", "mappings: [paper]",
                                    ["decks/repose.yaml", "heap.restitution_mapping", "calibrated"]),
    "unknown material": ("decks/restitution.yaml", "{id: rubber, material: rubber,", "{id: rubber, material: rubbr,",
                         ["decks/restitution.yaml", "case 'rubber'", "material", "rubbr"]),
    "missing field": ("decks/restitution.yaml", "contact_model: hertz, density: 1300, shear_modulus: 3.0e7,",
                      "contact_model: hertz, shear_modulus: 3.0e7,",
                      ["decks/restitution.yaml", "case 'hertz-rho1300-G3e7'", "density", "missing"]),
    "unknown mapping": ("decks/restitution.yaml", "{id: sand, material: sand, measured: silica}",
                        "{id: sand, material: sand, measured: silica, mapping: calibrate}",
                        ["decks/restitution.yaml", "case 'sand'", "mapping", "calibrate"]),
    "duplicated id": ("decks/restitution.yaml", "{id: rubber, material: rubber,", "{id: sand, material: rubber,",
                      ["decks/restitution.yaml", "'sand'", "id", "duplicated"]),
    "yaml syntax": ("decks/restitution.yaml", "{id: sand, material: sand, measured: silica}",
                    "{id: sand, material: sand, measured: silica",
                    ["decks/restitution.yaml", "YAML syntax error", "line"]),
    "funnel outlet wider than its top": ("decks/repose.yaml", "- {top_diameter: 0.030, height: 0.020}",
                                         "- {top_diameter: 0.010, height: 0.020}",
                                         ["decks/repose.yaml", "funnel", "cones[0].top_diameter"]),
    "funnel below the base": ("decks/repose.yaml", "outlet_height: 0.060", "outlet_height: -0.010",
                              ["decks/repose.yaml", "funnel.outlet_height"]),
    "negative particle size": ("decks/repose.yaml", "particle_diameters: [1.54e-3,", "particle_diameters: [-1.54e-3,",
                               ["decks/repose.yaml", "heap.particle_diameters.0"]),
    "unknown material in a composition": ("decks/repose.yaml", "{id: rubber, composition: {rubber: 1.0}",
                                          "{id: rubber, composition: {rubbber: 1.0}",
                                          ["decks/repose.yaml", "case 'rubber'", "composition.rubbber"]),
    "unknown material in a pair": ("decks/materials.yaml", "pairs: []", "pairs:\n  - {between: [sand, rubbr], sliding_friction: 0.4}",
                                   ["decks/materials.yaml", "case 'sand-rubbr'", "between.1", "rubbr"]),
    "unknown stiffness check case": ("decks/parametric.yaml", "  case: case1\n", "  case: case9\n",
                                     ["decks/parametric.yaml", "stiffness_check.case", "case9"]),
    "ingredient typo": ("decks/parametric.yaml", "{id: case2, A: {}, B: {damping_ratio: 0.4}}",
                        "{id: case2, A: {}, B: {damping_ration: 0.4}}",
                        ["decks/parametric.yaml", "case 'case2'", "damping_ration"]),
    "unknown equivalence case": ("decks/equivalence.yaml", "cases: [sand, mixture]", "cases: [sand, mixtures]",
                                 ["decks/equivalence.yaml", "case 'mixtures'", "cases.1"]),
    "negative equivalence margin": ("decks/equivalence.yaml", "angle_slicing_deg: 1.0", "angle_slicing_deg: -1.0",
                                    ["decks/equivalence.yaml", "margins.angle_slicing_deg", "-1.0"]),
    "sweep seeds above the paired seeds": ("decks/scales/default.yaml", "sweep_seeds: 3", "sweep_seeds: 9",
                                           ["decks/scales/default.yaml", "equivalence.sweep_seeds", "9"]),
    "design heap seeds above the baseline's": ("decks/scales/default.yaml", "design_heap_seeds: 2", "design_heap_seeds: 5",
                                               ["decks/scales/default.yaml", "diagnosis.design_heap_seeds", "5"]),
    "unknown heap amount rule": ("decks/scales/default.yaml", "heap_amount: solid_volume", "heap_amount: solid_volumes",
                                 ["decks/scales/default.yaml", "diagnosis.heap_amount", "solid_volumes"]),
    "unknown heap neighbour bins": ("decks/repose.yaml", "neighbor_bins: cutoff", "neighbor_bins: cuttoff",
                                    ["decks/repose.yaml", "heap.neighbor_bins", "cuttoff"]),
    "measured angle without its operator": ("decks/measured/repose.yaml", "uncertainty: 1.0, operator: lab, ",
                                            "uncertainty: 1.0, ",
                                            ["decks/measured/repose.yaml", "sand", "operator", "required"]),
    "unknown angle operator": ("decks/measured/repose.yaml", "operator: lab", "operator: ruler",
                               ["decks/measured/repose.yaml", "sand", "operator", "ruler"]),
    "parametric stiffness scale above 1": ("decks/scales/default.yaml", "stiffness_scale: 1.0e-3", "stiffness_scale: 2.0",
                                           ["decks/scales/default.yaml", "parametric.stiffness_scale"]),
}


@pytest.fixture()
def project_copy(tmp_path):
    return copy_project(tmp_path)


def test_the_shipped_tables_are_valid(root):
    for scale in ("smoke", "default", "paper"):
        config.load_tables(root, scale)


@pytest.mark.parametrize("name", sorted(BAD_TABLES))
def test_bad_table_stops_a_dry_run(project_copy, name):
    table, old, new, words = BAD_TABLES[name]
    path = project_copy / table
    text = path.read_text()
    assert old in text, f"test setup: {old!r} not in {table}"
    path.write_text(text.replace(old, new, 1))
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1"], cwd=project_copy,
                          capture_output=True, text=True, timeout=120)
    message = proc.stdout + proc.stderr
    assert proc.returncode != 0, message
    for word in words:
        assert word in message, f"{word!r} missing from:\n{message}"
    assert "Traceback" not in message
    assert not (project_copy / "results").exists()


def test_yaml_exponents_without_dot_are_numbers(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text("a: 1e7\nb: 5.0e6\nc: 1e-5\nd: '1e7'\ne: 12\n")
    data = tables.load_yaml(path)
    assert data == {"a": 1e7, "b": 5e6, "c": 1e-5, "d": "1e7", "e": 12}
    assert isinstance(data["a"], float)


def test_duplicated_yaml_key_is_an_error(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text("a: 1\na: 2\n")
    with pytest.raises(tables.TableError, match="duplicated key 'a'"):
        tables.load_yaml(path)


@pytest.mark.parametrize("scale, diagnosed", [("default", True), ("smoke", False)])
def test_the_default_target_diagnoses_the_papers_data_where_the_scale_says(project_copy, scale, diagnosed):
    # the scale's diagnosis.in_default_target decides; a smoke sand heap has no slope to diagnose
    flag = config.load_tables(project_copy, scale)["scale"]["diagnosis"]["in_default_target"]
    assert flag is diagnosed
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "--config", f"scale={scale}"],
                          cwd=project_copy, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = "results" if scale == "default" else f"results/{scale}"
    assert (f"{out}/diagnosis/paper/diagnosis.json" in proc.stdout) is diagnosed
    # a named dataset is diagnosed by `diagnose`, never silently by the default target
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "--config", f"scale={scale}",
                           "measured=decks/measured/paper.yaml"], cwd=project_copy, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "diagnosis/paper/diagnosis.json" not in proc.stdout


@pytest.mark.parametrize("key", ["scael=smoke", "mesured=decks/measured/paper.yaml"])
def test_an_unknown_config_key_stops_the_dry_run_naming_the_allowed_keys(tmp_path, key):
    """A mistyped --config key would be ignored and plan the default multi-hour run: refused when
    the Snakefile is parsed, with the key and the allowed keys named, nothing planned or written."""
    copy_project(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "--config", key],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert f"unknown key(s) {key.split('=')[0]}" in out
    assert all(k in out for k in ("scale", "measured", "truth", "candidates"))
    assert "Job stats" not in out and not (tmp_path / "results").exists()
