"""Planted effects on heaps, diagnosed end to end: real Snakemake runs of the smoke scale with real
LIGGGHTS funnel heaps (1500 particles, mixtures of 50 % and 75 % rubber, which have a slope at this
size; the pure sand heap has none).

A candidate acting on the segregation (size ratio) and one acting on the angle of repose (cohesion)
are each planted in a synthetic dataset of two compositions: the diagnosis must name it, recover its
parameter within the reported 95 % interval and gain at least 2 on the held-out composition. The
planted magnitudes are the smallest of the measured heap power table (README, "Measured-data
diagnosis", ``python -m post.diagnosis_study power ... --rubber-fractions 0.5 0.75``) at which every
one of its datasets met all three conditions. The table diagnosed each dataset against two
candidates; each test here against the planted one alone, which can only name it more often (the
runner-up margin is one condition fewer) with the same fit and the same held-out gain.

About 15 minutes of heaps per candidate on 2 cores: marked ``long`` and left out of the default run
and of CI (30 minutes in all). Run them with ``bash setup.sh tests -m long``.
"""

import json
import subprocess
import sys

import pytest
import yaml

from tests.conftest import copy_project

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts, pytest.mark.long]

#: Planted values (module docstring: from the measured heap power table).
PLANTED = {"size_ratio": 1.35, "cohesion": None}
#: Truth seeds the power table did not use (it used 0-4): these datasets are new draws.
SEEDS = {"size_ratio": 41, "cohesion": 43}
NULL_SEED = 42
HEAPS = {"observables": ["angle_lab", "sand_fraction_inner", "sand_fraction_outer"],
         "conditions": {"rubber_fraction": [0.5, 0.75]}}


def snakemake(work, *args, timeout=2400):
    return subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", *args], cwd=work,
                          capture_output=True, text=True, timeout=timeout)


def synthesize_and_diagnose(work, name, truth, candidates):
    path = work / "truths" / f"{name}.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(yaml.safe_dump({"dataset": name, **truth, **HEAPS}))
    proc = snakemake(work, "synthesize", "--config", "scale=smoke", f"truth={path}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    measured = work / "results" / "smoke" / "synthetic" / f"{name}.yaml"
    proc = snakemake(work, "diagnose", "--config", "scale=smoke", f"measured={measured}",
                     f"candidates={','.join(candidates)}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    out = work / "results" / "smoke" / "diagnosis" / name
    return json.loads((out / "diagnosis.json").read_text())


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return copy_project(tmp_path_factory.mktemp("diagnosis-heaps"))


@pytest.mark.parametrize("candidate", sorted(PLANTED))
def test_a_planted_heap_candidate_is_named_with_its_parameter_and_gain(work, candidate):
    value = PLANTED[candidate]
    d = synthesize_and_diagnose(work, f"planted-{candidate}", {"extension": candidate, "value": value,
                                                               "seed": SEEDS[candidate]}, [candidate])
    assert d["baseline"]["p_value"] < d["thresholds"]["discrepancy_p"]
    assert d["named_cause"] == candidate, d["reason"]
    low, high = d["parameter"]["ci95"]
    assert low <= value <= high
    assert d["gain"]["ratio"] >= 2.0
    # both compositions moved: each can be held out and predicted from the other
    assert len(d["evidence"][candidate]["moves"]) >= 2


def test_a_heap_dataset_with_nothing_planted_names_nothing(work):
    d = synthesize_and_diagnose(work, "null-heaps", {"extension": "none", "value": None, "seed": NULL_SEED},
                                sorted(PLANTED))
    assert d["named_cause"] is None
    assert d["reason"] == "no significant discrepancy"
