"""Finite heap size, planted and found, at the default scale, through real Snakemake runs.

The truth of ``tests/truths/sand-heap-12000.yaml`` is the baseline model itself with sand heaps of
12,000 particles, twice the default scale's 6000: a dataset whose only "missing physics" is a
larger heap. Its synthetic file states the heaps' size (``heap_particles``), as a laboratory
would state its heaps' grain count; the diagnosis, at 6000 particles, must find that its heap is
too small (the size series: 6000 x 3, 12,000 and 24,000, `post.finite_size`). The magnitude is
the measured power table's (``python -m post.size_series power``, docs/diagnosis-rule.md: named in
0.928 of 2000 emulated datasets, CP 95 % 0.916-0.939; at the diagnosis's own size 0.000). The
null, ``sand-heap-6000.yaml``, must name nothing; the planted file without its size (the
large-heap limit, beyond the series) must say that heap size is not separated.

Every heap (the truths' replicates, the baseline's and the series') is a banked run (`post.bank`,
verified by tests/test_bank.py): what runs live is Snakemake, the restitution drops and every step
of the synthesis and the diagnosis; no heap is simulated here (asserted).
"""

import json

import pytest
import yaml

from post import diagnosis
from post.diagnosis_study import FINITE_HEAP_SIZE
from tests.conftest import ROOT, copy_project, run_snakemake, simulated_heaps

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

TRUTHS = ROOT / "tests" / "truths"


def diagnose(work, measured, name):
    proc = run_snakemake(work, "diagnose", "--config", f"measured={measured}", "candidates=none")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads((work / "results" / "diagnosis" / name / "diagnosis.json").read_text())


@pytest.fixture(scope="module")
def heap_size(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("heap-size"))
    out = {}
    for name in ("sand-heap-12000", "sand-heap-6000"):
        proc = run_snakemake(work, "synthesize", "--config", f"truth={TRUTHS / name}.yaml")
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        measured = work / "results" / "synthetic" / f"{name}.yaml"
        out[name] = (diagnose(work, measured, name), yaml.safe_load(measured.read_text()))
    # the planted dataset as a laboratory file that does not say how many grains its heaps held
    data = dict(out["sand-heap-12000"][1], dataset="sand-heap-unstated")
    del data["heap_particles"]
    unstated = work / "measured" / "sand-heap-unstated.yaml"
    unstated.parent.mkdir()
    unstated.write_text(yaml.safe_dump(data, sort_keys=False))
    out["unstated"] = (diagnose(work, unstated, "sand-heap-unstated"), data)
    return work, out


def test_no_heap_is_simulated_every_one_is_banked(heap_size):
    work, out = heap_size
    simulated = simulated_heaps(work)
    assert simulated == [], f"heaps simulated instead of taken from the bank: {simulated}"
    # the second and third datasets ask for nothing the first did not (drops at the proposals included)
    assert out["sand-heap-6000"][0]["n_dem_runs"] == 0 and out["unstated"][0]["n_dem_runs"] == 0


def test_a_larger_heap_is_named_as_the_simulated_heap_too_small(heap_size):
    _, out = heap_size
    d, data = out["sand-heap-12000"]
    assert data["heap_particles"] == 12000
    assert d["baseline"]["p_value"] < d["thresholds"]["discrepancy_p"]
    assert d["named_cause"] == FINITE_HEAP_SIZE, d["reason"]
    assert d["reason"] == diagnosis.HEAP_TOO_SMALL
    ss = d["size_series"]
    assert ss["applied"] and ss["spans_beyond"] == 0.0 and ss["target_particles"] == 12000
    assert ss["p_value_corrected"] >= d["thresholds"]["discrepancy_p"]
    assert ss["sizes"] == [6000, 12000, 24000]
    # both angles rise with the heap; at least one significantly, towards its measurement
    assert all(r["shift"] > 0 for r in ss["measurements"])
    assert any(r["shift"] > 2 * r["shift_se"] and r["residual"] < 0 for r in ss["measurements"])
    assert [r["heaps"] for r in ss["measurements"]] == [[3, 1, 1]] * 2


def test_the_same_heap_size_finds_nothing(heap_size):
    _, out = heap_size
    d, data = out["sand-heap-6000"]
    assert data["heap_particles"] == 6000
    assert d["named_cause"] is None
    assert d["reason"] == diagnosis.NO_DISCREPANCY
    # heaps of the simulated size: the shift to them is zero by construction, so no series is run
    assert d["heap_size_as_simulated"] and d["size_series"] is None and d["size_check"] is None


def test_an_unstated_heap_size_is_not_separated_from_missing_physics(heap_size):
    _, out = heap_size
    d, _ = out["unstated"]
    planted, _ = out["sand-heap-12000"]
    assert d["baseline"]["p_value"] == pytest.approx(planted["baseline"]["p_value"])
    assert d["named_cause"] is None
    assert d["reason"] == diagnosis.SIZE_NOT_SEPARATED
    ss = d["size_series"]
    assert ss["target_particles"] is None and not ss["applied"] and ss["unseparated"]
    assert ss["spans_beyond"] > d["thresholds"]["max_extrapolation_spans"]
    assert "heap_particles" in ss["needed"]
    # nothing was moved: the measurements the diagnosis went on with are the file's
    assert d["measurements_fitted"]["what"] == "the measurements as given"


def test_the_papers_data_runs_no_simulation_and_gives_the_verdict_its_docs_state(heap_size):
    """The paper's data against every candidate (the default target's diagnosis): its baseline,
    the size series at 6000, 12,000 and 24,000 particles and all seven designs are banked, so it
    runs no simulation; and what docs/diagnosis.md ("The paper's data") and the README say of it
    is what it gives: nothing named, heap size not separated, every candidate rejected as a fit."""
    from post import extensions
    from post.config import load_tables

    work, _ = heap_size
    before = simulated_heaps(work)
    proc = run_snakemake(work, "diagnose", "--config", f"measured={work / 'decks' / 'measured' / 'paper.yaml'}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    d = json.loads((work / "results" / "diagnosis" / "paper" / "diagnosis.json").read_text())
    assert d["n_dem_runs"] == 0 and simulated_heaps(work) == before
    assert set(d["evidence"]) == set(extensions.load_extensions(load_tables(ROOT, "default"), ROOT))
    assert d["size_series"]["sizes"] == [6000, 12000, 24000] and not d["size_series"]["applied"]
    page = " ".join((ROOT / "docs" / "diagnosis.md").read_text().split())
    readme = " ".join((ROOT / "README.md").read_text().split())
    reason = d["reason"].split(":")[0]
    print(f"\npaper: named {d['named_cause']} ({d['reason']}); rejected "
          f"{sorted(n for n, ev in d['evidence'].items() if ev['rejected'])}")
    assert d["named_cause"] is None and reason in page and reason in readme
    assert all(ev["rejected"] for ev in d["evidence"].values()) and "Every candidate is rejected" in page
    assert not any(ev["testable"] for ev in d["evidence"].values()) and "none is testable" in page

    # what separates the two leading explanations: a proposed 25 % sand heap, whose designs the bank
    # holds for the two compared candidates (the others' are not run: a proposal costs a design)
    from post import diagnosis_study

    calib = work / "results" / "restitution" / "calibration"
    p = diagnosis_study.diagnose(work, "default", work / "decks" / "measured" / "paper.yaml",
                                 [str(calib / "sand-calibrated.csv"), str(calib / "rubber-calibrated.csv")],
                                 work / "results" / "diagnosis" / "runs", work / "proposed", figures=False,
                                 heap_proposals=[0.75])
    nm = p["next_measurement"]
    print(f"next: {nm['setting']} {nm['observable']} between {nm['between']}: {nm['separation_in_noise']:.2f}")
    assert p["n_dem_runs"] == 0 and p["named_cause"] is None
    assert nm["between"] == ["size_ratio", "pp_restitution"] and nm["setting"] == "heap rubber_fraction 0.75"
    assert f"{nm['separation_in_noise']:.2f} noise units apart" in page
