"""Measured-data diagnosis, the DEM side: simulate every measured condition, synthesize planted data,
diagnose a dataset (rules in ``rules/diagnosis.smk``; statistics in `post.diagnosis`).

    python -m post.diagnosis_study synthesize --scale S --truth FILE --restitution CSV... --runs DIR --out YAML
    python -m post.diagnosis_study diagnose   --scale S --measured FILE --restitution CSV... --runs DIR --out DIR

The command line's other jobs live in their own modules: ``plan`` in `post.diagnosis_plan` (the runs
a diagnosis would ask for, their cost), ``power``, ``power-table`` and ``compare-designs`` in
`post.diagnosis_power` (the diagnosis on planted data). What a measurement simulates, its seeds and
the run cache are `post.diagnosis_runs`; the report and the figures `post.diagnosis_report`. Their
names are importable from here as well.

Held-out prediction by cross-validation over conditions: for each distinct setting (a drop of one
bead at one height, a heap of one composition), the candidate is fitted to the measurements at all
other settings and predicts those at this one; the held-out rms of standardised residuals (baseline
and fitted) is over every measurement predicted this way, so every prediction is of a condition
its fit never saw. The parameter, its interval and the Bayes factor use all measurements
(`post.diagnosis.fit_parameter`, `evidence` with every measurement held in). A dataset with a single
setting has nothing to hold out: its gain is NaN and no cause can be named.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

# heap: re-exported, read as `diagnosis_study.heap.HeapFailure` (the tests)
from post import cli, config, diagnosis, extensions, finite_size, heap, measured  # noqa: F401
# the diagnosis's jobs, one module each; every name re-exported: they lived here, and the tests, the
# benchmarks and users' scripts import them from here
from post.diagnosis_plan import (  # noqa: F401
    _measured_core_seconds, heap_cost_class, plan, project_core_seconds, run_planned)
from post.diagnosis_power import (  # noqa: F401
    TEST_GAIN, _baselines, compare_designs, compare_power, plot_design_comparison, plot_power, power, power_summary)
from post.diagnosis_report import (  # noqa: F401
    _cond, _short, dropped_proposal_line, evidence_record, plot_candidates, plot_heldout, plot_proposals, plot_residuals,
    plot_surrogates, report)
from post.diagnosis_next import (  # noqa: F401
    PROPOSED_OBSERVABLES, _proposal_settings, choose_next_measurement, compared_candidates, proposal_failures,
    proposal_items, proposal_verdict)
from post.diagnosis_runs import (  # noqa: F401
    FAILED, RUBBER, SYNTHETIC_SEED_BASE, TOLERATED_FAILURES, Campaign, DegenerateRun, Job, MissingRuns, RunFailure,
    Setting, _at_particles, _checked_restitution, _heap_cost, _key, _measure_heap, _samples, _speed_factor,
    _template_text, drop_job, execute, execute_or_failure, funnel_for, heap_job, is_cached, measure_heap_state,
    observable_values, observables_of, prepare, setting_of)
from post.io import write_json
from post.liggghts import LiggghtsError
from post.restitution import restitution_of

__all__ = ["SYNTHETIC_SEED_BASE", "Setting", "setting_of", "prepare", "execute", "Campaign", "synthesize", "truth_runs",
           "diagnose", "main"]

#: Unit a synthetic measurement is written in, and its factor from the base unit.
WRITTEN_UNITS = {"length": ("mm", 1e3), "angle": ("deg", 1.0), "fraction": ("fraction", 1.0), "coefficient": ("1", 1.0)}
HEAP_OBSERVABLES = {
    "angle_lab": "angle_lab_deg", "angle_slicing": "angle_slicing_deg", "angle_conefit": "angle_conefit_deg",
}


#: The reason of a discrepant baseline diagnosed against no candidate (``--candidates`` with none).
NO_CANDIDATE_TRIED = "discrepancy; no candidate tried"


# --------------------------------------------------------------------------- inputs


def _diagnosis_table(root: Path) -> dict:
    from post.tables import load_table

    return load_table(root / "decks" / "diagnosis.yaml", "diagnosis")


def _setup(root: Path, scale: str, restitution_csvs: list[str]) -> tuple[dict, dict, dict]:
    tables = config.load_tables(root, scale)
    if "diagnosis" not in tables["scale"]:
        raise config.TableError(f"{root}/decks/scales/{scale}.yaml: field 'diagnosis': required by the diagnosis")
    exts = extensions.load_extensions(tables, root)
    e = restitution_of(restitution_csvs, tables["repose"]["heap"]["restitution_mapping"])
    return tables, exts, e


def point_groups(design: diagnosis.Design, x: float, settings: list[Setting], seeds: list[int],
                 heap_seeds: list[int]) -> list[tuple[list[Setting], list[int]]]:
    """The (settings, seeds) a design point runs: the baseline every seed (its seed noise is the
    surrogate's replicated point); a spaced point its drops with every seed (a second each) and
    its heaps with ``heap_seeds`` (the scale's design_heap_seeds)."""
    if abs(x - design.baseline) <= 1e-9 * (design.high - design.low):
        return [(settings, seeds)]
    return [([s for s in settings if s.kind == "drop"], seeds), ([s for s in settings if s.kind != "drop"], heap_seeds)]


def _point_samples(campaign: Campaign, tables: dict, e: dict, groups, runs: Path, what: str,
                   tolerate: bool = False) -> dict[Setting, list[dict | RunFailure]]:
    out: dict[Setting, list[dict | RunFailure]] = {}
    for settings, seeds in groups:
        if settings:
            out.update(_samples(campaign, tables, e, settings, seeds, runs, what, tolerate))
    return out


def candidate_design(campaign: Campaign, tables: dict, e: dict, ext: extensions.Extension, settings: list[Setting],
                     seeds: list[int], heap_seeds: list[int], runs: Path,
                     proposals: list[Setting] = ()) -> tuple[diagnosis.Design, list[dict]]:
    """A candidate's design (the scale's ``design_points`` over its range, the baseline added) and,
    per design point, the observables of every run at ``settings`` (`point_groups`) and at the
    proposed conditions ``proposals``, whose runs may end in a `RunFailure` (a jammed funnel at
    one end of a range drops that proposal, not the diagnosis)."""
    design = diagnosis.design_points(ext.low, ext.high, tables["scale"]["diagnosis"]["design_points"],
                                     include=ext.baseline)
    point_samples = []
    for x in design.points:
        at = extensions.apply(tables, ext, x)
        what = f"{ext.name} = {x:.4g}"
        samples = _point_samples(campaign, at, e, point_groups(design, x, settings, seeds, heap_seeds), runs, what)
        if proposals:
            samples.update(_point_samples(campaign, at, e, point_groups(design, x, list(proposals), seeds, heap_seeds),
                                          runs, f"{what}, proposed conditions", tolerate=True))
        point_samples.append(samples)
    return design, point_samples


def unchanged_settings(tables: dict, e: dict, ext: extensions.Extension, design: diagnosis.Design,
                       settings, seed: int, runs: Path) -> set:
    """The settings whose deck ``ext`` leaves as it is at every design point: the job key (the
    SHA-256 of the rendered deck, `prepare`) at each point equals the one at the baseline value, for
    ``seed``. Such a setting's spaced points repeat the baseline's runs (the sand heap under the
    size ratio), so its surrogate is the baseline's constant (`design_surrogates`)."""
    at_baseline = extensions.apply(tables, ext, design.baseline)
    keys = {s: prepare(at_baseline, e, s, seed, runs).key for s in settings}
    same = set(settings)
    for x in design.points:
        at = extensions.apply(tables, ext, x)
        same = {s for s in same if prepare(at, e, s, seed, runs).key == keys[s]}
    return same


def design_surrogates(design: diagnosis.Design, point_samples: list[dict], items, unchanged: set) -> list:
    """One surrogate per (setting, observable) of ``items``: `post.diagnosis.fit_surrogate` over the
    design's points, or, for a setting in ``unchanged``, `post.diagnosis.constant_surrogate` of the
    baseline point's runs (every distinct run once)."""
    j0 = design.baseline_index
    out = []
    for s, o in items:
        values = [observable_values(ps, s, o) for ps in point_samples]
        out.append(diagnosis.constant_surrogate(design.points, values[j0], log_x=design.log) if s in unchanged
                   else diagnosis.fit_surrogate(design.points, values, log_x=design.log))
    return out


def distinct_design_values(design: diagnosis.Design, design_values: list, settings_of, unchanged: set) -> list:
    """``design_values`` (per measurement, per point: the runs' values) with an unchanged setting's
    repeated runs left out (empty at every point but the baseline), so that `pooled_correlation`
    counts each run once."""
    j0 = design.baseline_index
    return [[v if (s not in unchanged or j == j0) else np.array([]) for j, v in enumerate(values)]
            for s, values in zip(settings_of, design_values)]


# --------------------------------------------------------------------------- synthesize


def _truth_samples(root: Path, scale: str, truth_path: Path, restitution_csvs: list[str], runs: Path,
                   campaign: Campaign):
    """A truth file's runs: (truth, heap particles, replicates, wanted measurements as (study,
    observable, conditions), per setting the replicates' observables), as `synthesize` uses them."""
    truth = measured.load_truth(truth_path, root)
    tables, exts, e = _setup(root, scale, restitution_csvs)
    if truth.extension is not None:
        if truth.extension not in exts:
            raise config.TableError(f"{truth_path}: field 'extension': {truth.extension!r} is not a candidate of "
                                    f"{root}/decks/extensions.yaml")
        tables = extensions.apply(tables, exts[truth.extension], truth.value)
    heap_particles = truth.particles or tables["scale"]["diagnosis"]["particles"]
    tables = _at_particles(tables, heap_particles)
    n = tables["scale"]["diagnosis"]["replicates"]
    seeds = [SYNTHETIC_SEED_BASE + n * truth.seed + k for k in range(n)]
    wanted = []   # (study, observable, conditions)
    for name in truth.observables:
        study = next(s for (s, o) in measured.OBSERVABLES if o == name)
        if study == "restitution":
            for mat in truth.conditions["material"]:
                for h in truth.conditions["drop_height"]:
                    wanted.append((study, name, {"material": mat, "drop_height": float(h)}))
        else:
            for f in truth.conditions["rubber_fraction"]:
                if study == "segregation" and not 0.0 < f < 1.0:
                    continue
                wanted.append((study, name, {"rubber_fraction": float(f)}))
    settings = sorted({setting_of(s, c) for s, _, c in wanted})
    samples = _samples(campaign, tables, e, settings, seeds, runs, f"synthesize {truth.dataset}")
    return truth, heap_particles, n, wanted, samples


def synthesize(root: Path, scale: str, truth_path: Path, restitution_csvs: list[str], runs: Path, out: Path,
               workers: int = 1, cached_only: bool = False) -> dict:
    """A measured-data file from a truth file: the baseline with the planted extension at its value.

    Each measured value is the mean of ``diagnosis.replicates`` simulations (seeds from
    SYNTHETIC_SEED_BASE + replicates x truth seed) plus Gaussian noise of the instrument's standard
    uncertainty (decks/diagnosis.yaml ``measurement_noise``); the recorded uncertainty is that of a
    measured mean of replicates, sqrt(noise**2 + s**2 / n), s the replicates' standard deviation.
    The truth's value reaches the file only through the values.
    """
    truth, heap_particles, n, wanted, samples = _truth_samples(root, scale, truth_path, restitution_csvs, runs,
                                                                Campaign(workers, cached_only))
    noise = _diagnosis_table(root)["measurement_noise"]
    rng = np.random.default_rng([truth.seed, 7])
    items = []
    for study, name, cond in wanted:
        obs = measured.OBSERVABLES[(study, name)]
        unit = measured.base_unit(obs.kind)
        values = np.array([r[name] for r in samples[setting_of(study, cond)]], dtype=float)
        sd = float(noise[name])
        value = float(values.mean() + sd * rng.standard_normal())
        u = math.sqrt(sd**2 + values.var(ddof=1) / len(values))
        write_unit, factor = WRITTEN_UNITS[obs.kind]
        items.append({"study": study, "observable": name, "conditions": cond,
                      "value": round(value * factor, 10), "uncertainty": round(u * factor, 10), "unit": write_unit,
                      "basis": f"synthetic: mean of {n} simulations plus instrument noise sd {sd:g} {unit}"})
    doc = {"dataset": truth.dataset, "source": f"synthetic, planted by {truth_path.name} (scale {scale})",
           **({"heap_particles": heap_particles} if any(setting_of(st, c).kind == "heap" for st, _, c in wanted) else {}),
           "measurements": items}
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text("# Synthetic measured data (python -m post.diagnosis_study synthesize); the planted effect\n"
                   "# is known only to its truth file.\n" + yaml.safe_dump(doc, sort_keys=False))
    measured.load_measured(tmp, root)   # the file must pass the loader every dataset passes
    os.replace(tmp, out)
    return doc


def truth_runs(root: Path, scale: str, truth_paths: list[Path], restitution_csvs: list[str], runs: Path) -> list[dict]:
    """What the runs of truth files of one truth (the same extension and value, other seeds) show,
    from the run cache alone: per measurement the runs' mean, the seed sd pooled within datasets
    (equal replicates: the mean of their variances) with its degrees of freedom, and the run count.
    The truths' means against a candidate's surrogate at the same value, and their sd against the
    design's pooled one, are what an emulated power table assumes of them.

    Refused: truths of different extensions or values, or a run missing from the cache."""
    got: dict[tuple, list[np.ndarray]] = {}
    planted = set()
    for path in truth_paths:
        truth, _, n, wanted, samples = _truth_samples(root, scale, Path(path), restitution_csvs, runs,
                                                      Campaign(1, cached_only=True))
        planted.add((truth.extension, truth.value))
        for study, name, cond in wanted:
            got.setdefault((name, json.dumps(cond, sort_keys=True)), []).append(
                np.array([r[name] for r in samples[setting_of(study, cond)]], dtype=float))
    if len(planted) > 1:
        raise ValueError(f"truth runs: the truths plant different effects {sorted(planted, key=str)}")
    rows = []
    for (name, cond), sets in got.items():
        var = [v.var(ddof=1) for v in sets if len(v) > 1]
        rows.append({"observable": name, "conditions": cond, "mean": float(np.mean(np.concatenate(sets))),
                     "seed_sd": float(np.sqrt(np.mean(var))) if var else None,
                     "dof": int(sum(len(v) - 1 for v in sets)), "runs": int(sum(len(v) for v in sets))})
    return rows


def design_runs(root: Path, scale: str, candidate: str, values: list[float], rubber_fractions: list[float],
                seeds: list[int], restitution_csvs: list[str], runs: Path, campaign: Campaign) -> list[dict]:
    """Heaps of ``candidate`` at ``values`` (anywhere in its range, design points or not) with the
    design's own heap seeds, as a design point runs them (`point_groups`: the same decks, the same
    run cache and bank): one row per (value, rubber fraction, seed) with its observables. What a
    surrogate predicts between its design points is checked by these runs, against it and against
    the truths' runs at the same value (other seeds), without touching the design. A heap that
    fails as an outcome of its deck (`TOLERATED_FAILURES`: a clogged funnel) is a row with its
    ``failure`` reason and no observables, and the other runs go on.

    Refused: an unknown candidate, a value outside its range, no seed."""
    tables, exts, e = _setup(root, scale, restitution_csvs)
    ext = select_candidates(exts, [candidate], root)[candidate]
    outside = [v for v in values if not ext.low <= v <= ext.high]
    if outside:
        raise config.TableError(f"{root}/decks/extensions.yaml: candidate {candidate}: values {outside} outside "
                                f"its range [{ext.low:g}, {ext.high:g}]")
    if not seeds:
        raise ValueError("design runs: no seed given")
    tables = _at_particles(tables, tables["scale"]["diagnosis"]["particles"])
    settings = [Setting("heap", rubber_fraction=float(f)) for f in rubber_fractions]
    sand = tables["segregation"]["sand_material"]
    rows = []
    for v in values:
        samples = _samples(campaign, extensions.apply(tables, ext, v), e, settings, seeds, runs, f"{candidate} = {v:g}",
                           tolerate=True)
        for s in settings:
            for k, obs in zip(seeds, samples[s]):
                row = {"candidate": candidate, "value": float(v), "rubber_fraction": s.rubber_fraction, "seed": k}
                if isinstance(obs, RunFailure):
                    # a heap that failed as an outcome of its deck (a clogged funnel, no slope) is a
                    # result at that value: kept as a row with its reason and no observables
                    rows.append({**row, "failure": obs.reason})
                else:
                    rows.append({**row, **{o: obs[o] for o in observables_of(s, sand) if o in obs}, "failure": None})
    return rows


# --------------------------------------------------------------------------- diagnose


def _num(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


def select_candidates(exts: dict, candidates: list[str] | None, root: Path) -> dict:
    """``exts`` restricted to ``candidates`` (None: all); raises `TableError` naming the unknown."""
    if candidates is None:
        return exts
    unknown = [c for c in candidates if c not in exts]
    if unknown:
        raise config.TableError(f"candidates {unknown}: not in {root}/decks/extensions.yaml (known: {', '.join(exts)})")
    return {c: exts[c] for c in candidates}


@dataclass(frozen=True)
class MeasuredArrays:
    """A dataset as the fits read it: per measurement its simulation setting, condition label,
    value and standard uncertainty (base units); ``settings`` the distinct settings, sorted."""

    settings_of: list
    settings: list
    labels: list
    y: np.ndarray
    u: np.ndarray


def measured_arrays(data) -> MeasuredArrays:
    """`MeasuredArrays` of a loaded measured-data file (`post.measured.load_measured`)."""
    ms = data.measurements
    settings_of = [setting_of(m.study, m.conditions) for m in ms]
    return MeasuredArrays(settings_of=settings_of, settings=sorted(set(settings_of)),
                          labels=[st.label for st in settings_of],
                          y=np.array([m.value_si for m in ms]), u=np.array([m.uncertainty_si for m in ms]))


def diagnose(root: Path, scale: str, measured_path: Path, restitution_csvs: list[str], runs: Path, outdir: Path,
             workers: int = 1, figures: bool = True, candidates: list[str] | None = None,
             cached_only: bool = False, design_heap_seeds: int | None = None,
             heap_proposals: list[float] | None = None) -> dict:
    """Diagnose one measured-data file; writes diagnosis.json, report.md and (``figures``) the figures
    into ``outdir``. ``candidates``: a subset of decks/extensions.yaml (default all), e.g. to afford
    a large scale; the report names the candidates that were tried. ``design_heap_seeds``: heaps
    per spaced design point instead of the scale's (to compare designs on cached runs);
    ``cached_only``: run nothing (`Campaign`); ``heap_proposals``: rubber fractions of proposed
    heaps, in place of the scale's ``heap_proposals`` and decks/diagnosis.yaml's list (their design
    runs are made for the two compared candidates only)."""
    data = measured.load_measured(measured_path, root)
    tables, exts, e = _setup(root, scale, restitution_csvs)
    # a subset; an empty one diagnoses the baseline (and size check) alone
    exts = select_candidates(exts, candidates, root)
    table = _diagnosis_table(root)
    if heap_proposals is not None:
        tables = {**tables, "scale": {**tables["scale"],
                                      "diagnosis": {**tables["scale"]["diagnosis"], "heap_proposals": True}}}
        table = {**table, "proposals": {**table["proposals"], "rubber_fraction": [float(f) for f in heap_proposals]}}
    thresholds = diagnosis.load_thresholds(root / "decks" / "diagnosis.yaml")
    dscale = tables["scale"]["diagnosis"]
    seeds = list(range(dscale["seeds"]))
    n_heap_seeds = dscale["design_heap_seeds"] if design_heap_seeds is None else int(design_heap_seeds)
    if not 1 <= n_heap_seeds <= len(seeds):
        raise config.TableError(f"design_heap_seeds {n_heap_seeds}: must be 1 to diagnosis.seeds ({len(seeds)})")
    heap_seeds = seeds[:n_heap_seeds]
    campaign = Campaign(workers, cached_only)
    ms = data.measurements
    arrays = measured_arrays(data)
    settings_of, settings, labels, y, u = arrays.settings_of, arrays.settings, arrays.labels, arrays.y, arrays.u
    proposals, prop_items = proposal_items(tables, table, settings)

    # 1. the baseline at every measured condition (and at the proposed ones, whose runs may fail)
    base_samples = _samples(campaign, tables, e, settings, seeds, runs, "baseline")
    base_samples.update(_samples(campaign, tables, e, proposals, seeds, runs, "baseline, proposed conditions",
                                 tolerate=True))
    base = diagnosis.residuals(y, u, [observable_values(base_samples, s, m.observable)
                                      for s, m in zip(settings_of, ms)],
                               flag_z=thresholds.flag_z)

    # 1a. finite heap size, measured: the baseline's heaps at every size of the scale's series,
    # extrapolated to the measured heaps' size; the candidates are fitted to what is left
    heap_settings = [s for s in settings if s.kind == "heap"]
    same_size = heap_size_is_simulated(dscale, data.heap_particles)
    series = None if same_size else dscale.get("size_series")
    size_series = None
    y_fit, u_fit = y, u
    if series and heap_settings:
        size_series = size_series_correction(campaign, tables, e, heap_settings, seeds, runs, settings_of, ms, y, u,
                                             base, base_samples, data.heap_particles, thresholds)
        y_fit, u_fit = np.array(size_series["y_corrected"]), np.array(size_series["u_corrected"])

    # 1b. finite heap size: the baseline's heap measurements again with the size check's heaps
    size_check = None
    n_large = None if series or same_size else dscale.get("size_check_particles")
    if n_large and heap_settings:
        size_check = size_check_shift(campaign, tables, e, heap_settings, seeds, runs, settings_of, ms, y, u, base,
                                      base_samples, n_large, thresholds)

    # 2-3. every candidate: design, surrogates, fit, evidence, cross-validated held-out prediction
    results, per_candidate, dropped = [], {}, []
    for name, ext in exts.items():
        # the proposed conditions are run for the compared candidates only, below
        design, point_samples = candidate_design(campaign, tables, e, ext, settings, seeds, heap_seeds, runs)
        design_values = [[observable_values(ps, s, m.observable) for ps in point_samples]
                         for s, m in zip(settings_of, ms)]
        # a setting the candidate leaves unchanged: its surrogate is the baseline's constant
        unchanged = unchanged_settings(tables, e, ext, design, list(settings) + list(proposals), seeds[0], runs)
        surrogates = design_surrogates(design, point_samples, [(s, m.observable) for s, m in zip(settings_of, ms)],
                                       unchanged)
        correlation = diagnosis.pooled_correlation(
            design.points, distinct_design_values(design, design_values, settings_of, unchanged), surrogates, labels)
        results.append(diagnosis.assess_candidate(name, surrogates, y_fit, u_fit, labels, design, thresholds,
                                                  correlation=correlation.matrix))
        per_candidate[name] = {"design": design, "surrogates": surrogates, "proposal_surrogates": None,
                               "design_values": design_values, "correlation": correlation,
                               "unchanged": [i for i, s in enumerate(settings_of) if s in unchanged],
                               "unchanged_settings": unchanged}
    # the baseline's chi-square, jointly: its heaps' observables share their seed noise (the mean of
    # the candidates' pooled correlations; independent when no candidate ran)
    joint = (np.mean([c["correlation"].matrix for c in per_candidate.values()], axis=0) if per_candidate else None)
    base_samples_m = [observable_values(base_samples, s, m.observable) for s, m in zip(settings_of, ms)]
    base = diagnosis.residuals(y, u, base_samples_m, flag_z=thresholds.flag_z, correlation=joint)
    base_fit = diagnosis.residuals(y_fit, u_fit, base_samples_m, flag_z=thresholds.flag_z, correlation=joint)
    decision = diagnosis.name_cause(base_fit, results, thresholds)
    if not results and decision.reason == diagnosis.NOT_EXPLAINED:
        decision = dataclasses.replace(decision, reason=NO_CANDIDATE_TRIED)
    if size_check and size_check["artefact"]:
        # the candidates were fitted at the diagnosis scale; what they explain is its finite size
        decision = dataclasses.replace(decision, named_cause=None, reason=diagnosis.SIZE_ARTEFACT)
    if size_series and size_series["artefact"]:
        # measured: the baseline fits once its heaps are as large as the measured ones
        decision = dataclasses.replace(decision, named_cause=FINITE_HEAP_SIZE, reason=diagnosis.HEAP_TOO_SMALL)
    elif size_series and size_series["unseparated"]:
        # heap size moves the misfit towards the data, by an amount not known at the measured size:
        # a physical candidate fitted to it may be absorbing heap size
        decision = dataclasses.replace(decision, named_cause=None, reason=diagnosis.SIZE_NOT_SEPARATED)
    by_name = {r.name: r for r in results}

    # 4-5. the named (else leading) candidate's residuals and gain
    named_candidate = decision.named_cause if decision.named_cause in by_name else None
    leading = named_candidate or (decision.verdicts[0].name if decision.verdicts else None)

    def fitted_residuals(name):
        """The candidate at its fit against the data it was fitted to: per-measurement z (posterior
        predictive), and the verdict of the gate the baseline failed (`ParameterFit.rejected`)."""
        r, sur = by_name[name], per_candidate[name]["surrogates"]
        mean, sd = diagnosis.predictive(sur, r.fit)
        z = (mean - y_fit) / np.sqrt(u_fit**2 + sd**2)
        return {"z": [float(v) for v in z], "prediction": [float(v) for v in mean], "chi2": r.fit.chi2_min,
                "dof": r.fit.dof, "p_value": _num(r.fit.p_value), "rejected": r.fit.rejected,
                "discrepancy_tau": r.fit.tau,
                "reason": diagnosis.MISSPECIFIED if r.fit.rejected else None}

    def moved_measurements(name):
        """Indices of the measurements the candidate moves over its range by more than
        ``min_noise_units`` of their combined noise (`post.diagnosis.moves`)."""
        moved = diagnosis.moves(per_candidate[name]["surrogates"], u_fit, per_candidate[name]["design"],
                                thresholds.min_noise_units)
        return [int(ms[i].index) for i in np.flatnonzero(moved)]

    # 6. what to measure next: the two leading candidates' predictions at the proposed conditions,
    # whose design runs are made for those two alone (a proposed heap costs a design)
    for name in compared_candidates(decision):
        pc = per_candidate[name]
        _, prop_samples = candidate_design(campaign, tables, e, exts[name], [], seeds, heap_seeds, runs,
                                           proposals=proposals)
        failed = proposal_failures(pc["design"], prop_samples, proposals)
        dropped += [{"setting": s.label, "candidate": name, **why} for s, why in failed.items()]
        # a proposal whose runs failed at some design point has no surrogate for this candidate
        pc["proposal_surrogates"] = [
            None if s in failed else design_surrogates(pc["design"], prop_samples, [(s, o)], pc["unchanged_settings"])[0]
            for s, o in prop_items]
    next_m = choose_next_measurement(decision, by_name, per_candidate, prop_items, dropped,
                                     table["measurement_noise"], dscale["heap_proposals"], thresholds.min_noise_units)

    def measurement_rows(zs):
        return [{"index": m.index, "study": m.study, "observable": m.observable, "conditions": m.conditions,
                 "measured": float(y[i]), "uncertainty": float(u[i]), "simulated": float(base.sim_mean[i]),
                 "simulated_sd": float(base.sim_sd[i]), "z": float(zs[i])} for i, m in enumerate(ms)]

    named = decision.named_cause
    gain_src = by_name[leading].heldout if leading else None
    verdicts = {v.name: v for v in decision.verdicts}
    out = {
        "dataset": data.dataset, "source": data.source, "scale": scale,
        "named_cause": named, "reason": decision.reason,
        "parameter": ({"name": named, "unit": measured.CANDIDATES[named].unit,
                       "value": by_name[named].fit.best,
                       "ci95": [by_name[named].fit.low, by_name[named].fit.high],
                       "interval_kind": by_name[named].fit.kind} if named_candidate else None),
        "baseline": {"measurements": measurement_rows(base.z), "chi2": base.chi2, "dof": base.dof,
                     "p_value": base.p_value,
                     # the decision's gate: against the size-corrected measurements where a series ran
                     "chi2_fitted_data": base_fit.chi2, "p_value_fitted_data": base_fit.p_value,
                     "flagged": [{"index": int(ms[d.index].index), "observable": ms[d.index].observable,
                                  "conditions": ms[d.index].conditions, "difference": d.difference, "z": d.z,
                                  "sign": d.sign} for d in base.flagged]},
        "extended": ({"candidate": leading, **fitted_residuals(leading)} if leading else None),
        "gain": ({"candidate": leading, "heldout_rmse_before": _num(gain_src.rmse_baseline),
                  "heldout_rmse_after": _num(gain_src.rmse_fitted), "ratio": _num(gain_src.gain),
                  "heldout_z_before": [_num(v) for v in gain_src.z_baseline],
                  "heldout_z_after": [_num(v) for v in gain_src.z_fitted]}
                 if gain_src else None),
        "evidence": {r.name: evidence_record(r, verdicts[r.name], per_candidate[r.name],
                                             f"; heaps: {len(heap_seeds)} seed(s) per spaced point, "
                                             f"{len(seeds)} at the baseline",
                                             fitted_residuals(r.name)["chi2"], moved_measurements(r.name))
                     for r in results},
        "candidates_tried": list(exts),
        "size_check": size_check,
        # the measured heaps hold as many grains as the simulated ones: heap size can move nothing
        "heap_size_as_simulated": bool(same_size and heap_settings),
        "size_series": ({k: v for k, v in size_series.items() if k not in ("y_corrected", "u_corrected")}
                        if size_series else None),
        "measurements_fitted": {"values": [float(v) for v in y_fit], "uncertainties": [float(v) for v in u_fit],
                                "what": ("the measurements moved to the diagnosis's heap size (size series)"
                                         if size_series and size_series["applied"] else "the measurements as given")},
        "runner_up": decision.runner_up, "log10_margin": _num(decision.log10_margin),
        "next_measurement": next_m,
        # proposed conditions a candidate's design could not simulate (left out of its ranking)
        "proposals_failed": dropped,
        "n_dem_runs": campaign.new_runs,
        "n_runs_used": len(campaign.results),
        "seeds": seeds, "design_points": dscale["design_points"], "design_heap_seeds": len(heap_seeds),
        "particles": dscale["particles"], "heap_amount": dscale["heap_amount"],
        "thresholds": {k: getattr(thresholds, k) for k in thresholds.__dataclass_fields__},
    }
    outdir.mkdir(parents=True, exist_ok=True)
    if figures:
        plot_residuals(out, outdir / "residuals.png")
        plot_candidates(results, per_candidate, base, outdir / "candidates.png")   # with none tried, it says so
        plot_surrogates(results, per_candidate, out, outdir / "surrogates.png")
        plot_heldout(out, outdir / "heldout.png")
        plot_proposals(out, outdir / "proposals.png")
    (outdir / "report.md").write_text(report(out))
    write_json(out, outdir / "diagnosis.json")   # last: its presence means the diagnosis is complete
    return out


def size_check_shift(campaign: Campaign, tables: dict, e: dict, heap_settings: list[Setting], seeds: list[int],
                     runs: Path, settings_of: list, ms, y: np.ndarray, u: np.ndarray, base, base_samples: dict,
                     n_large: int, thresholds) -> dict:
    """The baseline's heap measurements again with heaps of ``n_large`` particles (the scale's
    ``size_check_particles``, where no size series is set): per measurement the shift between the
    two sizes and its significance (`post.finite_size.shift_between`), the baseline's chi-square
    with the large heaps, and whether the misfit is a size artefact (`post.diagnosis.size_artefact`)."""
    large_tables = _at_particles(tables, n_large)
    large = _samples(campaign, large_tables, e, heap_settings, seeds, runs, f"size check, {n_large} particles")
    samples_large = [observable_values(large if s.kind == "heap" else base_samples, s, m.observable)
                     for s, m in zip(settings_of, ms)]
    base_large = diagnosis.residuals(y, u, samples_large, flag_z=thresholds.flag_z)
    rows = []
    for i, (s, m) in enumerate(zip(settings_of, ms)):
        if s.kind != "heap":
            continue
        a, b = observable_values(base_samples, s, m.observable), observable_values(large, s, m.observable)
        diff, se, significant = finite_size.shift_between(a, b)
        rows.append({"index": m.index, "observable": m.observable, "conditions": m.conditions,
                     "simulated": float(a.mean()), "simulated_large": float(b.mean()), "shift": diff,
                     "shift_se": se, "shift_significant": significant,
                     "z": float(base.z[i]), "z_large": float(base_large.z[i])})
    return {"particles": tables["scale"]["diagnosis"]["particles"], "particles_large": n_large, "measurements": rows,
            "chi2_large": base_large.chi2, "p_value_large": base_large.p_value,
            "artefact": diagnosis.size_artefact(base.p_value, base_large.p_value, rows, thresholds.discrepancy_p)}


#: The named cause when the baseline fits once its heaps are as large as the measured ones.
FINITE_HEAP_SIZE = "finite_heap_size"


def heap_size_is_simulated(dscale: dict, heap_particles: int | None) -> bool:
    """Whether the measured heaps' stated grain count is the diagnosis's own heap size: then the
    heap-size shift to them is zero by construction (`post.finite_size`: m(N) - m(N) = 0), and
    neither the size series nor the size check is run (a synthetic dataset of the diagnosis's own
    scale states its heaps' size so)."""
    return heap_particles is not None and int(heap_particles) == int(dscale["particles"])


def series_seeds(dscale: dict, particles: int) -> list[int]:
    """The seeds of the size series' heaps of ``particles``: the baseline's at the diagnosis's own
    size (they are its heaps), the scale's ``size_series_seeds`` at the others (null: the baseline's)."""
    seeds = list(range(dscale["seeds"]))
    chosen = dscale.get("size_series_seeds")
    return seeds if particles == dscale["particles"] or chosen is None else [int(k) for k in chosen]


def size_series_correction(campaign: Campaign, tables: dict, e: dict, heap_settings: list[Setting], seeds: list[int],
                           runs: Path, settings_of: list, ms, y: np.ndarray, u: np.ndarray, base, base_samples: dict,
                           heap_particles, thresholds) -> dict:
    """The baseline's heaps at every size of the scale's ``diagnosis.size_series``, each heap
    measurement's simulated value extrapolated (`post.finite_size`) to the measured heaps' size
    (``heap_particles``; None: far larger than its grains), the measurements moved by the shift
    from the diagnosis's size to it (what heaps of the diagnosis's size would show: the candidates
    are simulated at that size) with the shift's uncertainty added, and the verdict whether heap
    size alone explains the misfit. Each measurement's row says how much of the baseline's gap the
    size explains (``share``: shift / gap, with its se)."""
    dscale = tables["scale"]["diagnosis"]
    n_diag = dscale["particles"]
    sizes = sorted(set(dscale["size_series"]) | {n_diag})
    samples = {n: (_samples(campaign, _at_particles(tables, n), e, heap_settings, series_seeds(dscale, n), runs,
                            f"size series, {n} particles") if n != n_diag else base_samples) for n in sizes}
    series_of = [None if s.kind != "heap" else
                 ([n for n in sizes for _ in observable_values(samples[n], s, m.observable)],
                  [v for n in sizes for v in observable_values(samples[n], s, m.observable)])
                 for s, m in zip(settings_of, ms)]
    base_values = [observable_values(base_samples, s, m.observable) for s, m in zip(settings_of, ms)]
    c = finite_size.size_correction(
        y, u, base.sim_mean, series_of, n_diag, heap_particles, base.p_value,
        lambda yc, uc: diagnosis.residuals(yc, uc, base_values, flag_z=thresholds.flag_z).p_value,
        thresholds.discrepancy_p, thresholds.max_extrapolation_spans)
    verdict, spans, y_c, u_c = c.verdict, c.verdict.spans_beyond, c.y, c.u
    corrected = diagnosis.residuals(c.y_moved, c.u_moved, base_values, flag_z=thresholds.flag_z)
    rows = [{"index": ms[r["i"]].index, "observable": ms[r["i"]].observable, "conditions": ms[r["i"]].conditions,
             **{k: v for k, v in r.items() if k != "i"}, "lack_of_fit_p": _num(r["lack_of_fit_p"])} for r in c.rows]
    needed = (None if verdict.supported else
              f"the measured heaps' size lies {spans:.2f} spans of the series beyond it (at most "
              f"{thresholds.max_extrapolation_spans:g}): state their grain count (heap_particles), or simulate "
              "the baseline's heaps nearer to it (diagnosis.size_series)")
    return {"particles": n_diag, "sizes": sizes, "target_particles": heap_particles,
            "target": ("the measured heaps' stated size" if heap_particles else
                       "not stated: a heap far larger than its grains (N^-1/3 -> 0)"),
            "form": "m(N) = m_inf + b N^(-1/3), least squares over every heap (post.finite_size)",
            "measurements": rows, "chi2_corrected": corrected.chi2, "p_value_corrected": corrected.p_value,
            "moved": verdict.moved, "artefact": verdict.artefact, "spans_beyond": verdict.spans_beyond,
            "supported": verdict.supported, "unseparated": verdict.unseparated, "needed": needed,
            "applied": verdict.supported,
            "y_corrected": [float(v) for v in y_c], "u_corrected": [float(v) for v in u_c]}


# --------------------------------------------------------------------------- command line


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.diagnosis_study", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("synthesize", "diagnose", "power", "plan"):
        p = sub.add_parser(name)
        p.add_argument("--root", default=".")
        p.add_argument("--scale", default="default")
        p.add_argument("--restitution", nargs="+", required=True, help="restitution calibration CSVs")
        p.add_argument("--runs", required=True, help="run cache directory (shared by every dataset)")
        if name == "plan":
            p.add_argument("--measured", required=True)
            p.add_argument("--candidates", nargs="*", default=None)
            p.add_argument("--run", nargs="+", metavar="STAGE", default=None,
                           help="run the uncached runs of these stages (a candidate's name, baseline, "
                                "'size series'), the largest heaps first")
            p.add_argument("--workers", type=int, default=1, help="simulations at a time, with --run")
            p.add_argument("--max-particles", type=int, default=None, help="with --run: heaps of at most this many")
            continue
        p.add_argument("--workers", type=int, default=1, help="simulations at a time (each of the scale's ranks)")
        p.add_argument("--cached-only", action="store_true",
                       help="run no simulation: recompute from the run cache, refusing if a run is missing")
        if name in ("diagnose", "power"):
            p.add_argument("--design-heap-seeds", type=int, default=None,
                           help="heaps per spaced design point (default: the scale's diagnosis.design_heap_seeds)")
        if name == "synthesize":
            p.add_argument("--truth", required=True)
            p.add_argument("--out", required=True, help="measured-data YAML to write")
        elif name == "power":
            p.add_argument("--planted", nargs="+", required=True, metavar="CANDIDATE=V1,V2",
                           help="candidates and magnitudes, e.g. speed_dependent_restitution=0.02,0.05")
            p.add_argument("--seeds", type=int, default=5, help="truth seeds per magnitude")
            p.add_argument("--null-seeds", type=int, default=10, help="truth seeds of the null (no extension)")
            p.add_argument("--observables", nargs="+", default=list(measured.DEFAULT_TRUTH_OBSERVABLES))
            p.add_argument("--drop-heights", nargs="+", type=float, default=None, help="mm (default: the truth default)")
            p.add_argument("--rubber-fractions", nargs="+", type=float, default=None,
                           help="heap compositions, rubber volume fractions (default: the truth default)")
            p.add_argument("--candidates", nargs="+", default=None,
                           help="candidates each dataset is diagnosed against (default all)")
            p.add_argument("--out", required=True, help="output directory")
        else:
            p.add_argument("--measured", required=True)
            p.add_argument("--candidates", nargs="*", default=None,
                           help="a subset of decks/extensions.yaml (default all; none given: the baseline alone)")
            p.add_argument("--heap-proposals", nargs="+", type=float, default=None, metavar="RUBBER_FRACTION",
                           help="propose heaps of these rubber fractions (their designs run for the two "
                                "compared candidates only), in place of the scale's heap_proposals")
            p.add_argument("--out", required=True, help="output directory")
    cmp = sub.add_parser("compare-designs", help="paired comparison of designs on the same synthetic datasets")
    cmp.add_argument("--design", nargs="+", action="append", required=True, metavar="LABEL=DIR",
                     help="a design's label and the power runs' output directories (repeat per design)")
    cmp.add_argument("--reference", required=True, help="the label compared against")
    cmp.add_argument("--margin", type=float, default=0.10, help="equivalence margin of a share")
    cmp.add_argument("--out", required=True, help="CSV to write (and beside it a figure, .png)")
    versus = sub.add_parser("compare-power", help="a DEM power table's rates against the emulator's (Fisher exact)")
    versus.add_argument("--dem", required=True, help="the DEM power run's power.csv")
    versus.add_argument("--emulated", required=True, help="post.power_emulator's CSV over the same magnitudes")
    versus.add_argument("--out", required=True, help="CSV to write")
    tr = sub.add_parser("truth-runs", help="the runs of truth files of one truth: per measurement mean and seed sd")
    tr.add_argument("--root", default=".")
    tr.add_argument("--scale", default="default")
    tr.add_argument("--restitution", nargs="+", required=True, help="restitution calibration CSVs")
    tr.add_argument("--runs", required=True, help="run cache directory")
    tr.add_argument("--truth", nargs="+", required=True, help="truth files (one extension and value)")
    tr.add_argument("--out", required=True, help="CSV to write")
    dr = sub.add_parser("design-runs", help="heaps of a candidate at given values with the design's heap seeds")
    dr.add_argument("--root", default=".")
    dr.add_argument("--scale", default="default")
    dr.add_argument("--restitution", nargs="+", required=True, help="restitution calibration CSVs")
    dr.add_argument("--runs", required=True, help="run cache directory")
    dr.add_argument("--candidate", required=True)
    dr.add_argument("--values", nargs="+", type=float, required=True)
    dr.add_argument("--rubber-fractions", nargs="+", type=float, required=True)
    dr.add_argument("--seeds", nargs="+", type=int, default=None,
                    help="heap seeds (default: the design's, 0 .. design_heap_seeds - 1)")
    dr.add_argument("--workers", type=int, default=1)
    dr.add_argument("--cached-only", action="store_true")
    dr.add_argument("--out", required=True, help="CSV to write")
    table = sub.add_parser("power-table", help="power.csv and power.png again from a power run's power_runs.csv")
    table.add_argument("--out", required=True, help="the power run's output directory")
    table.add_argument("--root", default=".")
    table.add_argument("--scale", default=None, help="the power run's scale: its candidates' baselines in the figure")
    args = parser.parse_args(argv)
    if args.command == "compare-designs":
        import pandas as pd

        from post.io import write_csv
        by_design = {}
        for group in args.design:
            label, _, first = group[0].partition("=")
            frames = []
            for d in [first, *group[1:]]:
                path = Path(d) / "power_runs.csv"
                if not path.exists():
                    return cli.fail(f"{path}: no such file (run `power` first)")
                frames.append(pd.read_csv(path).assign(set=Path(d).name))
            by_design[label] = pd.concat(frames, ignore_index=True)
        if args.reference not in by_design:
            return cli.fail(f"--reference {args.reference!r} is none of the designs ({', '.join(by_design)})")
        try:
            table = compare_designs(by_design, args.reference, args.margin)
        except ValueError as err:
            return cli.fail(str(err))
        write_csv(table, Path(args.out))
        plot_design_comparison(by_design, Path(args.out).with_suffix(".png"))
        print(table.to_string(index=False))
        return 0
    if args.command == "compare-power":
        import pandas as pd

        from post.io import write_csv
        frames = {}
        for what, path in (("--dem", args.dem), ("--emulated", args.emulated)):
            if not Path(path).exists():
                return cli.fail(f"{what} {path}: no such file")
            frames[what] = pd.read_csv(path)
        try:
            table = compare_power(frames["--emulated"], frames["--dem"])
        except ValueError as err:
            return cli.fail(f"{args.dem}: {err}")
        write_csv(table, Path(args.out))
        print(table.to_string(index=False))
        return 0
    if args.command == "truth-runs":
        import pandas as pd

        from post.io import write_csv
        try:
            rows = truth_runs(Path(args.root), args.scale, [Path(t) for t in args.truth], args.restitution,
                              Path(args.runs))
        except (ValueError, MissingRuns, config.TableError) as err:
            return cli.fail(str(err))
        write_csv(pd.DataFrame(rows), Path(args.out))
        print(pd.DataFrame(rows).to_string(index=False))
        return 0
    if args.command == "design-runs":
        import pandas as pd

        from post.io import write_csv
        dscale = config.load_tables(Path(args.root), args.scale)["scale"].get("diagnosis", {})
        seeds = args.seeds if args.seeds is not None else list(range(dscale.get("design_heap_seeds", 0)))
        campaign = Campaign(args.workers, cached_only=args.cached_only)
        try:
            rows = design_runs(Path(args.root), args.scale, args.candidate, args.values, args.rubber_fractions, seeds,
                               args.restitution, Path(args.runs), campaign)
        except (ValueError, MissingRuns, config.TableError, DegenerateRun, LiggghtsError) as err:
            return cli.fail(str(err))
        frame = pd.DataFrame(rows)
        frame = frame[[c for c in frame.columns if c != "failure"] + ["failure"]]   # observables first
        write_csv(frame, Path(args.out))
        print(frame.to_string(index=False))
        print(f"{campaign.new_runs} new runs; keep them: python -m post.bank add --runs {args.runs}")
        return 0
    if args.command == "power-table":
        import pandas as pd

        from post.io import write_csv
        runs_csv = Path(args.out) / "power_runs.csv"
        if not runs_csv.exists():
            return cli.fail(f"{runs_csv}: no such file (run `power` first)")
        summary = power_summary(pd.read_csv(runs_csv))
        write_csv(summary, Path(args.out) / "power.csv")
        plot_power(summary, Path(args.out) / "power.png",
                   _baselines(Path(args.root), args.scale) if args.scale else None)
        print(summary.to_string(index=False))
        return 0
    root = Path(args.root)
    try:
        if args.command == "plan":
            import pandas as pd

            tables = config.load_tables(root, args.scale)
            e = restitution_of(args.restitution, tables["repose"]["heap"]["restitution_mapping"])
            p = plan(root, args.scale, Path(args.measured), e, Path(args.runs), args.candidates)
            if args.run:
                made = run_planned(p["runs"], args.run, args.workers, args.max_particles)
                print(f"{made} runs made; keep them: python -m post.bank add --runs {args.runs}")
                return 0
            df = pd.DataFrame(p["runs"]).drop(columns=["job"])
            df["particles"] = df["particles"].fillna(0).astype(int)
            table = df.groupby(["stage", "kind", "particles"], sort=False).agg(runs=("cached", "size"),
                                                                               cached=("cached", "sum"))
            print(f"{p['dataset']} at scale {p['scale']}, candidates {', '.join(p['candidates']) or 'none'}:")
            print(table.to_string())
            totals = df.groupby(["kind", "particles"]).agg(runs=("cached", "size"), cached=("cached", "sum"))
            print("\ntotal distinct runs:\n" + totals.to_string())
            try:
                cost = project_core_seconds(p["runs"])
            except ValueError as err:
                print(f"\ncost: {err}")
                return 0
            print(f"\nheap cost: {cost['n_measured']} heaps measured, {cost['measured_s'] / 3600:.2f} core-hours; "
                  f"{cost['n_projected']} to run, {cost['projected_s'] / 3600:.2f} core-hours projected "
                  f"(drops not counted: about a second each)")
            for cls, m in cost["model"].items():
                med, lo, hi = m["per_particle"]
                form = (f"core-s ~ N^{m['exponent']:.2f}, fitted to {m['n']} heaps of {len(m['sizes'])} sizes"
                        if len(m["sizes"]) >= 2 else f"per particle: {m['n']} heaps of one size")
                print(f"  {cls}: {form} ({1e3 * med:.1f} core-ms per particle, median; {1e3 * lo:.1f}-{1e3 * hi:.1f})")
            print(f"  on 2 cores: {(cost['measured_s'] + cost['projected_s']) / 7200:.2f} hours for every heap, "
                  f"{cost['projected_s'] / 7200:.2f} for those to run")
            return 0
        if args.command == "power":
            planted = {}
            for item in args.planted:
                cand, _, values = item.partition("=")
                planted[cand] = [float(v) for v in values.split(",")]
            conditions = {name: values for name, values in (("drop_height", args.drop_heights),
                                                             ("rubber_fraction", args.rubber_fractions)) if values}
            _, summary = power(root, args.scale, args.restitution, Path(args.runs), Path(args.out), planted,
                               list(range(args.seeds)), list(range(args.null_seeds)), args.observables, conditions,
                               args.workers, candidates=args.candidates, cached_only=args.cached_only,
                               design_heap_seeds=args.design_heap_seeds)
            print(summary.to_string(index=False))
        elif args.command == "synthesize":
            synthesize(root, args.scale, Path(args.truth), args.restitution, Path(args.runs), Path(args.out),
                       args.workers, args.cached_only)
        else:
            d = diagnose(root, args.scale, Path(args.measured), args.restitution, Path(args.runs), Path(args.out),
                         args.workers, candidates=args.candidates, cached_only=args.cached_only,
                         design_heap_seeds=args.design_heap_seeds, heap_proposals=args.heap_proposals)
            print(f"{d['dataset']}: named cause {d['named_cause']} ({d['reason']}); {d['n_dem_runs']} new DEM runs")
    except (config.TableError, DegenerateRun, LiggghtsError, MissingRuns) as err:
        return cli.fail(str(err))
    return 0


if __name__ == "__main__":
    sys.exit(main())
