"""The measured-data diagnosis end to end: real Snakemake runs of the smoke scale with real LIGGGHTS drops.

A synthetic dataset with a planted speed-dependent restitution (the candidate that acts on the drop
test) must be diagnosed as such, its exponent recovered within the reported interval, with a
held-out gain of at least 2; a dataset planted with nothing must name no cause. The planted
magnitude is the smallest of the measured power table (README, "Measured-data diagnosis", from
``python -m post.diagnosis_study power``) at which every one of its 10 datasets met all three
conditions (named, truth inside the interval, gain >= 2): 0.12 (at 0.08: 5 of 10).
Drops cost seconds, heaps at least half a minute each (README: a heap candidate's power table has
not run), so these datasets hold drop-test measurements only.
"""

import json
import shutil
import subprocess
import sys

import cv2
import pytest
import yaml

from post import diagnosis_study
from tests.conftest import copy_project, reran_restitution, report_results

pytestmark = [pytest.mark.workflow, pytest.mark.liggghts]

#: Planted exponent p of e ~ v**-p (module docstring: from the measured power table).
PLANTED_EXPONENT = 0.12
#: Truth seeds not used by the power table (0-9 planted, 0-19 null): these datasets are new draws.
PLANTED_SEED, NULL_SEED = 31, 32
DROPS = {"observables": ["rebound_height"], "conditions": {"drop_height": [340.0, 170.0, 85.0]}}


def snakemake(work, *args, timeout=1200):
    return subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", *args], cwd=work,
                          capture_output=True, text=True, timeout=timeout)


def synthesize_and_diagnose(work, name, truth):
    path = work / "truths" / f"{name}.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(yaml.safe_dump({"dataset": name, **truth, **DROPS}))
    proc = snakemake(work, "synthesize", "--config", "scale=smoke", f"truth={path}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert not reran_restitution(proc), "the shared restitution results were not reused"
    measured = work / "results" / "smoke" / "synthetic" / f"{name}.yaml"
    proc = snakemake(work, "diagnose", "--config", "scale=smoke", f"measured={measured}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    out = work / "results" / "smoke" / "diagnosis" / name
    return json.loads((out / "diagnosis.json").read_text()), out, measured


@pytest.fixture(scope="module")
def diagnosed(tmp_path_factory, smoke_restitution):
    work = copy_project(tmp_path_factory.mktemp("diagnosis"), restitution_from=smoke_restitution)
    planted = synthesize_and_diagnose(work, "dataset-a", {"extension": "speed_dependent_restitution",
                                                        "value": PLANTED_EXPONENT, "seed": PLANTED_SEED})
    null = synthesize_and_diagnose(work, "dataset-b", {"extension": "none", "value": None, "seed": NULL_SEED})
    return work, planted, null


def test_the_planted_cause_is_named_with_its_parameter_and_gain(diagnosed):
    _, (d, out, _), _ = diagnosed
    assert d["baseline"]["p_value"] < d["thresholds"]["discrepancy_p"]
    assert d["named_cause"] == "speed_dependent_restitution", d["reason"]
    low, high = d["parameter"]["ci95"]
    assert low <= PLANTED_EXPONENT <= high
    assert d["gain"]["ratio"] >= diagnosis_study.TEST_GAIN   # the power table counts against the same
    assert d["extended"]["chi2"] < d["baseline"]["chi2"]
    # the named candidate's own in-sample chi-square is the extended model's
    assert d["evidence"]["speed_dependent_restitution"]["chi2_fitted"] == pytest.approx(d["extended"]["chi2"])
    # a candidate that acts on no drop moves no measurement of a drop-test dataset; the planted one does
    assert d["evidence"]["polydispersity"]["moves"] == []
    assert d["evidence"]["speed_dependent_restitution"]["moves"]
    ev = d["evidence"]["speed_dependent_restitution"]
    assert len(ev["design_means"]) == len(d["baseline"]["measurements"])
    assert all(len(row) == len(ev["design_points"]) for row in ev["design_means"])
    # the design point at the baseline value is the baseline's own runs
    at_base = ev["design_points"].index(0.0)
    assert [row[at_base] for row in ev["design_means"]] == pytest.approx(
        [m["simulated"] for m in d["baseline"]["measurements"]])
    for key in ("dataset", "named_cause", "reason", "parameter", "baseline", "extended", "gain", "evidence",
                "next_measurement", "n_dem_runs"):
        assert key in d
    assert set(d["evidence"]) == {"size_ratio", "polydispersity", "rubber_density", "cross_friction", "cohesion",
                                  "pp_restitution", "speed_dependent_restitution"}
    for name in ("report.md", "residuals.png", "candidates.png", "surrogates.png", "heldout.png", "proposals.png"):
        assert (out / name).stat().st_size > 500
    assert "speed_dependent_restitution" in (out / "report.md").read_text()


@pytest.fixture(scope="module")
def report_html(diagnosed, tmp_path_factory):
    work, (d, _, measured), _ = diagnosed
    report = tmp_path_factory.mktemp("report") / "report.html"
    proc = snakemake(work, "--report", str(report), "diagnose", "--config", "scale=smoke", f"measured={measured}")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return work, report, d


def test_the_report_holds_the_diagnosis_figures_with_their_captions(report_html):
    work, report, d = report_html
    html = report.read_text(errors="replace")
    for figure in ("residuals.png", "candidates.png", "surrogates.png", "heldout.png", "proposals.png"):
        assert figure in html
    for caption in ("captions/diagnosis_residuals.rst", "captions/diagnosis_candidates.rst",
                    "captions/diagnosis_surrogates.rst", "captions/diagnosis_heldout.rst",
                    "captions/diagnosis_proposals.rst"):
        first_words = " ".join((work / "rules" / caption).read_text().split()[:2])
        assert first_words in html, caption
    # this run's headline: the named cause and the held-out gain, read here from the dataset's
    # diagnosis.json; and the captions are valid reStructuredText (no docutils error in the page)
    captions = " ".join(str(entry.get("caption")) for entry in report_results(report).values()).replace("\n", " ")
    assert f"named cause <strong>{d['named_cause']}</strong>" in captions
    assert f"gain {d['gain']['ratio']:.2f}" in captions
    assert "System Message" not in captions
    # the landing page says what the workflow is and how to read the report (rules/captions/workflow.rst)
    assert "How to read it" in html


def test_the_report_renders_in_a_headless_browser(report_html, tmp_path):
    _, report, _ = report_html
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.skip("chromium not installed (bash setup.sh install adds it)")
    # rendered, the report draws on a white page its search box (dark), its navigation links
    # (Workflow, Statistics, About, Results: dark text, on a bar whose shade fades from dark to
    # white, so the bar itself is not judged) and its workflow graph, whose rule names and nodes are
    # the only dark pixels right of the bar (551 and 777 measured; the links 859 and 19,736 with the
    # bar white and dark). Headless Chromium sometimes shoots before the page's scripts have drawn:
    # up to three screenshots with longer virtual-time budgets, the last one judged.
    gray = None
    for attempt, budget in enumerate((10000, 30000, 60000)):
        shot = tmp_path / f"report{attempt}.png"
        subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
                        f"--virtual-time-budget={budget}", f"--screenshot={shot}", report.as_uri()],
                       capture_output=True, timeout=180)
        image = cv2.imread(str(shot))
        if image is None:
            continue
        gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        page, search = gray[100:800, 400:].mean(), gray[35:65, 10:250].mean()
        links, graph = int((gray[85:165, :250] < 128).sum()), int((gray[100:800, 280:] < 128).sum())
        if page > 200 and search < 128 and links > 300 and graph > 100:
            break
    assert gray is not None and gray.shape == (1000, 1400)
    assert page > 200 and search < 128, (page, search)
    assert links > 300, links
    assert graph > 100, graph


def test_nothing_planted_names_nothing(diagnosed):
    _, _, (d, _, _) = diagnosed
    assert d["named_cause"] is None
    assert d["reason"] == "no significant discrepancy"
    assert d["parameter"] is None


def test_the_second_dataset_runs_no_new_design_simulations(diagnosed):
    _, _, (null, _, _) = diagnosed
    # The first runs what neither the run cache nor the bank holds: a drop has no particle count,
    # so the default scale's banked drop designs serve the smoke diagnosis, and since the rubber
    # density's drops were banked that is every run (0). The second never runs anything.
    assert null["n_dem_runs"] == 0


def test_the_truth_reaches_the_diagnosis_only_through_the_measurements(diagnosed):
    _, (_, _, measured), _ = diagnosed
    text = measured.read_text()
    assert "speed_dependent" not in text and f"{PLANTED_EXPONENT:g}" not in text.split("measurements:")[0]
    data = yaml.safe_load(text)
    assert set(data) == {"dataset", "source", "measurements"}
    assert len(data["measurements"]) == 6     # 2 materials x 3 drop heights


def test_the_measured_file_alone_gives_the_same_diagnosis(diagnosed, tmp_path):
    # a fresh copy that holds no truth file and no synthetic output, only the measured file under
    # another name and the simulation cache (keyed by deck content, so it holds no truth either):
    # whatever the diagnosis knows of the truth must have come through the measurements
    work, (planted, _, measured), _ = diagnosed
    fresh = copy_project(tmp_path / "fresh")
    shutil.copytree(work / "results" / "smoke" / "restitution", fresh / "results" / "smoke" / "restitution")
    shutil.copytree(work / "results" / "smoke" / "diagnosis" / "runs", fresh / "results" / "smoke" / "diagnosis" / "runs")
    alone = tmp_path / "elsewhere" / "lab-data.yaml"
    alone.parent.mkdir()
    alone.write_text(measured.read_text())
    proc = snakemake(fresh, "diagnose", "--config", "scale=smoke", f"measured={alone}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    again = json.loads((fresh / "results" / "smoke" / "diagnosis" / planted["dataset"] / "diagnosis.json").read_text())
    assert not (fresh / "truths").exists() and not (fresh / "results" / "smoke" / "synthetic").exists()
    assert again["n_dem_runs"] == 0          # every simulation came from the copied cache
    for key in ("named_cause", "reason", "parameter", "gain", "evidence"):
        assert again[key] == planted[key], key


def test_a_pair_with_a_candidate_that_moves_nothing_recovers_the_other(diagnosed):
    """Two candidates together on the planted drop dataset: the speed-dependent restitution and the
    particle-particle restitution, which acts on no drop. The pair recovers the planted exponent,
    leaves the second parameter unconstrained, gains nothing in evidence over the first alone,
    and the DEM at the fitted pair (new drops at the fitted exponent) agrees with the additive
    prediction."""
    work, (d, _, measured), _ = diagnosed
    out = work / "results" / "smoke" / "pair"
    calib = work / "results" / "smoke" / "restitution" / "calibration"
    proc = subprocess.run([sys.executable, "-m", "post.diagnosis_pair", "--scale", "smoke", "--measured", str(measured),
                           "--restitution", str(calib / "sand-calibrated.csv"), str(calib / "rubber-calibrated.csv"),
                           "--runs", str(work / "results" / "smoke" / "diagnosis" / "runs"), "--candidates",
                           "speed_dependent_restitution", "pp_restitution", "--out", str(out), "--check",
                           "--workers", "2"], cwd=work, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    pair = json.loads((out / "pair.json").read_text())
    low, high = pair["ci95"]["speed_dependent_restitution"]
    assert low <= PLANTED_EXPONENT <= high
    ext = yaml.safe_load((work / "decks" / "extensions.yaml").read_text())["candidates"]
    assert pair["ci95"]["pp_restitution"] == pytest.approx(ext["pp_restitution"]["range"])   # unconstrained
    # no decisive evidence from the idle parameter: the normalised likelihood charges the idle effect's
    # variance, so the pair is the other candidate alone to within the grids' rounding
    # (tests/test_diagnosis_statistics.py)
    assert abs(pair["log10_bayes_over_each"]["speed_dependent_restitution"]) < 0.5
    assert pair["chi2"] <= d["evidence"]["speed_dependent_restitution"]["chi2_fitted"] + 0.5
    assert pair["additivity_checked"]
    assert pair["n_dem_runs"] > 0                        # the drops at the fitted exponent are new
    assert pair["check"]["p_value"] > 0.01, pair["check"]
    assert (out / "pair.png").stat().st_size > 500 and "together" in (out / "pair.md").read_text()


BAD_MEASURED = {
    "unit": ({"unit": "deg"}, ["measurement 0", "field 'unit'"]),
    "uncertainty": ({"uncertainty": 0.0}, ["measurement 0", "field 'uncertainty'"]),
    "quoted number": ({"value": "170.0"}, ["measurement 0", "field 'value'", "quoted"]),
}


@pytest.mark.parametrize("case", sorted(BAD_MEASURED))
def test_a_bad_measured_file_stops_the_workflow_before_any_run(tmp_path, case):
    work = copy_project(tmp_path)
    change, words = BAD_MEASURED[case]
    item = {"study": "restitution", "observable": "rebound_height",
            "conditions": {"material": "sand", "drop_height": 340.0}, "value": 170.0, "uncertainty": 1.0,
            "unit": "mm", **change}
    path = work / "bad.yaml"
    path.write_text(yaml.safe_dump({"dataset": "bad", "source": "test", "measurements": [item]}))
    proc = snakemake(work, "diagnose", "--config", "scale=smoke", f"measured={path}", timeout=300)
    assert proc.returncode != 0
    for word in [str(path)] + words:
        assert word in proc.stderr + proc.stdout, word
    assert not (work / "results").exists()


def test_a_bad_truth_file_stops_the_workflow_before_any_run(tmp_path):
    work = copy_project(tmp_path)
    path = work / "truth.yaml"
    path.write_text(yaml.safe_dump({"dataset": "t", "extension": "moisture", "value": 1.0, "seed": 0}))
    proc = snakemake(work, "synthesize", "--config", "scale=smoke", f"truth={path}", timeout=300)
    assert proc.returncode != 0
    assert str(path) in proc.stderr and "field 'extension'" in proc.stderr
    assert not (work / "results").exists()


#: A funnel outlet of 3.5 mm, under two diameters of the largest grain (2 mm): every heap jams
#: (measured: 148 of 150 particles left in it). A real failure of the deck, not a mock.
JAMMING_OUTLET = 0.0035


def test_a_proposed_heap_that_jams_is_dropped_from_the_ranking_not_the_diagnosis(diagnosed, tmp_path):
    """The planted drop dataset again, with the pure rubber heap proposed through a funnel that
    jams: the diagnosis still names the planted cause, the jammed proposal is left out of the
    ranking (the candidate against the baseline) with its reason, and the failures are recorded (not as
    results), so a cached-only call reuses them and a strict run of the same deck still raises."""
    work, (planted, _, measured), _ = diagnosed
    fresh = copy_project(tmp_path / "fresh")
    shutil.copytree(work / "results" / "smoke" / "restitution", fresh / "results" / "smoke" / "restitution")
    runs = fresh / "results" / "smoke" / "diagnosis" / "runs"
    shutil.copytree(work / "results" / "smoke" / "diagnosis" / "runs", runs)
    edits = {"decks/scales/smoke.yaml": lambda t: t["diagnosis"].update(heap_proposals=True, particles=150),
             "decks/diagnosis.yaml": lambda t: t["proposals"].update(rubber_fraction=[1.0]),
             "decks/repose.yaml": lambda t: t["funnel"].update(outlet_diameter=JAMMING_OUTLET)}
    for name, edit in edits.items():
        table = yaml.safe_load((fresh / name).read_text())
        edit(table)
        (fresh / name).write_text(yaml.safe_dump(table, sort_keys=False))
    calib = fresh / "results" / "smoke" / "restitution" / "calibration"
    csvs = [str(calib / "sand-calibrated.csv"), str(calib / "rubber-calibrated.csv")]
    # one candidate (15 jammed heaps, not 27 with a second): ranked against the baseline
    pair = ["speed_dependent_restitution", "baseline"]
    d = diagnosis_study.diagnose(fresh, "smoke", measured, csvs, runs, tmp_path / "out", workers=2,
                                 figures=False, candidates=pair[:1])
    assert d["named_cause"] == planted["named_cause"] == "speed_dependent_restitution"
    assert d["parameter"] == planted["parameter"]          # the drops' runs are the planted diagnosis's
    nm = d["next_measurement"]
    assert nm["between"] == pair and nm["setting"].startswith("drop")
    assert all(r["setting"].startswith("drop") for r in nm["ranking"])
    assert {f["candidate"] for f in nm["dropped"]} == set(pair[:1]) and nm["dropped"] == d["proposals_failed"]
    for f in nm["dropped"]:
        assert f["setting"] == "heap rubber_fraction 1" and f["runs_failed"] == f["runs"] > 0
        assert "left in the funnel" in f["reason"]
    assert "Proposal dropped for speed_dependent_restitution" in (tmp_path / "out" / "report.md").read_text()
    failed = list((runs / "heaps").glob(f"*/{diagnosis_study.FAILED}"))
    assert failed and not any((f.parent / "observables.json").exists() for f in failed)
    again = diagnosis_study.diagnose(fresh, "smoke", measured, csvs, runs, tmp_path / "again", figures=False,
                                     candidates=pair[:1], cached_only=True)
    assert again["n_dem_runs"] == 0 and again["next_measurement"] == nm
    # the record never stands for a run where one is needed: a strict run of the deck runs and raises
    tables = diagnosis_study.config.load_tables(fresh, "smoke")
    e = diagnosis_study.restitution_of(csvs, tables["repose"]["heap"]["restitution_mapping"])
    job = diagnosis_study.prepare(tables, e, diagnosis_study.Setting("heap", rubber_fraction=1.0), 0, runs)
    assert diagnosis_study.is_cached(job, failures_count=True) and not diagnosis_study.is_cached(job)
    with pytest.raises(diagnosis_study.heap.HeapFailure, match="left in the funnel"):
        diagnosis_study.execute(job)
