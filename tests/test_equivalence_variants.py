"""The equivalence study's variants: what each changes in a heap's procedure and deck (no simulation)."""

import pytest

from post import config, equivalence_study, heap
from post.liggghts import render_deck

RESTITUTION = {"sand": 0.70, "rubber": 0.29}


@pytest.fixture(scope="module")
def tables(root):
    return config.load_tables(root, "smoke")


def _deck(tables, variant, tmp_path):
    case = next(c for c in tables["repose"]["cases"] if c["id"] == "mixture")
    ctx = heap.heap_context(case, equivalence_study.procedure(tables, variant), tables["repose"]["funnel"],
                            tables["materials"], RESTITUTION, 300, seed=0)
    return render_deck("heap.in.j2", ctx, tmp_path / f"{variant}.in").read_text()


def test_a_bins_variant_changes_the_reference_in_its_bins_only(tables, tmp_path):
    reference = equivalence_study.procedure(tables, "reference")
    bins = equivalence_study.procedure(tables, "neighbor_bins-cutoff")
    assert reference["neighbor_bins"] == "half_cutoff" and bins["neighbor_bins"] == "cutoff"
    assert {k: v for k, v in bins.items() if k != "neighbor_bins"} == \
        {k: v for k, v in reference.items() if k != "neighbor_bins"}
    ref_deck, bins_deck = _deck(tables, "reference", tmp_path), _deck(tables, "neighbor_bins-cutoff", tmp_path)
    differing = [(a, b) for a, b in zip(ref_deck.splitlines(), bins_deck.splitlines()) if a != b]
    assert len(differing) == 1 and "binsize" in differing[0][1] and "binsize" not in differing[0][0]


def test_a_powered_test_of_the_bins_is_named_from_the_table(tables):
    spec = {**tables["equivalence"], "powered": {"neighbor_bins": "cutoff", "cases": ["mixture"]}}
    assert equivalence_study.powered_variant({**tables, "equivalence": spec}) == "neighbor_bins-cutoff"


@pytest.mark.parametrize("variant", ["neighbor_bins-quarter", "rayleigh_fraction-x", "rayleigh_fraction-0", "nothing-1"])
def test_an_unknown_variant_is_refused(tables, variant):
    with pytest.raises(ValueError, match="unknown variant"):
        equivalence_study.procedure(tables, variant)
