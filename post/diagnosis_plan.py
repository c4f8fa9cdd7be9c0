"""Measured-data diagnosis, before it runs: the simulations a diagnosis would ask for, by stage and
kind, how many are cached, what the heaps cost, and running a plan's uncached runs
(``python -m post.diagnosis_study plan``).

A plan renders every deck a diagnosis would (its stages are `post.diagnosis_study.diagnose`'s) and
runs none unless asked (`run_planned`). Costs are in core-seconds: a heap's wall time times its MPI
ranks (``heap.json``, or the bank's entry of a heap that ran elsewhere); a heap's size is its
particle count. A drop costs about a second and is not counted.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from post import bank, config, diagnosis, extensions, measured
from post.diagnosis_runs import (Job, _at_particles, execute, execute_or_failure, is_cached, prepare, setting_of,
                                 split_by_ranks)

__all__ = ["plan", "run_planned", "heap_cost_class", "project_core_seconds"]


def plan(root: Path, scale: str, measured_path: Path, restitution_e: dict, runs: Path,
         candidates: list[str] | None = None) -> dict:
    """The simulations a diagnosis of ``measured_path`` would ask for, without running any: distinct
    runs by stage and kind (drops; heaps by particle count), and how many are already cached.
    The stages are `diagnose`'s: the baseline with its proposals, the size series' heaps (or the
    size check's), and each candidate's design (`point_groups`) with the proposed conditions: an
    upper bound, since the diagnosis runs a design's proposals only for the two candidates it
    compares (`compared_candidates`), which are known after the fit. ``restitution_e``: material ->
    calibrated e."""
    # the stages are the diagnosis's own: its helpers, imported here (post.diagnosis_study imports this module)
    from post.diagnosis_study import (_diagnosis_table, _proposal_settings, heap_size_is_simulated, point_groups,
                                      select_candidates, series_seeds)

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
    if heap_size_is_simulated(dscale, data.heap_particles):
        pass   # as diagnose: heap size moves nothing, neither series nor check is run
    elif dscale.get("size_series") and heaps:   # as diagnose: the series replaces the size check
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

    alone_keys = {j.key for j in split_by_ranks([r["job"] for r in todo], workers)[0]}
    alone = [r for r in todo if r["job"].key in alone_keys]   # several ranks each: one at a time, first
    shared = [r for r in todo if r["job"].key not in alone_keys]
    for r in alone:
        (execute_or_failure if r["proposal"] else execute)(r["job"])
        report(r)
    if workers > 1 and len(shared) > 1:
        from concurrent.futures import ProcessPoolExecutor, as_completed
        with ProcessPoolExecutor(max_workers=min(workers, len(shared))) as pool:
            futures = {pool.submit(execute_or_failure if r["proposal"] else execute, r["job"]): r for r in shared}
            for f in as_completed(futures):
                f.result()
                report(futures[f])
    else:
        for r in shared:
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
