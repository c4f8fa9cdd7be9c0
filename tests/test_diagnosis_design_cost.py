"""What a diagnosis costs, counted without running anything: `plan` lists the distinct runs of every
stage (the baseline, the size check, each candidate's design), deduplicated by deck as `diagnose`
deduplicates them; `--cached-only` recomputes from the run cache and refuses when a run is missing."""

import json
import math

import pytest

from post import config, diagnosis_study
from post.diagnosis_study import Campaign, Job, MissingRuns

E = {"sand": 0.7, "rubber": 0.4}   # any calibrated restitution: it changes the decks, not their count


def _heaps(rows, stage, particles=None):
    return sum(1 for r in rows if r["stage"] == stage and r["kind"] == "heap"
               and (particles is None or r["particles"] == particles))


@pytest.mark.parametrize("heap_seeds", [1, 3])
def test_the_plan_counts_each_stage_of_the_papers_data(root, tmp_path, heap_seeds, monkeypatch):
    tables = config.load_tables(root, "default")
    dscale = tables["scale"]["diagnosis"]
    real_load = config.load_tables

    def with_heap_seeds(r, scale):
        t = real_load(r, scale)
        t["scale"]["diagnosis"]["design_heap_seeds"] = heap_seeds
        return t

    monkeypatch.setattr(config, "load_tables", with_heap_seeds)
    p = diagnosis_study.plan(root, "default", root / "decks" / "measured" / "paper.yaml", E, tmp_path / "runs",
                             ["size_ratio", "cohesion"])
    rows = p["runs"]
    seeds = dscale["seeds"]
    # the paper's data: a sand heap and the 50/50 mixture, each with the baseline's seeds
    assert _heaps(rows, "baseline") == 2 * seeds
    # the size series at every count but the diagnosis's own (whose heaps are the baseline's)
    for n in set(dscale["size_series"]) - {dscale["particles"]}:
        assert _heaps(rows, "size series", n) == 2 * len(dscale["size_series_seeds"])
    assert _heaps(rows, "size check") == 0
    # rubber size leaves the sand heap's deck unchanged (no rubber in it): the mixture alone, at the
    # spaced points (the baseline 1.0 is not one of them: its heaps are the baseline's)
    assert _heaps(rows, "size_ratio") == dscale["design_points"] * heap_seeds
    # cohesion's baseline 0 is the range's end, one of the spaced points: the rest, on both heaps
    assert _heaps(rows, "cohesion") == (dscale["design_points"] - 1) * 2 * heap_seeds
    assert not any(r["cached"] for r in rows)
    assert len({(r["stage"], r["kind"]) for r in rows}) >= 4


def test_heaps_of_the_simulated_size_plan_no_size_series(root, tmp_path):
    import yaml

    data = yaml.safe_load((root / "decks" / "measured" / "paper.yaml").read_text())
    n = config.load_tables(root, "default")["scale"]["diagnosis"]["particles"]
    stages = {}
    for stated in (n, 2 * n):
        path = tmp_path / f"stated-{stated}.yaml"
        path.write_text(yaml.safe_dump({**data, "heap_particles": stated}, sort_keys=False))
        rows = diagnosis_study.plan(root, "default", path, E, tmp_path / "runs", [])["runs"]
        stages[stated] = {r["stage"] for r in rows}
    # the shift to heaps of the simulated size is zero by construction: neither series nor check
    assert stages[n] == {"baseline"}
    assert "size series" in stages[2 * n]


def test_the_plan_refuses_an_unknown_candidate(root, tmp_path):
    with pytest.raises(config.TableError, match="not in .*extensions.yaml"):
        diagnosis_study.plan(root, "default", root / "decks" / "measured" / "paper.yaml", E, tmp_path, ["moisture"])


def _job(tmp_path, name, key):
    return Job("drop", key, str(tmp_path / name), {})


def test_a_cached_only_campaign_reads_the_cache_and_refuses_a_missing_run(tmp_path):
    cached = _job(tmp_path, "a", "k1")
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "observables.json").write_text(json.dumps({"key": "k1", "observables": {"rebound_height": 0.1}}))
    assert Campaign(cached_only=True).run([cached], "one drop") == [{"rebound_height": 0.1}]
    # a finished run of another deck in the same directory is not this job's
    stale = _job(tmp_path, "a", "k2")
    missing = _job(tmp_path, "b", "k3")
    with pytest.raises(MissingRuns, match="2 of 3 runs are not in the cache"):
        Campaign(cached_only=True).run([cached, stale, missing], "three drops")
    assert not (tmp_path / "b").exists()


def _rows(n, covered, named="cohesion", null=4):
    import pandas as pd

    planted = [{"set": "s", "dataset": f"p{i}", "candidate": "cohesion", "named_cause": named if i % 2 else None,
                "right": bool(i % 2), "wrong": False, "in_interval": i < covered, "value": 500.0,
                "fitted": 500.0 + 10 * i, "ci_low": 300.0, "ci_high": 700.0 + 10 * i} for i in range(n)]
    nulls = [{"set": "s", "dataset": f"n{i}", "candidate": "none", "named_cause": None, "right": None,
              "wrong": False, "in_interval": None} for i in range(null)]
    return pd.DataFrame(planted + nulls)


def test_designs_on_the_same_datasets_are_compared_paired():
    ref = _rows(40, covered=36)
    same = diagnosis_study.compare_designs({"3": ref, "2": ref.copy()}, "3", margin=0.10)
    assert set(same["verdict"]) == {"equivalent"} and (same["same_verdict"] == 1.0).all()
    # a design that loses the truth's interval in 12 of 40 datasets is not equivalent at 0.10
    worse = diagnosis_study.compare_designs({"3": ref, "1": _rows(40, covered=24)}, "3", margin=0.10)
    cov = worse.set_index("share").loc["interval_coverage"]
    assert cov["down"] == 12 and cov["up"] == 0 and cov["difference"] == pytest.approx(-0.3)
    assert cov["verdict"] == "different"
    # a named cause that changes is a changed verdict, though every share is the same
    renamed = _rows(40, covered=36, named="size_ratio")
    moved = diagnosis_study.compare_designs({"3": ref, "x": renamed}, "3", margin=0.10)
    assert moved.set_index("share").loc["right_cause", "same_verdict"] == pytest.approx(0.5)


def test_designs_over_different_datasets_are_refused():
    with pytest.raises(ValueError, match="not over the same datasets"):
        diagnosis_study.compare_designs({"3": _rows(40, 36), "2": _rows(39, 36)}, "3", margin=0.10)


def test_the_comparison_figure_is_drawn(tmp_path):
    ref = _rows(6, covered=5)
    path = tmp_path / "compare.png"
    diagnosis_study.plot_design_comparison({"3": ref, "2": _rows(6, covered=3)}, path)
    assert path.stat().st_size > 10_000


def test_a_design_heap_seed_count_beyond_the_seeds_is_refused_before_any_run(root, tmp_path):
    mapping = config.load_tables(root, "smoke")["repose"]["heap"]["restitution_mapping"]
    csv = tmp_path / "calibrated.csv"
    csv.write_text("material,mapping,e_input\n" + "".join(f"{m},{mapping},{e}\n" for m, e in E.items()))
    with pytest.raises(config.TableError, match="design_heap_seeds 4: must be 1 to diagnosis.seeds"):
        diagnosis_study.diagnose(root, "smoke", root / "decks" / "measured" / "paper.yaml", [str(csv)],
                                 tmp_path / "runs", tmp_path / "out", design_heap_seeds=4)
    assert not (tmp_path / "runs").exists() and not (tmp_path / "out").exists()


def _calibrated_csv(root, tmp_path, scale="smoke"):
    mapping = config.load_tables(root, scale)["repose"]["heap"]["restitution_mapping"]
    csv = tmp_path / "calibrated.csv"
    csv.write_text("material,mapping,e_input\n" + "".join(f"{m},{mapping},{e}\n" for m, e in E.items()))
    return csv


@pytest.mark.parametrize("pair, words", [(["cohesion", "cohesion"], "two different candidates"),
                                         (["cohesion", "stickiness"], "not in")])
def test_a_bad_pair_is_refused_before_any_run(root, tmp_path, pair, words):
    from post import diagnosis_pair

    csv = _calibrated_csv(root, tmp_path)
    code = diagnosis_pair.main(["--root", str(root), "--scale", "smoke", "--measured",
                                str(root / "decks" / "measured" / "paper.yaml"), "--restitution", str(csv),
                                "--runs", str(tmp_path / "runs"), "--candidates", *pair, "--out", str(tmp_path / "out")])
    assert code == 2
    assert not (tmp_path / "runs").exists() and not (tmp_path / "out").exists()


def test_a_pair_from_the_cache_alone_refuses_missing_runs_and_writes_nothing(root, tmp_path, capsys):
    from post import diagnosis_pair

    csv = _calibrated_csv(root, tmp_path)
    code = diagnosis_pair.main(["--root", str(root), "--scale", "smoke", "--measured",
                                str(root / "decks" / "measured" / "paper.yaml"), "--restitution", str(csv),
                                "--runs", str(tmp_path / "runs"), "--candidates", "size_ratio", "pp_restitution",
                                "--out", str(tmp_path / "out"), "--cached-only"])
    assert code == 2 and "not in the cache" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def _row(particles, rubber_fraction, core_s, cached=None):
    return {"stage": "s", "kind": "heap", "particles": particles, "rubber_fraction": rubber_fraction,
            "core_s": core_s, "cached": core_s is not None if cached is None else cached}


def test_the_cost_projection_takes_measured_heaps_and_projects_the_rest_per_class():
    rows = [_row(6000, 0.0, 300.0), _row(3000, 0.5, 120.0), _row(6000, 1.0, 60.0), _row(10_000, 0.5, None),
            _row(2000, 1.0, None), {"stage": "s", "kind": "drop", "particles": None, "rubber_fraction": None,
                                    "core_s": None, "cached": False}]
    cost = diagnosis_study.project_core_seconds(rows)
    assert cost["measured_s"] == 480.0 and cost["n_measured"] == 3 and cost["n_projected"] == 2
    # with sand: two sizes, a power law through them (300 core-s at 6000, 120 at 3000); rubber: one
    # size, per particle (0.01 s)
    k = math.log(300.0 / 120.0) / math.log(2.0)
    assert cost["model"]["with sand"]["exponent"] == pytest.approx(k)
    assert cost["model"]["with sand"]["per_particle"][:2] == pytest.approx((0.045, 0.04))
    assert cost["model"]["rubber"]["exponent"] == 1.0
    assert cost["projected_s"] == pytest.approx(300.0 * (10_000 / 6000) ** k + 2000 * 0.01)
    # a recorded failure is cached without a cost: nothing to project, nothing measured
    assert diagnosis_study.project_core_seconds([_row(6000, 0.0, 300.0), _row(500, 1.0, None, cached=True)])[
        "projected_s"] == 0.0


def test_the_cost_projection_refuses_a_class_with_no_measured_heap():
    with pytest.raises(ValueError, match="no measured heap of class rubber"):
        diagnosis_study.project_core_seconds([_row(6000, 0.0, 300.0), _row(6000, 1.0, None)])


def test_the_size_series_seeds_are_the_baselines_at_its_size_and_the_scales_above(root):
    dscale = config.load_tables(root, "default")["scale"]["diagnosis"]
    assert diagnosis_study.series_seeds(dscale, dscale["particles"]) == list(range(dscale["seeds"]))
    assert diagnosis_study.series_seeds({**dscale, "size_series_seeds": [1]}, 24000) == [1]
    assert diagnosis_study.series_seeds({**dscale, "size_series_seeds": None}, 24000) == list(range(dscale["seeds"]))


def test_running_a_plan_refuses_a_stage_it_does_not_have(root, tmp_path):
    p = diagnosis_study.plan(root, "default", root / "decks" / "measured" / "paper.yaml", E, tmp_path / "runs",
                             ["cohesion"])
    with pytest.raises(config.TableError, match=r"stages \['moisture'\]: not in this plan .*cohesion"):
        diagnosis_study.run_planned(p["runs"], ["cohesion", "moisture"])
    # nothing to run: a stage whose runs are all cached, or heaps all above the bound, runs nothing
    assert diagnosis_study.run_planned(p["runs"], ["cohesion"], max_particles=100) == 0
    assert not (tmp_path / "runs").exists()


def test_a_heap_named_in_heap_ranks_alone_changes_its_deck_and_runs_by_itself(root, tmp_path, monkeypatch):
    from post.diagnosis_runs import job_ranks, split_by_ranks

    dscale = config.load_tables(root, "default")["scale"]["diagnosis"]
    named = dscale["heap_ranks"]
    assert named, "the default scale names a heap of more ranks (decks/scales/default.yaml, diagnosis.heap_ranks)"
    paper = root / "decks" / "measured" / "paper.yaml"
    rows = diagnosis_study.plan(root, "default", paper, E, tmp_path / "runs", [])["runs"]
    real_load = config.load_tables

    def without(r, scale):
        t = real_load(r, scale)
        t["scale"]["diagnosis"]["heap_ranks"] = []
        return t

    monkeypatch.setattr(config, "load_tables", without)
    plain = diagnosis_study.plan(root, "default", paper, E, tmp_path / "runs", [])["runs"]
    assert len(rows) == len(plain)
    changed = [(a, b) for a, b in zip(rows, plain) if a["job"].key != b["job"].key]
    # only the named heaps change deck (and so bank key); every other heap, the sand's 24,000 one
    # included, is the very deck it was without the entry
    assert sorted((a["job"].payload["composition"].get("rubber", 0.0), a["particles"]) for a, _ in changed) == \
        sorted((e["rubber_fraction"], e["particles"]) for e in named)
    for a, b in changed:
        assert job_ranks(a["job"]) == 2 and job_ranks(b["job"]) == 1
    assert sum(job_ranks(r["job"]) > 1 for r in rows) == len(named)
    # two workers: the 2-rank heap runs alone, never beside another run; one worker: all in order
    jobs = [r["job"] for r in rows]
    alone, shared = split_by_ranks(jobs, 2)
    assert [j.key for j in alone] == [a["job"].key for a, _ in changed]
    assert len(alone) + len(shared) == len(jobs)
    assert split_by_ranks(jobs, 1) == ([], jobs)
