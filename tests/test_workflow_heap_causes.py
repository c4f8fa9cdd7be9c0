"""Heap causes planted and a null at the default scale, through real Snakemake runs.

The layout is the paper's (the drops of both beads, the sand heap, the 50/50 mixture's two sand
fractions) with the mixture's angle added: two heap conditions, so that a candidate acting on
heaps can be fitted to one and tested on the other. The null, ``tests/truths/heaps-null.yaml``, is
the baseline itself: nothing may be named. It is diagnosed against the candidates whose designs are
banked for this layout (``CANDIDATES``: cohesion and the particle-particle restitution).

Measured on this layout (docs/diagnosis-rule.md, "Heap causes on the paper's layout"): cohesion
moves the mixture's angle (+3.8 degrees over 0-1000 J/m3) and not the sand heap's (+1.2, about one
noise unit), so it is never named here (0 of 1000 emulated datasets at any magnitude up to the
range's top); the particle-particle restitution is named in at most 0.76 of emulated datasets at
any magnitude. No heap cause reaches 80 % on this layout, so no planted heap test is run on it:
its magnitude would have to be chosen by trial. The null is.

Every heap (the truth's replicates, the baseline's, the candidates' designs) is a banked run
(`post.bank`, verified by tests/test_bank.py); the truths' seeds (1,000,000 and up) are no design
run's. What runs live is Snakemake, the restitution drops and every step of the synthesis and the
diagnosis; no heap is simulated (asserted).
"""

import json

import pytest
import yaml

from tests.conftest import ROOT, copy_project, run_snakemake, simulated_heaps

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

TRUTHS = ROOT / "tests" / "truths"
DATASETS = ("heaps-null",)
CANDIDATES = "cohesion,pp_restitution"


@pytest.fixture(scope="module")
def heap_causes(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("heap-causes"))
    out = {}
    for name in DATASETS:
        proc = run_snakemake(work, "synthesize", "--config", f"truth={TRUTHS / name}.yaml")
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        measured = work / "results" / "synthetic" / f"{name}.yaml"
        proc = run_snakemake(work, "diagnose", "--config", f"measured={measured}", f"candidates={CANDIDATES}")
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


def test_the_null_names_nothing(heap_causes):
    _, out = heap_causes
    d, _, _ = out["heaps-null"]
    print(f"\nnull: baseline p {d['baseline']['p_value']:.3g}; named {d['named_cause']} ({d['reason']})")
    assert d["named_cause"] is None
    assert d["n_dem_runs"] == 0
