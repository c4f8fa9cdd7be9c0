"""The unlike-pair variants of the equivalence study: what they change in a heap's deck, and the
heaps the `pair_rules` target plans (a real dry run)."""

import re
import subprocess
import sys

import pytest

from post import config, equivalence_study, heap

RESTITUTION = {"sand": 0.70, "rubber": 0.29}


@pytest.fixture(scope="module")
def tables(root):
    return config.load_tables(root, "smoke")


def _pairs(tables, variant):
    t = equivalence_study.with_pair_rule(tables, equivalence_study.pair_rule_of(variant)) if \
        equivalence_study.pair_rule_of(variant) else tables
    case = next(c for c in t["repose"]["cases"] if c["id"] == "mixture")
    ctx = heap.heap_context(case, equivalence_study.procedure(t, variant), t["repose"]["funnel"], t["materials"],
                            RESTITUTION, 300, seed=0)
    return ctx, ctx["props"]["per_pair"]


def test_a_pair_rule_changes_only_the_sand_rubber_pair(tables):
    _, table_pairs = _pairs(tables, "reference")
    _, max_pairs = _pairs(tables, "pair_rules-max")
    n = 3  # sand, rubber, wall
    sand_rubber = [0 * n + 1, 1 * n + 0]
    assert [table_pairs["coefficientRestitution"][i] for i in sand_rubber] == [0.29, 0.29]  # the table's min
    assert [max_pairs["coefficientRestitution"][i] for i in sand_rubber] == [0.70, 0.70]
    assert [max_pairs["coefficientFriction"][i] for i in sand_rubber] == [0.6, 0.6]
    for key in table_pairs:
        for i in range(n * n):
            if i not in sand_rubber:  # like pairs and every wall pair stay as they are
                assert max_pairs[key][i] == table_pairs[key][i], (key, i)


def test_a_pair_rule_variant_runs_the_reference_procedure(tables):
    assert equivalence_study.procedure(tables, "pair_rules-mean") == equivalence_study.procedure(tables, "reference")
    assert equivalence_study.pair_rule_variants(tables) == [f"pair_rules-{r}" for r in
                                                           tables["equivalence"]["pair_rules"]["rules"]]
    with pytest.raises(ValueError, match="unknown pair rule"):
        _pairs(tables, "pair_rules-median")


def test_the_target_plans_the_paired_heaps(root, tmp_path):
    from tests.conftest import copy_project

    copy_project(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "pair_rules", "--config",
                           "scale=smoke", "--quiet", "rules"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    t = config.load_tables(root, "smoke")
    rules = len(t["equivalence"]["pair_rules"]["rules"])
    eq = t["scale"]["equivalence"]
    expected = (rules + 1) * eq["pair_rule_seeds"]   # each rule's heaps and the reference heaps they pair with
    counts = {line.split()[0]: int(line.split()[1]) for line in proc.stdout.splitlines()
              if len(line.split()) == 2 and line.split()[1].isdigit()}
    assert counts.get("equivalence_heap") == expected, proc.stdout
    assert counts.get("equivalence_pair_rules") == 1
    assert counts.get("equivalence_pair_rules_power") == 1


def test_more_pair_rule_seeds_than_reference_seeds_run_the_reference_heaps_they_pair_with(root, tmp_path):
    from tests.conftest import copy_project

    copy_project(tmp_path)
    scale = tmp_path / "decks" / "scales" / "smoke.yaml"
    text = scale.read_text()
    assert text.count("pair_rule_seeds: 2 ") == 1, "test setup: the smoke scale's pair_rule_seeds moved"
    scale.write_text(text.replace("pair_rule_seeds: 2 ", "pair_rule_seeds: 5 "))
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "pair_rules", "--config",
                           "scale=smoke"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    planned = set(re.findall(r"wildcards: variant=([^,]+), case=(\w+), seed=(\d+)", proc.stdout + proc.stderr))
    rules = config.load_tables(root, "smoke")["equivalence"]["pair_rules"]["rules"]
    assert planned == {(v, "mixture", str(s)) for v in ["reference", *(f"pair_rules-{r}" for r in rules)]
                       for s in range(5)}


def test_the_rules_combine_as_named():
    from post.materials import combine

    assert combine(0.7, 0.29, "harmonic_mean") == pytest.approx(2 * 0.7 * 0.29 / 0.99)
    assert combine(0.7, 0.29, "mean") == pytest.approx(0.495)
    assert combine(0.7, 0.29, "min") == 0.29 and combine(0.7, 0.29, "max") == 0.7
