"""Heap causes planted and nulls at the default scale, through real Snakemake runs.

Two layouts (docs/heap-causes.md). The paper's: the drops of both beads, the sand heap, the 50/50
mixture's two sand fractions, with the mixture's angle added, so that a candidate acting on heaps
can be fitted to one heap condition and tested on the other. On it no heap cause reaches 80 % power
over the emulator (cohesion is never named: it moves the mixture's angle only; the
particle-particle restitution at most 0.76), so only its null runs here
(``tests/truths/heaps-null.yaml``, against cohesion and the restitution).

The three-heap layout adds a 25 % sand mixture (rubber fraction 0.75: its angle and sand
fractions), a third heap condition. Its planted dataset's cause and magnitude are the ones its
power table supports (docs/heap-causes.md, "Three heap conditions"); its null is the baseline.
What is asserted of a planted dataset is what that table counts: the cause named, the planted
value inside the 95 % interval, a held-out gain of at least ``TEST_GAIN``.

Every heap (the truths' replicates, the baseline's, the candidates' designs) is a banked run
(`post.bank`, verified by tests/test_bank.py); the truths' seeds (1,000,000 and up) are no design
run's. What runs live is Snakemake, the restitution drops and every step of the synthesis and the
diagnosis; no heap is simulated (asserted).
"""

import json

import pytest
import yaml

from post.diagnosis_power import TEST_GAIN
from post.measured import load_truth
from tests.conftest import ROOT, copy_project, run_snakemake, simulated_heaps

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

TRUTHS = ROOT / "tests" / "truths"
# dataset (a truth file of tests/truths/) -> the candidates it is diagnosed against: those whose
# designs are banked for its layout
DATASETS = {
    "heaps-null": "cohesion,pp_restitution",
    "three-heaps-null": "pp_restitution",
    "three-heaps-pp-restitution": "pp_restitution",
}
PLANTED = [name for name in DATASETS if load_truth(TRUTHS / f"{name}.yaml", ROOT).extension is not None]


@pytest.fixture(scope="module")
def heap_causes(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("heap-causes"))
    out = {}
    for name, candidates in DATASETS.items():
        proc = run_snakemake(work, "synthesize", "--config", f"truth={TRUTHS / name}.yaml")
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        measured = work / "results" / "synthetic" / f"{name}.yaml"
        proc = run_snakemake(work, "diagnose", "--config", f"measured={measured}", f"candidates={candidates}")
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        out[name] = (json.loads((work / "results" / "diagnosis" / name / "diagnosis.json").read_text()),
                     yaml.safe_load(measured.read_text()), yaml.safe_load((TRUTHS / f"{name}.yaml").read_text()))
    return work, out


def test_no_heap_is_simulated_every_one_is_banked(heap_causes):
    work, out = heap_causes
    simulated = simulated_heaps(work)
    assert simulated == [], f"heaps simulated instead of taken from the bank: {simulated}"
    for name in DATASETS:
        d, data, _ = out[name]
        # the synthetic heaps are the simulated size: no size series is needed
        assert data["heap_particles"] == d["particles"] and d["heap_size_as_simulated"], name
        assert d["size_series"] is None and d["size_check"] is None


def test_cohesion_moves_the_mixtures_angle_only(heap_causes):
    _, out = heap_causes
    d, _, _ = out["heaps-null"]
    ev = d["evidence"]["cohesion"]
    moved = {(m["observable"], m["conditions"].get("rubber_fraction")) for m in d["baseline"]["measurements"]
             if m["index"] in ev["moves"]}
    assert ("angle_lab", 0.5) in moved and ("angle_lab", 0.0) not in moved
    # one moved condition: held out, it is predicted from conditions that do not inform it
    assert not ev["testable"] and ev["untestable"] == ["heap rubber_fraction 0.5"]


@pytest.mark.parametrize("name", [n for n in DATASETS if n not in PLANTED])
def test_the_null_names_nothing(heap_causes, name):
    _, out = heap_causes
    d, _, _ = out[name]
    print(f"\n{name}: baseline p {d['baseline']['p_value']:.3g}; named {d['named_cause']} ({d['reason']})")
    assert d["named_cause"] is None
    assert d["n_dem_runs"] == 0


@pytest.mark.parametrize("name", PLANTED)
def test_the_planted_cause_is_named_with_its_value_inside_and_its_gain(heap_causes, name):
    """The three conditions the power table counts (docs/heap-causes.md): the planted candidate
    named, its planted value inside the 95 % interval, a held-out gain of at least TEST_GAIN."""
    _, out = heap_causes
    d, _, truth = out[name]
    low, high = d["parameter"]["ci95"] if d["parameter"] else (None, None)
    print(f"\n{name}: planted {truth['extension']} = {truth['value']}; named {d['named_cause']} "
          f"({d['reason']}); interval [{low}, {high}]; gain {d['gain'] and d['gain']['ratio']}")
    assert d["baseline"]["p_value"] < d["thresholds"]["discrepancy_p"]
    assert d["named_cause"] == truth["extension"], d["reason"]
    assert low <= truth["value"] <= high
    assert d["gain"]["ratio"] >= TEST_GAIN
    assert d["n_dem_runs"] == 0
