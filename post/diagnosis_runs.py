"""Measured-data diagnosis, the runs: what a measurement's conditions simulate, each simulation's
deck, its run and its cache, and the campaign that runs many (for `post.diagnosis_study`,
`post.diagnosis_plan`, `post.size_series` and `post.bank`).

Settings. A measurement's conditions choose what is simulated: a restitution measurement (material,
drop_height) is one bead drop (decks/restitution.yaml's drop test with that bead and release
height); a repose or segregation measurement (rubber_fraction) is one funnel heap of that
composition by volume (decks/repose.yaml's procedure, the scale's ``diagnosis.particles``), measured
by the laboratory's operators (`post.measured.OBSERVABLES`): one heap serves every observable at its
rubber fraction. The baseline is the studies' model: decks/materials.yaml, the calibrated
restitution of the restitution study, the tables' rolling friction. A run's observables are in base
units (m, deg, 1).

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
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from post import bank, dumps, heap, repose, restitution, segregation

__all__ = ["SYNTHETIC_SEED_BASE", "DegenerateRun", "Setting", "setting_of", "observables_of", "Job", "funnel_for",
           "prepare", "measure_heap_state", "execute", "FAILED", "TOLERATED_FAILURES", "RunFailure",
           "execute_or_failure", "MissingRuns", "is_cached", "Campaign", "observable_values"]

#: Seeds of synthetic datasets start here (the diagnosis's own seeds are 0 .. n-1).
SYNTHETIC_SEED_BASE = 1_000_000
RUBBER = "rubber"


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


def heap_ranks(dscale: dict, rubber_fraction: float, particles: int) -> int:
    """MPI ranks of a diagnosis heap of ``rubber_fraction`` and ``particles`` (the scale's nominal count,
    of the studies' size set): the entry of ``dscale["heap_ranks"]`` naming that heap, else the
    scale's ``ranks``. Only the named heaps change deck (``ranks`` enters it), so a heap banked
    before an entry was added keeps its key."""
    for entry in dscale.get("heap_ranks") or ():
        if math.isclose(entry["rubber_fraction"], rubber_fraction, abs_tol=1e-9) and entry["particles"] == particles:
            return int(entry["ranks"])
    return int(dscale["ranks"])


def job_ranks(job: Job) -> int:
    """The MPI processes a job starts: a heap's ranks, 1 for a drop."""
    return int(job.payload["context"].get("ranks", 1)) if job.kind == "heap" else 1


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
                                ranks=heap_ranks(scale, f, scale["particles"]),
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
        alone, shared = split_by_ranks(items, self.workers)
        # a heap of several ranks takes the workers' places: it runs by itself, never beside another run
        outcomes = [runner(j) for j in alone]
        if self.workers > 1 and len(shared) > 1:
            with ProcessPoolExecutor(max_workers=min(self.workers, len(shared))) as pool:
                outcomes += list(pool.map(runner, shared))
        else:
            outcomes += [runner(j) for j in shared]
        items = alone + shared
        for j, (obs, ran) in zip(items, outcomes):
            self.results[j.key] = obs
            self.new_runs += int(ran)
        return [self.results[j.key] for j in jobs]


def split_by_ranks(jobs: list[Job], workers: int) -> tuple[list[Job], list[Job]]:
    """(jobs run one at a time, jobs run ``workers`` at a time): with more than one worker a job of
    several MPI ranks runs alone, so that no more processes run than ``workers`` allows (its ranks
    above it, if the table asks for more, are the table's choice). Order kept within each."""
    if workers <= 1:
        return [], list(jobs)
    alone = [j for j in jobs if job_ranks(j) > 1]
    return alone, [j for j in jobs if job_ranks(j) <= 1]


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


def observable_values(samples: dict, setting, name: str) -> np.ndarray:
    """One observable's per-seed values of one setting from `_samples`' output."""
    return np.array([r[name] for r in samples[setting]], dtype=float)
