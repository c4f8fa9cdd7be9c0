"""The parametric study end to end at the smoke scale on a 2-case table: real Snakemake, real
LIGGGHTS heaps. Checks the outputs' columns and intervals, that identical configurations run once,
that equal ingredients give a Cs consistent with 0, and that editing one case reruns only it.
"""

import json
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tests.conftest import copy_project, report_entries, report_gaps

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

# Two cases: equal ingredients, and A twice as dense; the grid's one point (ratio 1, friction 0.3)
# is the equal case again, so two configurations are simulated.
TWO_CASES = """\
ingredient: {density: 1300, damping_ratio: 0.2, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
             rolling_friction: 0.6, sliding_friction: 0.3}
table3:
  - {id: equal, A: {}, B: {}}
  - {id: dense, A: {density: 2600}, B: {}}
density_friction:
  density_ratios: [1]
  sliding_frictions: [0.3]
"""


REPORT_PAGES = [f"results/smoke/parametric/{name}.html" for name in ("table3", "claims", "stiffness_check")]


def snakemake(work, *args, timeout=1200):
    return subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", *args, "--config", "scale=smoke"],
                          cwd=work, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("parametric"))
    (work / "decks" / "parametric.yaml").write_text(TWO_CASES)
    proc = snakemake(work, "results/smoke/parametric/table3.csv", *REPORT_PAGES)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return work


def test_outputs_have_the_columns_and_intervals(smoke_run):
    out = smoke_run / "results" / "smoke" / "parametric"
    table3 = pd.read_csv(out / "table3.csv")
    assert list(table3.columns[:4]) == ["case", "Cs_mean", "Cs_ci95", "n_seeds"]
    assert list(table3["case"]) == ["equal", "dense"]
    assert (table3["n_seeds"] == 3).all()
    assert np.isfinite(table3["Cs_mean"]).all() and (table3["Cs_ci95"] > 0).all()
    grid = pd.read_csv(out / "density_friction.csv")
    assert list(grid.columns[:5]) == ["density_ratio", "sliding_friction", "Cs_mean", "Cs_ci95", "n_seeds"]
    assert len(grid) == 1 and grid["n_seeds"].iloc[0] == 3
    for figure in ("table3.png", "density_friction.png", "stiffness_check.png"):
        assert (out / figure).stat().st_size > 10_000
    assert (out / "claims.csv").exists()


def test_the_report_holds_every_parametric_figure_with_its_caption(smoke_run):
    # before the tests below edit the table
    targets = ["results/smoke/parametric/table3.csv", *REPORT_PAGES]
    figures, gaps = report_gaps(smoke_run, targets, ["parametric"])
    assert {"table3.png", "density_friction.png", "stiffness_check.png", "claims.html"} <= {f.rsplit("/", 1)[-1] for f in figures}
    assert gaps == []
    entries = report_entries(smoke_run, targets)
    caption = entries["results/smoke/parametric/table3.png"]["caption"]
    for _, row in pd.read_csv(smoke_run / "results" / "smoke" / "parametric" / "table3.csv").iterrows():
        assert f"{row['case']} (differs in {row['differs_in']}): {row['Cs_mean']:.3f} ± {row['Cs_ci95']:.3f}" in caption
    # the smoke scale runs no stiffness check: the caption and the table's page say so
    assert "the scale runs no stiffness check" in entries["results/smoke/parametric/stiffness_check.png"]["caption"]
    assert "no rows" in (smoke_run / "results" / "smoke" / "parametric" / "stiffness_check.html").read_text()


def test_identical_configurations_run_once(smoke_run):
    heaps = sorted((smoke_run / "results" / "smoke" / "parametric" / "heaps").glob("*/seed*.json"))
    assert len(heaps) == 2 * 3
    ids = {tuple(sorted(json.loads(p.read_text())["ids"])) for p in heaps}
    assert ids == {("equal", "rho1-fs0.3"), ("dense",)}
    for path in heaps:
        run = json.loads(path.read_text())
        assert run["n_inserted"] == run["n_requested"] and run["n_heap"] > 0.8 * run["n_inserted"]


def test_equal_ingredients_give_a_cs_consistent_with_zero(smoke_run):
    table3 = pd.read_csv(smoke_run / "results" / "smoke" / "parametric" / "table3.csv").set_index("case")
    equal = table3.loc["equal"]
    assert abs(equal["Cs_mean"]) <= equal["Cs_ci95"], equal.to_dict()


def dry_run_after_edit(work, table, old, new):
    """The dry run of the parametric study with ``old`` replaced by ``new`` in ``table`` (restored after)."""
    path = work / table
    original = path.read_text()
    assert old in original, f"test setup: {old!r} not in {table}"
    path.write_text(original.replace(old, new, 1))
    try:
        proc = snakemake(work, "-n", "results/smoke/parametric/table3.csv", timeout=120)
    finally:
        path.write_text(original)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def test_editing_one_case_reruns_only_that_case(smoke_run):
    proc = dry_run_after_edit(smoke_run, "decks/parametric.yaml", "{id: dense, A: {density: 2600}",
                              "{id: dense, A: {density: 3900}")
    blocks = re.split(r"^(?:local)?rule ", proc.stdout, flags=re.M)[1:]
    jobs = [(b.split(":", 1)[0], (re.search(r"wildcards: ([^\n]*)", b) or [None, ""])[1]) for b in blocks]
    heap_jobs = [w for rule, w in jobs if rule == "parametric_heap"]
    finished = {p.parent.name for p in (smoke_run / "results" / "smoke" / "parametric" / "heaps").glob("*/seed*.json")}
    assert len(heap_jobs) == 3, proc.stdout
    assert len({re.search(r"key=(\w+)", w).group(1) for w in heap_jobs} & finished) == 0
    assert [rule for rule, _ in jobs if rule != "parametric_heap"] == ["parametric_summary"]


def test_an_unrelated_table_change_reruns_nothing(smoke_run):
    proc = dry_run_after_edit(smoke_run, "decks/segregation.yaml", "render_size: 1000", "render_size: 800")
    assert "Nothing to be done" in proc.stdout + proc.stderr, proc.stdout[-3000:]


def test_type_1_is_ingredient_a(smoke_run):
    """Cs is that of type 1; with the types swapped the equal-ingredients check still passes, so
    the labels themselves are checked: type 1 carries A's density, type 2 B's, in every heap."""
    import pyvista as pv

    heaps = list((smoke_run / "results" / "smoke" / "parametric" / "heaps").glob("*/seed0.json"))
    assert heaps
    for path in heaps:
        run = json.loads(path.read_text())
        mesh = pv.read(smoke_run / run["workdir"] / "final.vtk")
        t, r, m = (np.asarray(mesh.point_data[k]) for k in ("type", "radius", "mass"))
        rho = m / (4 / 3 * np.pi * r**3)
        assert np.median(rho[t == 1]) == pytest.approx(run["A"]["density"], rel=1e-6)
        assert np.median(rho[t == 2]) == pytest.approx(run["B"]["density"], rel=1e-6)
