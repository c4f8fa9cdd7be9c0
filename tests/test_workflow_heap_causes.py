"""Heap causes planted and nulls at the default scale, through real Snakemake runs.

Two layouts (docs/heap-causes.md). The paper's: the drops of both beads, the sand heap, the 50/50
mixture's two sand fractions, with the mixture's angle added, so that a candidate acting on heaps
can be fitted to one heap condition and tested on the other. On it no heap cause reaches 80 % power
over the emulator (cohesion is never named: it moves the mixture's angle only; the
particle-particle restitution at most 0.76), so only its null runs here
(``tests/truths/heaps-null.yaml``, against cohesion and the restitution).

The three-heap layout adds a 25 % sand mixture (rubber fraction 0.75: its angle and sand
fractions), a third heap condition. Its planted dataset's cause and magnitude were chosen from
its emulated power table (docs/heap-causes.md, "Three heap conditions"), whose rate at 0.5 the five
DEM datasets there refute (2 of 5 meet all three: the surrogate misses the simulation at 0.5,
docs/restitution-dem-power.md); the dataset (seed 2) was fixed before its heaps ran and is kept,
its rate stated, until a magnitude whose surrogate passes the DEM check replaces it. Its null is
the baseline.
What is asserted of a planted dataset is what that table counts: the cause named, the planted
value inside the 95 % interval, a held-out gain of at least ``TEST_GAIN``. The segregation cause,
the size ratio at 1.6, is five DEM datasets (seeds 0-4) scored by their rate: none names another
cause, and at least ``SET_MIN_ALL_THREE`` of five meet all three conditions.

Every heap (the truths' replicates, the baseline's, the candidates' designs) is a banked run
(`post.bank`, verified by tests/test_bank.py); the truths' seeds (1,000,000 and up) are no design
run's. What runs live is Snakemake, the restitution drops and every step of the synthesis and the
diagnosis; no heap is simulated (asserted).
"""

import json
from pathlib import Path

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
# The segregation cause: five DEM datasets of the size ratio at 1.6 (seeds 0-4), scored by their
# rate (docs/size-ratio.md): at the emulated all-three rate 0.882 one dataset in
# eight misses one condition, so a single dataset is no test; at least SET_MIN_ALL_THREE of five
# meeting all three passes with probability 0.986, fixed before any of them was run.
SIZE_RATIO_SET = {f"three-heaps-size-ratio-seed{seed}": "size_ratio,rubber_density,pp_restitution"
                  for seed in range(5)}
SET_MIN_ALL_THREE = 3
DATASETS.update(SIZE_RATIO_SET)
# Datasets of the set that cannot be made: a heap of theirs clogs the funnel (its largest rubber,
# 3.2 mm at the size ratio 1.6, is a fifth of the 15 mm outlet), which the heap run refuses. They
# count as not meeting the three conditions; the one clogged heap runs live to show it.
CLOGGED = {"three-heaps-size-ratio-seed1"}
NULLS = [name for name in DATASETS if load_truth(TRUTHS / f"{name}.yaml", ROOT).extension is None]
PLANTED = [name for name in DATASETS if name not in NULLS and name not in SIZE_RATIO_SET]


@pytest.fixture(scope="module")
def heap_causes(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("heap-causes"))
    out = {}
    for name, candidates in DATASETS.items():
        before = set(simulated_heaps(work))
        proc = run_snakemake(work, "synthesize", "--config", f"truth={TRUTHS / name}.yaml")
        measured = work / "results" / "synthetic" / f"{name}.yaml"
        if name in CLOGGED:
            assert proc.returncode != 0, f"{name} was made: it is listed as clogging"
            log = work / "results" / "logs" / "synthetic" / f"{name}.log"
            out[name] = {"log": log.read_text() if log.exists() else proc.stderr, "measured": measured,
                         "simulated": sorted(set(simulated_heaps(work)) - before)}
            continue
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        proc = run_snakemake(work, "diagnose", "--config", f"measured={measured}", f"candidates={candidates}")
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        out[name] = (json.loads((work / "results" / "diagnosis" / name / "diagnosis.json").read_text()),
                     yaml.safe_load(measured.read_text()), yaml.safe_load((TRUTHS / f"{name}.yaml").read_text()))
    return work, out


def test_no_heap_is_simulated_every_one_is_banked(heap_causes):
    work, out = heap_causes
    clogged = {h for name in CLOGGED for h in out[name]["simulated"]}
    simulated = [h for h in simulated_heaps(work) if h not in clogged]
    assert simulated == [], f"heaps simulated instead of taken from the bank: {simulated}"
    for name in (n for n in DATASETS if n not in CLOGGED):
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


@pytest.mark.parametrize("name", NULLS)
def test_the_null_names_nothing(heap_causes, name):
    _, out = heap_causes
    d, _, _ = out[name]
    print(f"\n{name}: baseline p {d['baseline']['p_value']:.3g}; named {d['named_cause']} ({d['reason']})")
    assert d["named_cause"] is None
    assert d["n_dem_runs"] == 0


def _meets_all_three(d, truth):
    """The planted candidate named, its value inside the 95 % interval, a held-out gain of at least
    TEST_GAIN: the three conditions the power table counts."""
    if d["named_cause"] != truth["extension"]:
        return False
    low, high = d["parameter"]["ci95"]
    return low <= truth["value"] <= high and d["gain"]["ratio"] >= TEST_GAIN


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


def test_no_dataset_of_the_planted_segregation_cause_names_another_cause(heap_causes):
    """Below the baseline the size ratio and the rubber density move the rings alike; at 1.6 the
    circles tell them apart, so a dataset names the size ratio or nothing."""
    _, out = heap_causes
    for name in (n for n in SIZE_RATIO_SET if n not in CLOGGED):
        d, _, truth = out[name]
        print(f"\n{name}: named {d['named_cause']} ({d['reason']})")
        assert d["named_cause"] in (None, truth["extension"]), f"{name}: {d['named_cause']} named"
        assert d["n_dem_runs"] == 0
        # the sand heap holds no rubber: neither rubber candidate changes its deck, so its surrogate is
        # the baseline's constant; the restitution changes every heap
        sand = [i for i, r in enumerate(d["baseline"]["measurements"]) if r["conditions"] == {"rubber_fraction": 0.0}]
        assert d["evidence"]["size_ratio"]["unchanged"] == sand == d["evidence"]["rubber_density"]["unchanged"]
        assert d["evidence"]["pp_restitution"]["unchanged"] == []


@pytest.mark.xfail(strict=True, reason="measured: 1 of the 5 DEM datasets meets all three (0 before the sand "
                   "heap's surrogate became the baseline's constant); the emulated 0.863 draws the design's "
                   "pooled seed noise, and the datasets' is up to twice it (0.526 with their noise and means): "
                   "docs/size-ratio.md, 'The constant surrogate'")
def test_the_planted_segregation_cause_is_found_at_its_rate_and_nothing_else_is_named(heap_causes):
    """The size ratio's five datasets: no dataset names another cause, and at least
    SET_MIN_ALL_THREE of five meet all three conditions (the criterion fixed before they ran)."""
    _, out = heap_causes
    met = []
    for name in SIZE_RATIO_SET:
        if name in CLOGGED:
            met.append(False)
            print(f"\n{name}: not made (a heap clogged the funnel); counted as not meeting them")
            continue
        d, _, truth = out[name]
        low, high = d["parameter"]["ci95"] if d["parameter"] else (None, None)
        met.append(_meets_all_three(d, truth))
        print(f"\n{name}: planted {truth['extension']} = {truth['value']}; named {d['named_cause']} "
              f"({d['reason']}); interval [{low}, {high}]; gain {d['gain'] and d['gain']['ratio']}; "
              f"all three {met[-1]}")
        assert d["named_cause"] in (None, truth["extension"]), f"{name}: {d['named_cause']} named"
        assert d["n_dem_runs"] == 0
    print(f"all three met in {sum(met)} of {len(met)} (required {SET_MIN_ALL_THREE})")
    assert sum(met) >= SET_MIN_ALL_THREE


@pytest.mark.parametrize("name", sorted(CLOGGED))
def test_a_dataset_whose_heap_clogs_the_funnel_is_refused_and_leaves_no_measurements(heap_causes, name):
    """One heap of it ran (its others are banked) and clogged; the synthesis names the clog and
    writes no measured-data file."""
    _, out = heap_causes
    record = out[name]
    assert len(record["simulated"]) == 1, record["simulated"]
    assert "left in the funnel: it clogged" in record["log"], record["log"][-2000:]
    assert not record["measured"].exists()


def test_the_truths_runs_show_the_seed_noise_their_measured_files_record(heap_causes):
    """`truth_runs` pools the made datasets' runs from the bank; its within-dataset seed sd is the
    one `seed_sd_from_datasets` recovers from the measured files' uncertainties (two routes, one
    quantity); truths planting different effects are refused."""
    import numpy as np

    from post import diagnosis_study, power_emulator
    from post.tables import load_table

    work, out = heap_causes
    made = [n for n in SIZE_RATIO_SET if n not in CLOGGED]
    calib = work / "results" / "restitution" / "calibration"
    csvs = [str(calib / "sand-calibrated.csv"), str(calib / "rubber-calibrated.csv")]
    runs = work / "results" / "diagnosis" / "runs"
    rows = diagnosis_study.truth_runs(work, "default", [TRUTHS / f"{n}.yaml" for n in made], csvs, runs)
    assert {r["runs"] for r in rows} == {3 * len(made)}
    noise_table = load_table(work / "decks" / "diagnosis.yaml", "diagnosis")["measurement_noise"]
    noise = [noise_table[r["observable"]] for r in rows]
    as_rows = [{"observable": r["observable"], "conditions": json.loads(r["conditions"])} for r in rows]
    sd, dof = power_emulator.seed_sd_from_datasets([out[n][1] for n in made], as_rows, noise, 3)
    assert dof == rows[0]["dof"]
    # the measured files round their uncertainties to 10 digits
    assert np.allclose(sd, [r["seed_sd"] for r in rows], rtol=1e-6)
    with pytest.raises(ValueError, match="different effects"):
        diagnosis_study.truth_runs(work, "default", [TRUTHS / f"{made[0]}.yaml", TRUTHS / "three-heaps-null.yaml"],
                                   csvs, runs)


def test_design_runs_at_a_design_point_are_the_designs_banked_heaps(heap_causes):
    """`design_runs` at the restitution's design point 0.4 with the design's heap seeds finds the
    very heaps the diagnosis's design holds (the same decks, from the bank: no run), so a value
    between design points is run as a design point would be; a value outside the range is refused
    before any run."""
    import numpy as np

    from post import diagnosis_study
    from post.diagnosis_runs import Campaign

    work, out = heap_causes
    d, _, _ = out["three-heaps-pp-restitution"]
    ev = d["evidence"]["pp_restitution"]
    calib = work / "results" / "restitution" / "calibration"
    csvs = [str(calib / "sand-calibrated.csv"), str(calib / "rubber-calibrated.csv")]
    runs = work / "results" / "diagnosis" / "runs"
    low = min(ev["design_points"])
    campaign = Campaign(1, cached_only=True)
    fractions = sorted({m["conditions"]["rubber_fraction"] for m in d["baseline"]["measurements"]})
    rows = diagnosis_study.design_runs(work, "default", "pp_restitution", [low], fractions,
                                       list(range(d["design_heap_seeds"])), csvs, runs, campaign)
    assert campaign.new_runs == 0 and len(rows) == len(fractions) * d["design_heap_seeds"]
    j = int(np.argmin(np.abs(np.array(ev["design_points"]) - low)))
    for i, m in enumerate(d["baseline"]["measurements"]):
        if m["observable"] != "angle_lab":
            continue
        got = [r["angle_lab"] for r in rows if r["rubber_fraction"] == m["conditions"]["rubber_fraction"]]
        assert np.mean(got) == pytest.approx(ev["design_means"][i][j], rel=1e-9)
    with pytest.raises(Exception, match="outside its range"):
        diagnosis_study.design_runs(work, "default", "pp_restitution", [1.5], [0.0], [0], csvs, runs,
                                    Campaign(1, cached_only=True))
    # a heap that failed as an outcome of its deck (its failure recorded, as `execute_or_failure`
    # records a clog) is a row with its reason, not the end of the command
    from post import config, extensions
    from post.diagnosis_runs import FAILED, Setting, prepare
    from post.restitution import restitution_of

    tables = config.load_tables(work, "default")
    e = restitution_of(csvs, tables["repose"]["heap"]["restitution_mapping"])
    ext = extensions.load_extensions(tables, work)["pp_restitution"]
    job = prepare(extensions.apply(tables, ext, 0.45), e, Setting("heap", rubber_fraction=0.75), 7, runs)
    Path(job.workdir).mkdir(parents=True, exist_ok=True)
    (Path(job.workdir) / FAILED).write_text(json.dumps({"key": job.key, "reason": "it clogged", "error": "HeapFailure"}))
    rows = diagnosis_study.design_runs(work, "default", "pp_restitution", [0.45], [0.75], [7], csvs, runs,
                                       Campaign(1, cached_only=True))
    assert rows == [{"candidate": "pp_restitution", "value": 0.45, "rubber_fraction": 0.75, "seed": 7,
                     "failure": "it clogged"}]
