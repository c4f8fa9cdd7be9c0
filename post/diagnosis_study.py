"""Measured-data diagnosis, the DEM side: simulate every measured condition, synthesize planted data,
diagnose a dataset (rules in ``rules/diagnosis.smk``; statistics in `post.diagnosis`).

    python -m post.diagnosis_study synthesize --scale S --truth FILE --restitution CSV... --runs DIR --out YAML
    python -m post.diagnosis_study diagnose   --scale S --measured FILE --restitution CSV... --runs DIR --out DIR

Settings. A measurement's conditions choose what is simulated: a restitution measurement (material,
drop_height) is one bead drop (decks/restitution.yaml's drop test with that bead and release
height); a repose or segregation measurement (rubber_fraction) is one funnel heap of that
composition by volume (decks/repose.yaml's procedure, the scale's ``diagnosis.particles``), measured
by the laboratory's operators (`post.measured.OBSERVABLES`): one heap serves every observable at its
rubber fraction. The baseline is the studies' model: decks/materials.yaml, the calibrated
restitution of the restitution study, the tables' rolling friction.

Seeds. A heap's seed sets its packing (`post.heap.case_seeds`). A bead drop has no randomness of its
own; its seed draws the release height from the measured release height's uncertainty
(decks/measured/restitution.yaml ``drop_height_mm.uncertainty``), the one uncertain input of the
drop, so that n drops give a spread that is the propagated release uncertainty (a drop simulated
at exactly 340 mm n times would have none, and no surrogate could be weighted). The diagnosis
uses seeds 0 .. n-1; a synthetic dataset uses seeds from ``SYNTHETIC_SEED_BASE`` on, never one of
them.

Runs are cached by their deck's content: a run's directory under ``--runs`` is named by the SHA-256
of its template context and template text, and a run that finished there is reused. A candidate
that does not act on a setting (rubber density on a pure sand heap) renders the baseline's deck and
costs nothing; a second dataset against the same candidates runs only what it adds. The report
states the new runs of each call (``n_dem_runs``).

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
import hashlib
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy import stats

from post import (bank, cli, config, diagnosis, dumps, extensions, finite_size, heap, measured, repose, restitution,
                  segregation)
from post import stats as stats_module
from post.io import write_json
from post.liggghts import LiggghtsError
from post.plotting import pyplot
from post.repose_study import restitution_of

__all__ = ["SYNTHETIC_SEED_BASE", "Setting", "setting_of", "prepare", "execute", "Campaign", "synthesize",
           "diagnose", "main"]

#: Seeds of synthetic datasets start here (the diagnosis's own seeds are 0 .. n-1).
SYNTHETIC_SEED_BASE = 1_000_000
RUBBER = "rubber"
#: Unit a synthetic measurement is written in, and its factor from the base unit.
WRITTEN_UNITS = {"length": ("mm", 1e3), "angle": ("deg", 1.0), "fraction": ("fraction", 1.0), "coefficient": ("1", 1.0)}
HEAP_OBSERVABLES = {
    "angle_lab": "angle_lab_deg", "angle_slicing": "angle_slicing_deg", "angle_conefit": "angle_conefit_deg",
}


#: The reason of a discrepant baseline diagnosed against no candidate (``--candidates`` with none).
NO_CANDIDATE_TRIED = "discrepancy; no candidate tried"


class DegenerateRun(ValueError):
    """A simulated heap gives no number for an observable (no slope, no core): refused, never averaged."""


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True, order=True)
class Setting:
    """What one simulation is: a drop (``material``, ``drop_height_mm``) or a heap (``rubber_fraction``)."""

    kind: str
    material: str = ""
    drop_height_mm: float = 0.0
    rubber_fraction: float = 0.0

    @property
    def label(self) -> str:
        if self.kind == "drop":
            return f"drop {self.material} {self.drop_height_mm:g} mm"
        return f"heap rubber_fraction {self.rubber_fraction:g}"


def setting_of(study: str, conditions: dict) -> Setting:
    """The simulation a measurement at ``conditions`` of ``study`` needs."""
    if study == "restitution":
        return Setting("drop", material=conditions["material"], drop_height_mm=float(conditions["drop_height"]))
    return Setting("heap", rubber_fraction=float(conditions["rubber_fraction"]))


def observables_of(setting: Setting, sand: str) -> tuple[str, ...]:
    """Observables a setting's simulation gives."""
    if setting.kind == "drop":
        return ("rebound_height",)
    out = ("angle_lab", "angle_slicing", "angle_conefit", "heap_height", "base_radius")
    if 0.0 < setting.rubber_fraction < 1.0:
        out += ("sand_fraction_inner", "sand_fraction_outer", "Cs")
    return out


# --------------------------------------------------------------------------- runs


@dataclass(frozen=True)
class Job:
    """One simulation, ready to run: ``key`` the SHA-256 of its deck's content."""

    kind: str
    key: str
    workdir: str
    payload: dict


def _template_text(*names: str) -> str:
    root = Path(__file__).resolve().parent.parent / "templates"
    return "".join((root / n).read_text() for n in names)


def _key(kind: str, content: dict, templates: tuple[str, ...]) -> str:
    text = json.dumps(content, sort_keys=True, default=float) + _template_text(*templates)
    return hashlib.sha256(f"{kind}\n{text}".encode()).hexdigest()


def _speed_factor(tables: dict, speed: float) -> float:
    """e(v) / e_cal of the restitution_speed_exponent feature (1 at the baseline)."""
    p = tables.get("model_features", {}).get("restitution_speed_exponent", 0.0)
    if p == 0.0:
        return 1.0
    drop = tables["restitution"]["drop_test"]
    v_cal = math.sqrt(2.0 * drop["gravity"] * (drop["drop_height"] - drop["bead_radius"]))
    return (speed / v_cal) ** -p


def _checked_restitution(e: float, what: str) -> float:
    if not 0.05 < e <= 1.0:
        raise ValueError(f"{what}: restitution {e:.4g} outside LIGGGHTS's (0.05, 1]: the candidate's range "
                         "reaches beyond what the contact model accepts (decks/extensions.yaml)")
    return e


def drop_job(tables: dict, restitution_e: dict, setting: Setting, seed: int, runs_root: Path) -> Job:
    """A bead drop of ``setting`` with seed ``seed`` (the release height drawn from its uncertainty)."""
    drop = dict(tables["restitution"]["drop_test"])
    mats = tables["materials"]["materials"]
    u_h = tables["measured_restitution"]["drop_height_mm"]["uncertainty"] * 1e-3
    names = sorted(mats)
    rng = np.random.default_rng([seed, int(round(setting.drop_height_mm * 1000)), names.index(setting.material)])
    drop["drop_height"] = setting.drop_height_mm * 1e-3 + u_h * float(rng.standard_normal())
    speed = math.sqrt(2.0 * drop["gravity"] * (drop["drop_height"] - drop["bead_radius"]))
    e = _checked_restitution(restitution_e[setting.material] * _speed_factor(tables, speed), setting.label)
    contact = drop["contact"]
    bead, base = dict(mats[setting.material]), mats["wall"]
    if not contact.get("cohesion"):
        # a drop deck without a cohesion model: a cohesion value would only change the deck's text
        bead.pop("cohesion_energy_density", None)
    context = restitution.drop_context(bead, base, e, drop, contact)
    key = _key("drop", context, ("drop.in.j2", "_contact.j2"))
    payload = {"bead": bead, "base": base, "e": e, "drop": drop, "contact": contact, "label": setting.label,
               "seed": seed}
    return Job("drop", key, str(runs_root / "drops" / key[:16]), payload)


def funnel_for(repose_table: dict, particles: int) -> dict:
    """The funnel of a heap of ``particles`` (of the studies' size set): decks/repose.yaml's, or, beyond
    its ``funnel_capacity_particles``, with the top cone extended to hold the larger load
    (`post.funnel.extended_to_hold`). Up to the capacity the very same mapping (the same deck)."""
    cap = repose_table.get("funnel_capacity_particles")
    if cap is None or particles <= cap:
        return repose_table["funnel"]
    from post.funnel import extended_to_hold

    return extended_to_hold(repose_table["funnel"], particles / cap)


def heap_job(tables: dict, restitution_e: dict, setting: Setting, seed: int, runs_root: Path) -> Job:
    """A funnel heap of ``setting``'s composition with seed ``seed`` at the scale's diagnosis size."""
    rep, scale = tables["repose"], tables["scale"]["diagnosis"]
    sand = tables["segregation"]["sand_material"]
    f = setting.rubber_fraction
    composition = {m: v for m, v in ((sand, 1.0 - f), (RUBBER, f)) if v > 0}
    case = {"id": setting.label, "composition": composition}
    features = tables.get("model_features", {})
    speed = math.sqrt(2.0 * rep["heap"]["gravity"] * rep["funnel"]["outlet_height"])
    e = {m: _checked_restitution(restitution_e[m] * _speed_factor(tables, speed), setting.label)
         for m in composition}
    factor = features.get("particle_restitution_factor", 1.0)
    for m in composition:
        _checked_restitution(e[m] * factor, f"{setting.label}, particle-particle")
    # the scale's particle count is of the studies' size set; a candidate that changes the sizes
    # keeps either that heap's solid volume (the laboratory's one funnel load) or its count
    amount = {"solid_volume": tables.get("studies_particle_diameters", rep["heap"]["particle_diameters"]),
              "particle_count": None}[scale["heap_amount"]]
    geometry = funnel_for(rep, scale["particles"])
    context = heap.heap_context(case, rep["heap"], geometry, tables["materials"], e, scale["particles"], seed,
                                ranks=scale["ranks"],
                                diameter_scale={RUBBER: features.get("rubber_diameter_scale", 1.0)},
                                particle_restitution_factor=factor, solid_volume_of=amount)
    key = _key("heap", {"context": context, "funnel": geometry}, ("heap.in.j2", "_contact.j2"))
    payload = {"context": context, "funnel": geometry, "min_insert_fraction": rep["heap"]["min_insert_fraction"],
               "sand": sand, "composition": composition, "cut_fraction": tables["segregation"]["cut_fraction"],
               "disagreement_deg": rep["analysis"]["disagreement_deg"], "label": setting.label, "seed": seed}
    return Job("heap", key, str(runs_root / "heaps" / key[:16]), payload)


def prepare(tables: dict, restitution_e: dict, setting: Setting, seed: int, runs_root: Path) -> Job:
    """The job of one setting and seed under ``tables`` (an extension applied or not)."""
    return (drop_job if setting.kind == "drop" else heap_job)(tables, restitution_e, setting, seed, Path(runs_root))


def _measure_heap(workdir: Path, payload: dict) -> dict:
    positions, radii, types = dumps.read_dump(workdir / "final.vtk")
    return measure_heap_state(positions, radii, types, payload, f"{payload['label']} seed {payload['seed']} ({workdir})")


def measure_heap_state(positions: np.ndarray, radii: np.ndarray, types: np.ndarray, payload: dict, where: str) -> dict:
    """A settled heap's observables (base units) from its particles: ``positions`` (N, 3) m,
    ``radii`` (N,) m, ``types`` (N,) LIGGGHTS types (1-based, in the order of the payload's
    ``context["types"]``); the payload's ``disagreement_deg``, ``cut_fraction``, ``composition`` and
    ``sand`` say how it is read. Raises `DegenerateRun` (naming ``where``) for a heap without a
    slope or a core."""
    result = repose.measure_repose(positions, radii, disagreement_threshold_deg=payload["disagreement_deg"])
    if result.no_slope:
        raise DegenerateRun(f"{where}: the heap has no slope ({result.no_slope_reason}); its angles are no "
                            "measurement: raise diagnosis.particles in the scale")
    d = result.to_dict()
    out = {"angle_lab": d["angle_lab_deg"], "angle_slicing": d["angle_slicing_deg"],
           "angle_conefit": d["angle_conefit_deg"], "heap_height": d["lab_height"],
           "base_radius": d["lab_diameter"] / 2.0}
    names = list(payload["composition"])
    if len(names) > 1:
        in_heap = repose.split_heap(positions, radii)
        # the deck's own type order (the context's), not a mapping's key order
        is_sand = types[in_heap] == payload["context"]["types"].index(payload["sand"]) + 1
        seg = segregation.analyse_heap(positions[in_heap], radii[in_heap], is_sand, cut_fraction=payload["cut_fraction"])
        plan = seg["plan_view"]
        out.update(sand_fraction_inner=plan["sand_fraction_inner"], sand_fraction_outer=plan["sand_fraction_outer"],
                   Cs=plan["Cs"])
    bad = [k for k, v in out.items() if v is None or not math.isfinite(v)]
    if bad:
        raise DegenerateRun(f"{where}: no value for {', '.join(bad)}")
    return out


def execute(job: Job) -> tuple[dict, bool]:
    """Run ``job`` unless its directory holds a finished run of the same deck; (observables, ran).

    Observables in base units (m, deg, 1). The result file is written last, atomically: a killed run
    leaves no result, and the next call runs it again.
    """
    workdir = Path(job.workdir)
    done = workdir / "observables.json"
    if done.exists():
        previous = json.loads(done.read_text())
        if previous.get("key") == job.key:
            if "bank" not in previous and (job.kind == "drop" or (workdir / "heap.json").exists()):
                # a run finished before runs carried their bank entry: add it (no new run)
                cost = _heap_cost(workdir) if job.kind == "heap" else {}
                previous["bank"] = bank.entry_of(job, previous["observables"], cost)
                tmp = workdir / ".observables.json.tmp"
                tmp.write_text(json.dumps(previous, indent=2))
                os.replace(tmp, done)
            return previous["observables"], False
    banked = bank.lookup(job)
    if banked is not None:   # run once, kept in the repository's run bank (post.bank)
        return banked, False
    workdir.mkdir(parents=True, exist_ok=True)
    p = job.payload
    if job.kind == "drop":
        result = restitution.simulate_drop(workdir, p["bead"], p["base"], p["e"], p["drop"], p["contact"])
        obs = {"rebound_height": result.rebound_height_m}
        cost = {"core_s": float(result.wall_time_s)}
    else:
        heap.run_heap(workdir, p["context"], p["funnel"], p["min_insert_fraction"])
        obs = _measure_heap(workdir, p)
        cost = _heap_cost(workdir)
    tmp = workdir / ".observables.json.tmp"
    # the bank's entry rides along: `python -m post.bank add --runs DIR` keeps it in the repository
    entry = bank.entry_of(job, obs, cost, bank.trajectory_of(workdir) if job.kind == "heap" else None)
    tmp.write_text(json.dumps({"key": job.key, "observables": obs, "bank": entry}, indent=2))
    os.replace(tmp, done)
    (workdir / FAILED).unlink(missing_ok=True)
    return obs, True


def _heap_cost(workdir: Path) -> dict:
    """A finished heap's cost from its heap.json: core-seconds (wall time x ranks), steps, particles."""
    h = json.loads((Path(workdir) / "heap.json").read_text())
    return {"core_s": float(h["wall_time_s"]) * int(h.get("ranks", 1)), "steps": h["steps"],
            "n_inserted": h["n_inserted"], "n_on_base": h["n_on_base"]}


#: A tolerated failure's record in its run directory (never ``observables.json``: it is no result).
FAILED = "failed.json"
#: What a proposed condition may end in without stopping the diagnosis: outcomes of the deck (the
#: same deck fails again). A killed run, a LIGGGHTS error or a time step beyond its limits still stops it.
TOLERATED_FAILURES = (heap.HeapFailure, DegenerateRun)


@dataclass(frozen=True)
class RunFailure:
    """A simulation that ran and failed as an outcome of its deck (`TOLERATED_FAILURES`)."""

    reason: str


def execute_or_failure(job: Job) -> tuple[dict | RunFailure, bool]:
    """`execute`, with a tolerated failure returned (and recorded in ``failed.json``) instead of raised.

    A recorded failure of the same deck is returned without running again; `execute` itself ignores
    it and runs the deck (a measured condition must not be skipped on a record).
    """
    failed = Path(job.workdir) / FAILED
    if failed.exists():
        previous = json.loads(failed.read_text())
        if previous.get("key") == job.key:
            return RunFailure(previous["reason"]), False
    try:
        return execute(job)
    except TOLERATED_FAILURES as exc:
        reason = str(exc).splitlines()[0]
        Path(job.workdir).mkdir(parents=True, exist_ok=True)
        tmp = Path(job.workdir) / ".failed.json.tmp"
        tmp.write_text(json.dumps({"key": job.key, "reason": reason, "error": type(exc).__name__}, indent=2))
        os.replace(tmp, failed)
        return RunFailure(reason), True


class MissingRuns(RuntimeError):
    """A cached-only diagnosis needs simulations that are not in the run cache."""


def is_cached(job: Job, failures_count: bool = False) -> bool:
    """Whether ``job``'s directory holds a finished run of the same deck (``failures_count``: or a
    recorded tolerated failure of it), or the run bank holds it (`post.bank`)."""
    names = ("observables.json", FAILED) if failures_count else ("observables.json",)
    return any((Path(job.workdir) / n).exists() and json.loads((Path(job.workdir) / n).read_text()).get("key") == job.key
               for n in names) or bank.lookup(job) is not None


class Campaign:
    """Runs jobs (deduplicated by deck, two at a time by default) and counts the new ones.

    ``cached_only``: run nothing; a stage that needs a run not in the cache raises `MissingRuns`
    (to recompute a diagnosis or a power table from its runs, e.g. beside other simulations).
    """

    def __init__(self, workers: int = 1, cached_only: bool = False):
        self.workers = max(1, int(workers))
        self.cached_only = cached_only
        self.results: dict[str, dict] = {}
        self.new_runs = 0

    def run(self, jobs: list[Job], what: str = "", tolerate: bool = False) -> list[dict | RunFailure]:
        """Each job's observables, in order. ``tolerate``: a run ending in a `TOLERATED_FAILURES`
        gives its `RunFailure` instead of stopping everything (for proposed conditions)."""
        # a strict call never takes a failure recorded by a tolerant one: it runs the deck and raises
        todo = {j.key: j for j in jobs
                if j.key not in self.results or (not tolerate and isinstance(self.results[j.key], RunFailure))}
        if todo:
            print(f"[diagnosis] {what}: {len(todo)} distinct runs ({len(jobs)} asked)", file=sys.stderr, flush=True)
        items = list(todo.values())
        if self.cached_only:
            missing = [j for j in items if not is_cached(j, failures_count=tolerate)]
            if missing:
                raise MissingRuns(f"{what}: {len(missing)} of {len(items)} runs are not in the cache (first: "
                                  f"{missing[0].kind} {missing[0].workdir}); run without --cached-only")
        runner = execute_or_failure if tolerate else execute
        if self.workers > 1 and len(items) > 1:
            with ProcessPoolExecutor(max_workers=min(self.workers, len(items))) as pool:
                outcomes = list(pool.map(runner, items))
        else:
            outcomes = [runner(j) for j in items]
        for j, (obs, ran) in zip(items, outcomes):
            self.results[j.key] = obs
            self.new_runs += int(ran)
        return [self.results[j.key] for j in jobs]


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


def _samples(campaign: Campaign, tables: dict, e: dict, settings: list[Setting], seeds: list[int], runs: Path,
             what: str, tolerate: bool = False) -> dict[Setting, list[dict | RunFailure]]:
    """Per setting, the observables of each seed (in seed order); ``tolerate``: `Campaign.run`'s."""
    jobs = [prepare(tables, e, s, k, runs) for s in settings for k in seeds]
    out = campaign.run(jobs, what, tolerate=tolerate)
    n = len(seeds)
    return {s: out[i * n:(i + 1) * n] for i, s in enumerate(settings)}


def _at_particles(tables: dict, particles: int) -> dict:
    """``tables`` with the diagnosis's heaps at ``particles`` (the size check's heaps)."""
    dscale = tables["scale"]["diagnosis"]
    return {**tables, "scale": {**tables["scale"], "diagnosis": {**dscale, "particles": particles}}}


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


# --------------------------------------------------------------------------- synthesize


def synthesize(root: Path, scale: str, truth_path: Path, restitution_csvs: list[str], runs: Path, out: Path,
               workers: int = 1, cached_only: bool = False) -> dict:
    """A measured-data file from a truth file: the baseline with the planted extension at its value.

    Each measured value is the mean of ``diagnosis.replicates`` simulations (seeds from
    SYNTHETIC_SEED_BASE + replicates x truth seed) plus Gaussian noise of the instrument's standard
    uncertainty (decks/diagnosis.yaml ``measurement_noise``); the recorded uncertainty is that of a
    measured mean of replicates, sqrt(noise**2 + s**2 / n), s the replicates' standard deviation.
    The truth's value reaches the file only through the values.
    """
    truth = measured.load_truth(truth_path, root)
    tables, exts, e = _setup(root, scale, restitution_csvs)
    table = _diagnosis_table(root)
    noise = table["measurement_noise"]
    if truth.extension is not None:
        if truth.extension not in exts:
            raise config.TableError(f"{truth_path}: field 'extension': {truth.extension!r} is not a candidate of "
                                    f"{root}/decks/extensions.yaml")
        tables = extensions.apply(tables, exts[truth.extension], truth.value)
    heap_particles = truth.particles or tables["scale"]["diagnosis"]["particles"]
    tables = _at_particles(tables, heap_particles)
    n = tables["scale"]["diagnosis"]["replicates"]
    seeds = [SYNTHETIC_SEED_BASE + n * truth.seed + k for k in range(n)]
    wanted = []   # (study, observable, conditions, setting)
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
    samples = _samples(Campaign(workers, cached_only), tables, e, settings, seeds, runs, f"synthesize {truth.dataset}")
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
           **({"heap_particles": heap_particles} if any(st.kind == "heap" for st in settings) else {}),
           "measurements": items}
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text("# Synthetic measured data (python -m post.diagnosis_study synthesize); the planted effect\n"
                   "# is known only to its truth file.\n" + yaml.safe_dump(doc, sort_keys=False))
    measured.load_measured(tmp, root)   # the file must pass the loader every dataset passes
    os.replace(tmp, out)
    return doc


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


def observable_values(samples: dict, setting, name: str) -> np.ndarray:
    """One observable's per-seed values of one setting from `_samples`' output."""
    return np.array([r[name] for r in samples[setting]], dtype=float)


def proposal_failures(design: diagnosis.Design, point_samples: list[dict], proposals: list[Setting]) -> dict:
    """The proposed conditions whose runs failed somewhere in a candidate's design: per setting, the
    design values where runs failed (``values``), how many of how many runs (``runs_failed``,
    ``runs``) and the first failure's ``reason``. Such a proposal has no surrogate over the range,
    so it is dropped from the ranking for that candidate (the diagnosis itself goes on)."""
    out = {}
    for s in proposals:
        per_point = [[r for r in ps[s] if isinstance(r, RunFailure)] for ps in point_samples]
        bad = [(float(x), f) for x, f in zip(design.points, per_point) if f]
        if bad:
            out[s] = {"values": [x for x, _ in bad], "runs_failed": sum(len(f) for _, f in bad),
                      "runs": sum(len(ps[s]) for ps in point_samples), "reason": bad[0][1][0].reason}
    return out


def _proposal_settings(tables: dict, table: dict, measured_settings: set[Setting]) -> list[Setting]:
    mats = [m for m, v in tables["materials"]["materials"].items() if "density" in v]
    heaps = tables["scale"]["diagnosis"]["heap_proposals"]
    out = [Setting("drop", material=m, drop_height_mm=float(h)) for m in sorted(mats)
           for h in table["proposals"]["drop_height"]]
    if heaps:
        out += [Setting("heap", rubber_fraction=float(f)) for f in table["proposals"]["rubber_fraction"]]
    return [s for s in out if s not in measured_settings]


#: What a proposed measurement would read: the laboratory's observables, as a dataset has them.
PROPOSED_OBSERVABLES = ("rebound_height", "angle_lab", "sand_fraction_inner", "sand_fraction_outer")


def proposal_items(tables: dict, table: dict, settings: list[Setting]) -> tuple[list[Setting], list[tuple]]:
    """The proposed settings (`_proposal_settings`) and their (setting, observable) items that have a
    stated measurement noise (decks/diagnosis.yaml), in order."""
    proposals = _proposal_settings(tables, table, set(settings))
    sand = tables["segregation"]["sand_material"]
    items = [(s, o) for s in proposals for o in observables_of(s, sand)
             if o in table["measurement_noise"] and o in PROPOSED_OBSERVABLES]
    return proposals, items


def diagnose(root: Path, scale: str, measured_path: Path, restitution_csvs: list[str], runs: Path, outdir: Path,
             workers: int = 1, figures: bool = True, candidates: list[str] | None = None,
             cached_only: bool = False, design_heap_seeds: int | None = None) -> dict:
    """Diagnose one measured-data file; writes diagnosis.json, report.md and (``figures``) the figures
    into ``outdir``. ``candidates``: a subset of decks/extensions.yaml (default all), e.g. to afford
    a large scale; the report names the candidates that were tried. ``design_heap_seeds``: heaps
    per spaced design point instead of the scale's (to compare designs on cached runs);
    ``cached_only``: run nothing (`Campaign`)."""
    data = measured.load_measured(measured_path, root)
    tables, exts, e = _setup(root, scale, restitution_csvs)
    # a subset; an empty one diagnoses the baseline (and size check) alone
    exts = select_candidates(exts, candidates, root)
    table = _diagnosis_table(root)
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
    series = dscale.get("size_series")
    size_series = None
    y_fit, u_fit = y, u
    if series and heap_settings:
        size_series = size_series_correction(campaign, tables, e, heap_settings, seeds, runs, settings_of, ms, y, u,
                                             base, base_samples, data.heap_particles, thresholds)
        y_fit, u_fit = np.array(size_series["y_corrected"]), np.array(size_series["u_corrected"])

    # 1b. finite heap size: the baseline's heap measurements again with the size check's heaps
    size_check = None
    n_large = None if series else dscale.get("size_check_particles")
    if n_large and heap_settings:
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
            diff = float(b.mean() - a.mean())
            se = math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
            rows.append({"index": m.index, "observable": m.observable, "conditions": m.conditions,
                         "simulated": float(a.mean()), "simulated_large": float(b.mean()), "shift": diff,
                         "shift_se": se, "shift_significant": bool(abs(diff) > 2.0 * se),
                         "z": float(base.z[i]), "z_large": float(base_large.z[i])})
        size_check = {"particles": dscale["particles"], "particles_large": n_large, "measurements": rows,
                      "chi2_large": base_large.chi2, "p_value_large": base_large.p_value,
                      "artefact": diagnosis.size_artefact(base.p_value, base_large.p_value, rows,
                                                          thresholds.discrepancy_p)}

    # 2-3. every candidate: design, surrogates, fit, evidence, cross-validated held-out prediction
    results, per_candidate, dropped = [], {}, []
    for name, ext in exts.items():
        design, point_samples = candidate_design(campaign, tables, e, ext, settings, seeds, heap_seeds, runs,
                                                 proposals=proposals)
        design_values = [[observable_values(ps, s, m.observable) for ps in point_samples]
                         for s, m in zip(settings_of, ms)]
        surrogates = [diagnosis.fit_surrogate(design.points, values, log_x=design.log) for values in design_values]
        correlation = diagnosis.pooled_correlation(design.points, design_values, surrogates, labels)
        results.append(diagnosis.assess_candidate(name, surrogates, y_fit, u_fit, labels, design, thresholds,
                                                  correlation=correlation.matrix))
        failed = proposal_failures(design, point_samples, proposals)
        for s, why in failed.items():
            dropped.append({"setting": s.label, "candidate": name, **why})
        # a proposal whose runs failed at some design point has no surrogate for this candidate
        prop_sur = [None if s in failed else
                    diagnosis.fit_surrogate(design.points, [observable_values(ps, s, o) for ps in point_samples],
                                            log_x=design.log)
                    for s, o in prop_items]
        per_candidate[name] = {"design": design, "surrogates": surrogates, "proposal_surrogates": prop_sur,
                               "design_values": design_values, "correlation": correlation}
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

    # 6. what to measure next: the two leading candidates' predictions at the proposed conditions
    next_m = None
    ranked = [v.name for v in decision.verdicts]
    if prop_items and ranked:
        # an untestable leading candidate: the measurement that would test it, against the baseline
        compared = ranked[:1] if decision.reason == diagnosis.NOT_TESTABLE else ranked[:2]
        # only the proposals every compared candidate could simulate over its whole design
        usable = [i for i in range(len(prop_items))
                  if all(per_candidate[n]["proposal_surrogates"][i] is not None for n in compared)]
        left_out = [d for d in dropped if d["candidate"] in compared]
        if not usable:
            next_m = {"between": compared + (["baseline"] if len(compared) < 2 else []), "resolves": False,
                      "reason": "every proposed condition failed to simulate in a compared candidate's design "
                                "(dropped)", "dropped": left_out}
        else:
            preds = {}
            for name in compared:
                sur = [per_candidate[name]["proposal_surrogates"][i] for i in usable]
                preds[name] = diagnosis.predictive(sur, by_name[name].fit)
            if len(preds) < 2:   # one candidate: separate it from the baseline (its surrogates there)
                sur = [per_candidate[ranked[0]]["proposal_surrogates"][i] for i in usable]
                at = [s.predict([per_candidate[ranked[0]]["design"].baseline]) for s in sur]
                preds["baseline"] = (np.array([m[0] for m, _ in at]), np.array([se[0] for _, se in at]))
            noise = [float(table["measurement_noise"][prop_items[i][1]]) for i in usable]
            pair, props = diagnosis.next_measurement(preds, usable, noise)
            best = props[0]
            s, o = prop_items[best.condition]
            resolves, why = proposal_verdict(best.separation, tables["scale"]["diagnosis"]["heap_proposals"],
                                             thresholds.min_noise_units)
            next_m = {"between": list(pair), "setting": s.label, "observable": o,
                      "separation_in_noise": best.separation, "resolves": resolves, "reason": why,
                      "predictions": {pair[0]: best.mean_a, pair[1]: best.mean_b},
                      # every simulated proposal, best first: both predictions (base units) and the noise
                      "ranking": [{"setting": prop_items[p.condition][0].label,
                                   "observable": prop_items[p.condition][1],
                                   "separation_in_noise": p.separation, "means": [p.mean_a, p.mean_b],
                                   "sds": [p.sd_a, p.sd_b], "noise": p.noise} for p in props],
                      "dropped": left_out}
    elif not prop_items:
        next_m = {"reason": "no proposed condition is simulated at this scale (decks/diagnosis.yaml proposals)"}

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
        "evidence": {r.name: {"value": r.fit.best, "ci95": [r.fit.low, r.fit.high], "interval_kind": r.fit.kind,
                              "log10_bayes": r.evidence.log10_bayes, "log10_marginal": r.evidence.log10_marginal,
                              "statistic": "log10 Bayes factor against the baseline, uniform prior over the range, "
                                           "normalised joint Gaussian likelihood at the fitted discrepancy",
                              "discrepancy_tau": r.fit.tau, "rejected": r.fit.rejected,
                              "fit_p_value": _num(r.fit.p_value),
                              "testable": verdicts[r.name].testable, "untestable": list(verdicts[r.name].untestable),
                              "unpredicted": list(verdicts[r.name].unpredicted),
                              "heldout_by_condition": [
                                  {"condition": c, "moved": bool(mv), "prior_sd_ratio": _num(q), "p_value": _num(pv),
                                   "log10_density_ratio": _num(ld)}
                                  for c, mv, q, pv, ld in zip(r.heldout.conditions, r.heldout.moved,
                                                               r.heldout.prior_sd_ratio, r.heldout.p_condition,
                                                               r.heldout.log10_density)],
                              "heldout_log10_score": _num(r.heldout.log10_score) if len(r.heldout.conditions) else None,
                              "correlation": list(per_candidate[r.name]["correlation"].notes),
                              "correlation_matrix": per_candidate[r.name]["correlation"].matrix.tolist(),
                              "baseline_value": per_candidate[r.name]["design"].baseline,
                              "design_log": per_candidate[r.name]["design"].log,
                              "prior": r.evidence.prior, "heldout_gain": _num(r.heldout.gain),
                              "design": per_candidate[r.name]["design"].describe()
                              + f"; heaps: {len(heap_seeds)} seed(s) per spaced point, {len(seeds)} at the baseline",
                              "lack_of_fit_p_min": min(s.lack_of_fit_p for s in per_candidate[r.name]["surrogates"]),
                              # in-sample, at the fitted value: how much of the baseline's misfit the
                              # candidate can remove at all (the held-out gain says whether it predicts)
                              "chi2_fitted": fitted_residuals(r.name)["chi2"],
                              "moves": moved_measurements(r.name),
                              # the design runs themselves, per measurement (rows) and design point
                              # (columns): mean and sd over the seeds, base units
                              "design_points": [float(x) for x in per_candidate[r.name]["design"].points],
                              "design_means": [[float(np.mean(v)) for v in per_m]
                                               for per_m in per_candidate[r.name]["design_values"]],
                              "design_sds": [[float(np.std(v, ddof=1)) if len(v) > 1 else None for v in per_m]
                                             for per_m in per_candidate[r.name]["design_values"]]}
                     for r in results},
        "candidates_tried": list(exts),
        "size_check": size_check,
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
        if results:
            plot_candidates(results, per_candidate, base, outdir / "candidates.png")
        plot_surrogates(results, per_candidate, out, outdir / "surrogates.png")
        plot_heldout(out, outdir / "heldout.png")
        plot_proposals(out, outdir / "proposals.png")
    (outdir / "report.md").write_text(report(out))
    write_json(out, outdir / "diagnosis.json")   # last: its presence means the diagnosis is complete
    return out


#: The named cause when the baseline fits once its heaps are as large as the measured ones.
FINITE_HEAP_SIZE = "finite_heap_size"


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


def plan(root: Path, scale: str, measured_path: Path, restitution_e: dict, runs: Path,
         candidates: list[str] | None = None) -> dict:
    """The simulations a diagnosis of ``measured_path`` would ask for, without running any: distinct
    runs by stage and kind (drops; heaps by particle count), and how many are already cached.
    The stages are `diagnose`'s: the baseline with its proposals, the size series' heaps (or the
    size check's), and each candidate's design (`point_groups`). ``restitution_e``: material -> calibrated e."""
    data = measured.load_measured(measured_path, root)
    tables = config.load_tables(root, scale)
    exts = extensions.load_extensions(tables, root)
    exts = select_candidates(exts, candidates, root)
    table = _diagnosis_table(root)
    dscale = tables["scale"]["diagnosis"]
    seeds = list(range(dscale["seeds"]))
    heap_seeds = seeds[:dscale["design_heap_seeds"]]
    settings = sorted({setting_of(m.study, m.conditions) for m in data.measurements})
    proposals = _proposal_settings(tables, table, set(settings))
    stages = [("baseline", tables, [(settings + proposals, seeds)])]
    heaps = [s for s in settings if s.kind == "heap"]
    if dscale.get("size_series") and heaps:   # as diagnose: the series replaces the size check
        for n in sorted(set(dscale["size_series"]) - {dscale["particles"]}):
            stages.append(("size series", _at_particles(tables, n), [(heaps, series_seeds(dscale, n))]))
    elif dscale.get("size_check_particles") and heaps:
        large = _at_particles(tables, dscale["size_check_particles"])
        stages.append(("size check", large, [(heaps, seeds)]))
    for name, ext in exts.items():
        design = diagnosis.design_points(ext.low, ext.high, dscale["design_points"], include=ext.baseline)
        for x in design.points:
            stages.append((name, extensions.apply(tables, ext, x),
                           point_groups(design, x, settings + proposals, seeds, heap_seeds)))
    seen: dict[str, Job] = {}
    rows = []
    for what, t, groups in stages:
        for group_settings, group_seeds in groups:
            for st in group_settings:
                for k in group_seeds:
                    job = prepare(t, restitution_e, st, k, runs)
                    if job.key in seen:
                        continue
                    seen[job.key] = job
                    particles = job.payload["context"]["n_particles"] if job.kind == "heap" else None
                    # a proposal's recorded failure is cached: the diagnosis takes it without a run
                    cached = is_cached(job, failures_count=st in proposals)
                    rows.append({"stage": what, "kind": job.kind, "particles": particles, "cached": cached,
                                 "rubber_fraction": st.rubber_fraction if job.kind == "heap" else None,
                                 "core_s": _measured_core_seconds(job) if cached else None,
                                 "proposal": st in proposals, "job": job})
    return {"dataset": data.dataset, "scale": scale, "candidates": list(exts), "runs": rows}


def run_planned(rows: list[dict], stages: list[str], workers: int = 1, max_particles: int | None = None) -> int:
    """Run the uncached runs of `plan`'s ``rows`` whose stage is in ``stages`` (a candidate's name,
    "baseline", "size series", "size check"), the largest heaps first, ``workers`` at a time; each
    finished run carries its bank entry (`python -m post.bank add --runs DIR` keeps it);
    ``max_particles``: heaps of at most that many (a session's share of a long plan). A proposal's
    failure is recorded, as the diagnosis would; any other failure stops. Returns the runs made."""
    unknown = sorted(set(stages) - {r["stage"] for r in rows})
    if unknown:
        raise config.TableError(f"stages {unknown}: not in this plan (its stages: "
                                f"{', '.join(dict.fromkeys(r['stage'] for r in rows))})")
    todo = sorted((r for r in rows if r["stage"] in stages and not r["cached"]
                   and (max_particles is None or (r["particles"] or 0) <= max_particles)),
                  key=lambda r: -(r["particles"] or 0))
    done = 0

    def report(r: dict) -> None:
        nonlocal done
        done += 1
        print(f"[plan] {done}/{len(todo)}: {r['stage']}, {r['kind']}"
              + (f" of {r['particles']} particles" if r["particles"] else ""), file=sys.stderr, flush=True)

    if workers > 1 and len(todo) > 1:
        from concurrent.futures import ProcessPoolExecutor, as_completed
        with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
            futures = {pool.submit(execute_or_failure if r["proposal"] else execute, r["job"]): r for r in todo}
            for f in as_completed(futures):
                f.result()
                report(futures[f])
    else:
        for r in todo:
            (execute_or_failure if r["proposal"] else execute)(r["job"])
            report(r)
    return done


def _measured_core_seconds(job: Job) -> float | None:
    """A finished heap's wall time times its MPI ranks (heap.json); None for a drop or a failure."""
    summary = Path(job.workdir) / "heap.json"
    if job.kind != "heap":
        return None
    if summary.exists():
        h = json.loads(summary.read_text())
        return float(h["wall_time_s"]) * int(h.get("ranks", 1))
    entry = bank.entry_of_job(job)   # a banked heap ran elsewhere: its entry keeps the cost
    return float(entry["cost"]["core_s"]) if entry and entry.get("cost", {}).get("core_s") else None


def heap_cost_class(rubber_fraction: float) -> str:
    """Heaps with sand take the sand's time step, about 7 times shorter than a pure rubber heap's
    (measured: 1.0e-5 against 7.4e-5 s at the default scale), so their cost per particle is a class."""
    return "rubber" if rubber_fraction >= 1.0 else "with sand"


def project_core_seconds(rows: list[dict]) -> dict:
    """The heaps' cost in core-seconds from `plan`'s rows: measured where a heap ran (``core_s``),
    else projected from the measured heaps of its class (`heap_cost_class`). A heap's cost grows
    faster than its particles (the discharge through the fixed outlet lasts longer, and each step
    costs more: measured 411, 1527 and 9317 core-s at 6000, 12,000 and 24,000), so where the
    class's measured heaps have two or more sizes the projection is the power law
    core_s = c N^k fitted to them in log-log (least squares); with one size it is per particle
    (k = 1), said as such. Refuses to project a class of which no heap has run (no number from
    nothing). Returns ``measured_s``, ``projected_s`` and ``model`` (class -> dict of ``exponent``,
    ``per_particle`` (median, min, max of the measured ratios), ``n`` measured, ``sizes``)."""
    heaps = [r for r in rows if r["kind"] == "heap"]
    model = {}
    for cls in sorted({heap_cost_class(r["rubber_fraction"]) for r in heaps}):
        measured = [(r["particles"], r["core_s"]) for r in heaps
                    if heap_cost_class(r["rubber_fraction"]) == cls and r["core_s"] is not None]
        if not measured:
            continue
        n, c = np.array(measured, dtype=float).T
        ratios = c / n
        if len(np.unique(n)) >= 2:
            k, log_c0 = np.polyfit(np.log(n), np.log(c), 1)
        else:
            k, log_c0 = 1.0, float(np.log(np.median(ratios)))
        model[cls] = {"exponent": float(k), "log_c0": float(log_c0), "n": len(measured),
                      "sizes": sorted(int(v) for v in np.unique(n)),
                      "per_particle": (float(np.median(ratios)), float(ratios.min()), float(ratios.max()))}
    missing = [r for r in heaps if r["core_s"] is None and not r["cached"]]
    unknown = sorted({heap_cost_class(r["rubber_fraction"]) for r in missing} - set(model))
    if unknown:
        raise ValueError(f"no measured heap of class {', '.join(unknown)} in the run cache: its cost is not projected")

    def projected(r):
        m = model[heap_cost_class(r["rubber_fraction"])]
        return float(np.exp(m["log_c0"]) * r["particles"] ** m["exponent"])

    return {"measured_s": sum(r["core_s"] for r in heaps if r["core_s"] is not None),
            "projected_s": sum(projected(r) for r in missing),
            "n_measured": sum(r["core_s"] is not None for r in heaps), "n_projected": len(missing),
            "model": model}


# --------------------------------------------------------------------------- power


def power(root: Path, scale: str, restitution_csvs: list[str], runs: Path, outdir: Path, planted: dict[str, list[float]],
          seeds: list[int], null_seeds: list[int], observables: list[str], conditions: dict, workers: int = 1,
          candidates: list[str] | None = None, cached_only: bool = False, design_heap_seeds: int | None = None):
    """How often the diagnosis names the planted cause, a wrong one, or one where none was planted.

    ``planted``: candidate -> magnitudes; each (candidate, magnitude, truth seed) and each null seed
    is one synthetic dataset (truth files written to ``outdir/truths``), synthesized and diagnosed as
    any dataset. Returns (per-dataset rows, summary rows) as DataFrames and writes them as
    ``power_runs.csv`` and ``power.csv``: per candidate and magnitude the share of right causes,
    wrong causes, and of truths inside the reported 95 % interval (of the planted candidate's fit,
    named or not); for the null the false-alarm share; with the datasets' count. ``candidates``: the
    candidates each dataset is diagnosed against (default all of decks/extensions.yaml); a planted
    candidate must be among them.
    """
    import pandas as pd

    from post.io import write_csv

    if candidates is not None and set(planted) - set(candidates):
        raise config.TableError(f"planted candidates {sorted(set(planted) - set(candidates))} are not among the "
                                f"candidates diagnosed ({', '.join(candidates)}): they could never be named")
    outdir.mkdir(parents=True, exist_ok=True)
    jobs = [(c, v, k) for c, values in planted.items() for v in values for k in seeds] + [(None, None, k) for k in null_seeds]
    rows = []
    for number, (cand, value, k) in enumerate(jobs):
        # a blind name: the synthetic file (its dataset and source) says nothing of what was planted
        name = f"power-{number:03d}"
        truth = {"dataset": name, "extension": cand or "none", "value": value, "seed": k, "observables": observables}
        if conditions:
            truth["conditions"] = conditions
        tpath = outdir / "truths" / f"{name}.yaml"
        tpath.parent.mkdir(parents=True, exist_ok=True)
        tpath.write_text(yaml.safe_dump(truth, sort_keys=False))
        mpath = outdir / "synthetic" / f"{name}.yaml"
        synthesize(root, scale, tpath, restitution_csvs, runs, mpath, workers, cached_only)
        d = diagnose(root, scale, mpath, restitution_csvs, runs, outdir / "diagnoses" / name, workers, figures=False,
                     candidates=candidates, cached_only=cached_only, design_heap_seeds=design_heap_seeds)
        ev = d["evidence"].get(cand) if cand else None
        rows.append({"dataset": name, "candidate": cand or "none", "value": value, "truth_seed": k,
                     "named_cause": d["named_cause"],
                     "reason": d["reason"], "right": d["named_cause"] == cand if cand else None,
                     "wrong": (d["named_cause"] is not None and d["named_cause"] != cand),
                     "fitted": ev["value"] if ev else None, "ci_low": ev["ci95"][0] if ev else None,
                     "ci_high": ev["ci95"][1] if ev else None,
                     "in_interval": (ev["ci95"][0] <= value <= ev["ci95"][1]) if ev else None,
                     "gain": d["gain"]["ratio"] if d["gain"] else None, "baseline_p": d["baseline"]["p_value"],
                     "n_dem_runs": d["n_dem_runs"]})
        print(f"[power] {name}: named {d['named_cause']} ({d['reason']})", file=sys.stderr, flush=True)
    runs_df = pd.DataFrame(rows)
    summary_df = power_summary(runs_df)
    write_csv(runs_df, outdir / "power_runs.csv")
    write_csv(summary_df, outdir / "power.csv")
    plot_power(summary_df, outdir / "power.png", _baselines(root, scale))
    return runs_df, summary_df


def _baselines(root: Path, scale: str) -> dict[str, float]:
    """Each candidate's baseline value at ``scale`` (decks/extensions.yaml against the tables)."""
    return {n: x.baseline for n, x in extensions.load_extensions(config.load_tables(root, scale), root).items()}


#: The held-out gain a planted-effect test asks for (tests/test_workflow_diagnosis*.py).
TEST_GAIN = 2.0


def compare_designs(runs_by_design: dict, reference: str, margin: float, alpha: float = 0.05):
    """Designs compared on the same synthetic datasets, paired by dataset (`power` rows recomputed
    from cached runs with another design, e.g. ``--design-heap-seeds``).

    ``runs_by_design``: design label -> `power` rows (DataFrame: ``set``, ``dataset``, ``candidate``,
    ``named_cause``, ``right``, ``wrong``, ``in_interval``), every design over the same datasets.
    Per design other than ``reference`` and per share (right cause, wrong cause and truth in the
    interval over the planted datasets; the false alarm over the null ones): the paired
    differences design - reference (1 or -1 where the two disagree), their (1 - 2 alpha) interval
    and the paired TOST's verdict at ``margin`` (a share, e.g. 0.10: the targets' own step), with
    how many datasets moved up and down; and the share of datasets given the same verdict (the same
    named cause or none). Raises on designs over different datasets.
    """
    import pandas as pd

    from post import stats as pstats

    key = ["set", "dataset"]
    ref = runs_by_design[reference].set_index(key).sort_index()
    rows = []
    for label, runs in runs_by_design.items():
        if label == reference:
            continue
        other = runs.set_index(key).sort_index()
        if not other.index.equals(ref.index):
            missing = sorted(set(ref.index) ^ set(other.index))[:3]
            raise ValueError(f"design {label!r} and the reference {reference!r} are not over the same datasets "
                             f"(e.g. {missing}): a paired comparison needs the same synthetic data")
        planted = ref["candidate"] != "none"
        same = (ref["named_cause"].fillna("-") == other["named_cause"].fillna("-"))
        shares = [("right_cause", "right", planted), ("wrong_cause", "wrong", planted),
                  ("interval_coverage", "in_interval", planted), ("false_alarm", "wrong", ~planted)]
        for share, col, mask in shares:
            if mask.sum() < 2:
                continue
            a = ref.loc[mask, col].astype(float).to_numpy()
            b = other.loc[mask, col].astype(float).to_numpy()
            eq = pstats.tost_paired(a, b, margin, alpha)
            rows.append({"design": label, "reference": reference, "share": share, "datasets": int(mask.sum()),
                         "reference_share": float(a.mean()), "design_share": float(b.mean()),
                         "up": int((b > a).sum()), "down": int((b < a).sum()), "difference": eq.mean_difference,
                         "ci_low": eq.ci_low, "ci_high": eq.ci_high, "margin": margin, "p_tost": eq.p_tost,
                         "verdict": eq.verdict, "resolved_below": eq.resolved_below,
                         "same_verdict": float(same[mask].mean())})
    return pd.DataFrame(rows)


def power_summary(runs):
    """Per planted candidate and magnitude (and the null, candidate ``none``), from the per-dataset
    rows of `power`: the datasets' count; the shares naming the right cause, a wrong one, and (null)
    any cause; the share whose planted value lies inside the reported 95 % interval; the held-out
    gain's median and minimum; ``all_three``, the share meeting what a planted-effect test asks
    (right cause, truth in the interval, gain >= `TEST_GAIN`), from which a test's magnitude is chosen;
    and why nothing was named where that is a reason to read (``not_separated``: two candidates
    within the decisive margin; ``finite_size``: refused by the size check), as shares."""
    import pandas as pd

    summary = []
    for (cand, value), g in runs.groupby(["candidate", "value"], dropna=False, sort=False):
        planted_row = cand != "none"
        gains = g["gain"].astype(float)
        # eq(True): a missing entry (no fit, no gain) counts as not met, never as True
        right, wrong, inside = g["right"].eq(True), g["wrong"].eq(True), g["in_interval"].eq(True)
        met = (right & inside & (gains >= TEST_GAIN)) if planted_row else None
        row = {"candidate": cand, "value": value, "datasets": len(g),
               "right_cause": float(right.mean()) if planted_row else None,
               "wrong_cause": float(wrong.mean()),
               "false_alarm": None if planted_row else float(g["named_cause"].notna().mean()),
               "interval_coverage": float(inside.mean()) if planted_row else None,
               "median_gain": float(gains.median()) if planted_row else None,
               "min_gain": float(gains.min()) if planted_row else None,
               "all_three": float(met.mean()) if planted_row else None,
               "not_separated": float(g["reason"].eq(diagnosis.NOT_SEPARATED).mean()),
               "finite_size": float(g["reason"].isin([diagnosis.SIZE_ARTEFACT, diagnosis.HEAP_TOO_SMALL]).mean()),
               "misspecified": float(g["reason"].eq(diagnosis.MISSPECIFIED).mean()),
               "not_testable": float(g["reason"].eq(diagnosis.NOT_TESTABLE).mean())}
        # each rate with its Clopper-Pearson 95 % interval (one dataset, one trial)
        for share in ("right_cause", "wrong_cause", "false_alarm", "interval_coverage", "all_three"):
            if row[share] is not None:
                row[f"{share}_low"], row[f"{share}_high"] = stats_module.clopper_pearson(
                    int(round(row[share] * len(g))), len(g))
        summary.append(row)
    return pd.DataFrame(summary)


def plot_power(summary, path: Path, baselines: dict[str, float] | None = None) -> None:
    """The power table as curves: per planted candidate, against the planted magnitude, the share
    naming the right cause, the share with the truth in the interval, and the share meeting all
    three test conditions, each with its Clopper-Pearson 95 % band where the table has it; the null's false-alarm share in the title; ``baselines`` (candidate ->
    value) drawn as a vertical line, the magnitude at which nothing is planted."""
    plt = pyplot()

    planted = summary[summary["candidate"] != "none"]
    names = list(dict.fromkeys(planted["candidate"]))
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=(4.2 * max(1, len(names)), 3.4), squeeze=False)
    for ax, name in zip(axes[0], names):
        g = planted[planted["candidate"] == name].sort_values("value")
        for column, label, style in (("right_cause", "right cause named", "o-"),
                                     ("interval_coverage", "truth in the 95 % interval", "s--"),
                                     ("all_three", f"named, in interval, gain >= {TEST_GAIN:g}", "^-"),
                                     ("wrong_cause", "wrong cause named", "x:")):
            line, = ax.plot(g["value"], g[column], style, label=label, ms=5)
            if f"{column}_low" in g and column != "wrong_cause":   # the Clopper-Pearson 95 % band
                ax.fill_between(g["value"], g[f"{column}_low"], g[f"{column}_high"], color=line.get_color(),
                                alpha=0.12, lw=0)
        ax.axhline(0.9, color="0.6", lw=0.8, ls="--")
        ax.axhline(0.8, color="0.8", lw=0.8, ls=":")
        if baselines and name in baselines:
            ax.axvline(baselines[name], color="k", lw=0.8, ls="-.", label="baseline (nothing planted)")
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel(f"planted {name}")
        ax.set_ylabel(f"share of datasets ({int(g['datasets'].min())} per magnitude)")
        ax.set_title(name, fontsize=9)
    axes[0][0].legend(fontsize=7, loc="center right")
    null = summary[summary["candidate"] == "none"]
    if len(null):
        hi = f", at most {null['false_alarm_high'].iloc[0]:.0%} (95 %)" if "false_alarm_high" in null else ""
        fig.suptitle(f"null: a cause named in {null['false_alarm'].iloc[0]:.0%} of {int(null['datasets'].iloc[0])} "
                     f"datasets (false alarms{hi})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_design_comparison(runs_by_design: dict, path: Path) -> None:
    """Each planted dataset's 95 % interval of its planted candidate under each design, side by side,
    against the planted value (one panel per candidate; datasets sorted by the planted value); a
    filled marker where the design named the planted cause."""
    plt = pyplot()

    labels = list(runs_by_design)
    first = runs_by_design[labels[0]]
    names = [c for c in dict.fromkeys(first["candidate"]) if c != "none"]
    fig, axes = plt.subplots(len(names), 1, figsize=(10, 2.6 * len(names)), squeeze=False)
    width = 0.8 / len(labels)
    for ax, name in zip(axes[:, 0], names):
        order = first[first["candidate"] == name].sort_values(["value", "set", "dataset"])[["set", "dataset", "value"]]
        for j, label in enumerate(labels):
            runs = runs_by_design[label].set_index(["set", "dataset"])
            rows = runs.loc[list(zip(order["set"], order["dataset"]))]
            x = np.arange(len(order)) + (j - (len(labels) - 1) / 2) * width
            color = f"C{j}"
            ax.vlines(x, rows["ci_low"], rows["ci_high"], color=color, lw=2, label=f"{label}")
            named = rows["right"].astype(bool).to_numpy()
            ax.plot(x[named], rows["fitted"].to_numpy()[named], "o", color=color, ms=4)
            ax.plot(x[~named], rows["fitted"].to_numpy()[~named], "o", mfc="white", color=color, ms=4)
        ax.plot(np.arange(len(order)), order["value"], "k_", ms=12, mew=2, label="planted value")
        ax.set_xticks([])
        ax.set_ylabel(name)
        ax.set_xlabel("planted datasets (sorted by planted value); filled: the planted cause named")
    axes[0, 0].legend(fontsize=7, ncol=len(labels) + 1, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------- report and figures


def _cond(c: dict) -> str:
    return ", ".join(f"{k} {v:g}" if isinstance(v, (int, float)) else f"{k} {v}" for k, v in c.items())


def _short(row: dict) -> str:
    """A measurement's axis label: observable and condition values, e.g. ``rebound_height sand 340``."""
    return " ".join([row["observable"]] + [f"{v:g}" if isinstance(v, (int, float)) else str(v)
                                            for v in row["conditions"].values()])


def dropped_proposal_line(f: dict) -> str:
    """One `proposal_failures` entry (with its candidate) as a report's sentence."""
    at = ", ".join(f"{v:.4g}" for v in f["values"])
    return (f"Proposal dropped for {f['candidate']}: {f['setting']} failed in {f['runs_failed']} of "
            f"{f['runs']} design runs (at {at}): {f['reason']}.")


def proposal_verdict(separation: float, heaps_proposed: bool, min_noise_units: float) -> tuple[bool, str | None]:
    """Whether the best proposed measurement separates the two leading candidates by at least
    ``min_noise_units`` units of its noise (decks/diagnosis.yaml; a proposal below that would not
    decide between them), and why not."""
    if separation >= min_noise_units:
        return True, None
    why = f"no simulated proposal separates the leading candidates by {min_noise_units:g} unit(s) of noise"
    if not heaps_proposed:
        why += " (only drops are proposed at this scale: diagnosis.heap_proposals is off)"
    return False, why


def report(d: dict) -> str:
    """The diagnosis as Markdown: what the baseline gets wrong, the candidates, the decision."""
    lines = [f"# Diagnosis of `{d['dataset']}` ({d['scale']} scale)", "", f"Source: {d['source']}", "",
             f"**Named cause: {d['named_cause'] or 'none'}** ({d['reason']}).", ""]
    b = d["baseline"]
    lines += [f"## What the baseline gets wrong", "",
              f"chi2 = {b['chi2']:.2f} over {b['dof']} measurements, p = {b['p_value']:.3g} "
              f"(threshold {d['thresholds']['discrepancy_p']:g}).", "",
              "Values in base units (m, deg, 1); simulated: the mean over seeds (their sd).", "",
              "| # | observable | conditions | measured | simulated (sd) | z |", "|---|---|---|---|---|---|"]
    for r in b["measurements"]:
        lines.append(f"| {r['index']} | {r['observable']} | {_cond(r['conditions'])} | {r['measured']:.5g} +- "
                     f"{r['uncertainty']:.2g} | {r['simulated']:.5g} ({r['simulated_sd']:.2g}) | {r['z']:+.2f} |")
    sc = d.get("size_check")
    if sc:
        lines += ["", f"Finite heap size: the baseline's heaps again at {sc['particles_large']} particles "
                      f"(diagnosis scale {sc['particles']}): chi2 {sc['chi2_large']:.2f}, p = {sc['p_value_large']:.3g}"
                      + (" (the discrepancy is a finite-size artefact)." if sc["artefact"] else "."), "",
                  "| # | observable | simulated | at the larger size | shift (se) | z | z larger |",
                  "|---|---|---|---|---|---|---|"]
        for r in sc["measurements"]:
            lines.append(f"| {r['index']} | {r['observable']} | {r['simulated']:.5g} | {r['simulated_large']:.5g} | "
                         f"{r['shift']:+.3g} ({r['shift_se']:.2g}) | {r['z']:+.2f} | {r['z_large']:+.2f} |")
    ss = d.get("size_series")
    if ss:
        lines += ["", f"Finite heap size, measured: the baseline's heaps at {', '.join(map(str, ss['sizes']))} particles, "
                      f"{ss['form']}, extrapolated to the measured heaps ({ss['target']}). Moved there, the "
                      f"measurements give the baseline chi2 {ss['chi2_corrected']:.2f}, p = {ss['p_value_corrected']:.3g}"
                      + (": the simulated heap is too small." if ss["artefact"] else
                         "; the candidates are fitted to the measurements so moved." if ss.get("applied", True) else
                         f". Not applied: {ss['needed']}; the candidates are fitted to the measurements as given"
                         + (", and no physical cause is named while heap size moves the misfit towards them."
                            if ss.get("unseparated") else ".")), "",
                  "| # | observable | simulated | at the measured size (se) | shift (se) | share of the gap (se) | lack of fit p |",
                  "|---|---|---|---|---|---|---|"]
        for r in ss["measurements"]:
            share = "n/a" if r["share"] is None else f"{r['share']:.2f} ({r['share_se']:.2f})"
            lof = "n/a" if r["lack_of_fit_p"] is None else f"{r['lack_of_fit_p']:.3g}"
            lines.append(f"| {r['index']} | {r['observable']} | {r['simulated']:.5g} | {r['at_target']:.5g} "
                         f"({r['at_target_se']:.2g}) | {r['shift']:+.3g} ({r['shift_se']:.2g}) | {share} | {lof} |")
    elif d.get("size_check") is None:
        lines += ["", "Finite heap size: not checked (no heap measurement, or no size_check_particles at this scale)."]
    lines += ["", "## Candidates", "", f"Tried: {', '.join(d['candidates_tried'])}.", "",
              f"chi2 fitted: over all {b['dof']} measurements at the fitted value (the baseline's {b['chi2']:.1f}).", "",
              f"moves: the measurements (#) the candidate moves by more than {d['thresholds']['min_noise_units']:g} "
              "unit(s) of noise over its range; "
              "one moved setting leaves nothing to hold out.", "",
              "fits: the candidate's own chi-square at its fit passes the gate the baseline failed; tau: the "
              "fitted model discrepancy (noise units) the evidence and interval are taken at; testable: every "
              "condition it moves is predicted from the others (untestable ones named).", "",
              "| candidate | fitted value | 95 % interval | chi2 fitted (p) | fits | tau | moves | testable | log10 BF | held-out gain |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for name, ev in sorted(d["evidence"].items(), key=lambda kv: -kv[1]["log10_marginal"]):
        gain = "n/a" if ev["heldout_gain"] is None else f"{ev['heldout_gain']:.2f}"
        fit_p = "n/a" if ev.get("fit_p_value") is None else f"{ev['fit_p_value']:.2g}"
        testable = "yes" if ev.get("testable") else ("no (" + ", ".join(map(str, ev.get("untestable") or [])) + ")"
                                                     if ev.get("untestable") else "no")
        lines.append(f"| {name} | {ev['value']:.4g} | [{ev['ci95'][0]:.4g}, {ev['ci95'][1]:.4g}] "
                     f"({ev['interval_kind']}) | {ev['chi2_fitted']:.1f} ({fit_p}) | {'no' if ev.get('rejected') else 'yes'} | "
                     f"{ev.get('discrepancy_tau', 0.0):.2g} | {', '.join(map(str, ev['moves'])) or '-'} | {testable} | "
                     f"{ev['log10_bayes']:+.2f} | {gain} |")
    if d["gain"]:
        g = d["gain"]
        fmt = lambda x: "n/a" if x is None else f"{x:.3g}"
        lines += ["", f"Held-out (leave-one-condition-out) rms of standardised residuals, {g['candidate']}: "
                      f"baseline {fmt(g['heldout_rmse_before'])}, extended {fmt(g['heldout_rmse_after'])}, "
                      f"ratio {fmt(g['ratio'])}."]
    nm = d["next_measurement"]
    if nm and "setting" in nm and not nm.get("resolves", True):
        lines += ["", f"Next measurement: none ({nm['reason']}; the best, {nm['observable']} at {nm['setting']}, "
                      f"separates {nm['between'][0]} and {nm['between'][1]} by {nm['separation_in_noise']:.2f})."]
    elif nm and "setting" in nm:
        lines += ["", f"Next measurement: {nm['observable']} at {nm['setting']} separates {nm['between'][0]} and "
                      f"{nm['between'][1]} by {nm['separation_in_noise']:.2f} noise units."]
    elif nm:
        lines += ["", f"Next measurement: none ({nm['reason']})."]
    for f in d.get("proposals_failed", []):
        lines += ["", dropped_proposal_line(f)]
    amount = {"solid_volume": "; a candidate that changes the sizes keeps that heap's solid volume",
              "particle_count": "; a candidate that changes the sizes keeps that count"}[d["heap_amount"]]
    lines += ["", f"DEM runs: {d['n_dem_runs']} new, {d['n_runs_used']} used ({d['particles']} particles per heap "
                  f"of the studies' sizes{amount}, "
                  f"{len(d['seeds'])} seeds at the baseline, {d['design_points']} design points per candidate, "
                  f"{d['design_heap_seeds']} heap seed(s) per spaced point).", ""]
    return "\n".join(lines)


def plot_residuals(d: dict, path: Path) -> None:
    """Standardised residuals per measurement: the baseline and the named (or leading) candidate."""
    plt = pyplot()

    rows = d["baseline"]["measurements"]
    names = [_short(r) for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(rows)), 4.0))
    ax.bar(x - 0.2, [r["z"] for r in rows], 0.4, label=f"baseline (chi2 {d['baseline']['chi2']:.1f})")
    if d["extended"]:
        ax.bar(x + 0.2, d["extended"]["z"], 0.4,
               label=f"{d['extended']['candidate']} fitted (chi2 {d['extended']['chi2']:.1f})")
    for level in (-2, 2):
        ax.axhline(level, color="0.6", lw=0.8, ls="--")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, names, fontsize=7, rotation=30, ha="right")
    ax.set_ylabel("(simulated - measured) / combined sd")
    ax.set_title(f"{d['dataset']}: named cause {d['named_cause'] or 'none'}\n({d['reason']})", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_heldout(d: dict, path: Path) -> None:
    """Held-out predictions: each measurement's standardised residual when its condition was left out
    of the fit, for the baseline and the named (else leading) candidate."""
    plt = pyplot()

    rows = d["baseline"]["measurements"]
    names = [_short(r) for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(rows)), 4.0))
    g = d["gain"]
    if g and g["heldout_z_before"] and all(v is not None for v in g["heldout_z_before"]):
        ax.bar(x - 0.2, g["heldout_z_before"], 0.4, label=f"baseline (rms {g['heldout_rmse_before']:.2f})")
        ax.bar(x + 0.2, [v if v is not None else np.nan for v in g["heldout_z_after"]], 0.4,
               label=f"{g['candidate']}, fitted without the condition (rms {g['heldout_rmse_after']:.2f})")
        ax.set_title(f"{d['dataset']}: held-out predictions, gain {g['ratio']:.2f}", fontsize=9)
        ax.legend(fontsize=8)
    else:
        ax.set_title(f"{d['dataset']}: nothing to hold out (a single condition)", fontsize=9)
    for level in (-2, 2):
        ax.axhline(level, color="0.6", lw=0.8, ls="--")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, names, fontsize=7, rotation=30, ha="right")
    ax.set_ylabel("(predicted - measured) / combined sd")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_proposals(d: dict, path: Path) -> None:
    """What to measure next: per simulated proposal (setting and observable), how far the two
    compared candidates' predictions lie apart in units of the combined noise, best on top, against
    decks/diagnosis.yaml's min_noise_units; proposals dropped because their runs failed are listed."""
    plt = pyplot()

    nm = d["next_measurement"] or {}
    rows = nm.get("ranking", [])
    dropped = sorted({f"{f['setting']} ({f['candidate']} at {', '.join(f'{v:.3g}' for v in f['values'])}: "
                      f"{f['reason'].split(': ')[-1]})" for f in nm.get("dropped", [])})
    fig, ax = plt.subplots(figsize=(7.0, 1.2 + 0.32 * max(len(rows), 3) + 0.2 * len(dropped)))
    if rows:
        y = np.arange(len(rows))[::-1]
        sep = [r["separation_in_noise"] for r in rows]
        threshold = d["thresholds"]["min_noise_units"]
        ax.barh(y, sep, color=["tab:green" if v >= threshold else "0.6" for v in sep])
        ax.axvline(threshold, color="k", lw=0.8, ls="--", label=f"min_noise_units = {threshold:g}")
        ax.set_yticks(y, [f"{r['observable']}, {r['setting']}" for r in rows], fontsize=7)
        ax.set_xlabel(f"|{nm['between'][0]} - {nm['between'][1]}| / combined noise")
        ax.legend(fontsize=8, loc="lower right")
        title = f"{d['dataset']}: what to measure next"
    else:
        ax.set_axis_off()
        title = f"{d['dataset']}: no proposal ranked ({nm.get('reason', 'no candidate')})"
    if dropped:
        import textwrap

        title += "\n" + "\n".join(textwrap.wrap("dropped (runs failed): " + "; ".join(dropped), 90))
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_candidates(results, per_candidate, base, path: Path) -> None:
    """Each candidate's chi2 profile over its range, its interval and the baseline's chi2."""
    plt = pyplot()

    n = len(results)
    if n == 0:
        return
    cols = min(4, n)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax, r in zip(axes.flat, results):
        ax.plot(r.fit.grid, r.fit.profile, lw=1.2)
        ax.axvspan(r.fit.low, r.fit.high, color="C1", alpha=0.2, lw=0)
        ax.axvline(r.fit.design.baseline, color="k", lw=0.8, ls=":")
        ax.plot(r.fit.design.points, np.interp(r.fit.design.points, r.fit.grid, r.fit.profile), "k.", ms=4)
        ax.set_title(f"{r.name}\nlog10 BF {r.evidence.log10_bayes:+.1f}, gain {r.heldout.gain:.2f}", fontsize=8)
        ax.set_xlabel(measured.CANDIDATES[r.name].unit, fontsize=7)
        ax.set_ylabel("chi2", fontsize=7)
        if r.fit.design.log:
            ax.set_xscale("log")
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(f"chi2 profiles (baseline chi2 {base.chi2:.1f}; dotted: baseline value; band: 95 % interval)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_surrogates(results, per_candidate, d: dict, path: Path) -> None:
    """What each candidate does to each measurement: the design runs (mean and sd over seeds, dots),
    the quadratic surrogate (line, its 95 % band), the measured value (band of its uncertainty) and
    the fitted value with its interval (vertical band). One row per candidate, one column per
    measurement, in the measurement's base unit; a figure without candidates says so."""
    plt = pyplot()

    rows_m = d["baseline"]["measurements"]
    n_r, n_c = max(1, len(results)), max(1, len(rows_m))
    fig, axes = plt.subplots(n_r, n_c, figsize=(2.5 * n_c, 2.1 * n_r), squeeze=False)
    if not results:
        axes[0, 0].text(0.5, 0.5, f"no candidate tried ({d['reason']})", ha="center", va="center", fontsize=9)
        axes[0, 0].axis("off")
    for i, r in enumerate(results):
        info = per_candidate[r.name]
        points = np.asarray(info["design"].points, dtype=float)
        grid = np.linspace(points.min(), points.max(), 121)
        if info["design"].log:
            grid = np.geomspace(points.min(), points.max(), 121)
        for j, (row, sur, samples) in enumerate(zip(rows_m, info["surrogates"], info["design_values"])):
            ax = axes[i, j]
            mean, se = sur.predict(grid)
            ax.fill_between(grid, mean - 1.96 * se, mean + 1.96 * se, color="C0", alpha=0.2, lw=0)
            ax.plot(grid, mean, color="C0", lw=1.0)
            ax.errorbar(points, [np.mean(v) for v in samples], yerr=[np.std(v, ddof=1) if len(v) > 1 else 0.0
                                                                     for v in samples],
                        fmt="k.", ms=3, lw=0.8, capsize=2)
            ax.axhspan(row["measured"] - row["uncertainty"], row["measured"] + row["uncertainty"], color="C3",
                       alpha=0.2, lw=0)
            ax.axhline(row["measured"], color="C3", lw=0.8)
            ax.axvspan(r.fit.low, r.fit.high, color="C1", alpha=0.15, lw=0)
            ax.axvline(r.fit.best, color="C1", lw=0.8)
            if info["design"].log:
                ax.set_xscale("log")
            ax.tick_params(labelsize=6)
            if i == 0:
                ax.set_title(_short(row), fontsize=7)
            if j == 0:
                ax.set_ylabel(r.name, fontsize=7)
            if i == n_r - 1:
                ax.set_xlabel(f"{r.name} ({measured.CANDIDATES[r.name].unit})", fontsize=6)
    fig.suptitle(f"{d['dataset']}: each candidate's design runs and surrogate against each measurement "
                 "(red: measured +- uncertainty; orange: fitted value and 95 % interval)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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
            p.add_argument("--out", required=True, help="output directory")
    cmp = sub.add_parser("compare-designs", help="paired comparison of designs on the same synthetic datasets")
    cmp.add_argument("--design", nargs="+", action="append", required=True, metavar="LABEL=DIR",
                     help="a design's label and the power runs' output directories (repeat per design)")
    cmp.add_argument("--reference", required=True, help="the label compared against")
    cmp.add_argument("--margin", type=float, default=0.10, help="equivalence margin of a share")
    cmp.add_argument("--out", required=True, help="CSV to write (and beside it a figure, .png)")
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
                         design_heap_seeds=args.design_heap_seeds)
            print(f"{d['dataset']}: named cause {d['named_cause']} ({d['reason']}); {d['n_dem_runs']} new DEM runs")
    except (config.TableError, DegenerateRun, LiggghtsError, MissingRuns) as err:
        return cli.fail(str(err))
    return 0


if __name__ == "__main__":
    sys.exit(main())
