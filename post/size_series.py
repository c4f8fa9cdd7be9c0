"""Finite heap size, the DEM side: the baseline's heaps of a dataset at several particle counts.

    python -m post.size_series run --scale S --measured FILE --restitution CSV... --runs DIR --out CSV
                                   [--particles 6000 12000 24000] [--seeds 3] [--workers 2]

Every heap setting of the measured-data file (one composition a setting, `post.diagnosis_study`) is
simulated with the baseline model at each count of the scale's ``diagnosis.size_series`` (or
``--particles``) and the diagnosis's seeds 0 .. n-1, through the diagnosis's run cache (``--runs``:
a run done for the diagnosis or its size check is the same run here, and the reverse). A heap
larger than the funnel holds gets the extended funnel (`post.diagnosis_study.funnel_for`).

The table (one row a heap: setting, particles, seed, every observable in base units, its cost) is
rewritten after every finished heap, so a long series shows its progress and a killed one keeps
what finished. The statistics of the series are `post.finite_size`.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import pandas as pd

from post import config, diagnosis_study as ds, measured
from post.io import write_csv

__all__ = ["series_jobs", "run_series", "main"]


def series_jobs(tables: dict, restitution_e: dict, settings: list, particles: list[int], seeds: list[int],
                runs: Path) -> list[tuple[dict, ds.Job]]:
    """(row stub, job) per heap: setting by setting in order (the pure sand heap first), each at every
    count and seed, the largest counts first (the longest runs start first, so two workers finish
    together)."""
    out = []
    for s in settings:
        for n in sorted(particles, reverse=True):
            at = ds._at_particles(tables, n)
            for k in seeds:
                out.append(({"setting": s.label, "rubber_fraction": s.rubber_fraction, "particles": n, "seed": k},
                            ds.prepare(at, restitution_e, s, k, runs)))
    return out


def _cost(job: ds.Job) -> dict:
    summary = Path(job.workdir) / "heap.json"
    if not summary.exists():
        return {}
    h = json.loads(summary.read_text())
    return {"core_s": float(h["wall_time_s"]) * int(h.get("ranks", 1)), "steps": h["steps"],
            "n_inserted": h["n_inserted"], "n_on_base": h["n_on_base"]}


def run_series(root: Path, scale: str, measured_path: Path, restitution_csvs: list[str], runs: Path, out: Path,
               particles: list[int] | None = None, n_seeds: int | None = None, workers: int = 1) -> pd.DataFrame:
    """Run (or take from the cache) every heap of the series; write and return the table."""
    data = measured.load_measured(measured_path, root)
    tables, _, e = ds._setup(root, scale, restitution_csvs)
    dscale = tables["scale"]["diagnosis"]
    particles = list(particles or dscale.get("size_series") or [])
    if len(particles) < 3:
        raise config.TableError(f"{root}/decks/scales/{scale}.yaml: field 'diagnosis.size_series': at least three "
                                f"particle counts are needed to extrapolate in heap size (got {particles})")
    seeds = list(range(n_seeds if n_seeds is not None else dscale["seeds"]))
    settings = sorted({s for s in ds.measured_arrays(data).settings if s.kind == "heap"})
    if not settings:
        raise config.TableError(f"{measured_path}: no repose or segregation measurement: no heap to size")
    jobs = series_jobs(tables, e, settings, particles, seeds, runs)
    rows: list[dict] = []

    def record(stub: dict, job: ds.Job, obs: dict) -> None:
        rows.append({**stub, "key": job.key, **obs, **_cost(job)})
        table = pd.DataFrame(rows).sort_values(["rubber_fraction", "particles", "seed"])
        write_csv(table, out)
        print(f"[size series] {len(rows)}/{len(jobs)}: {stub['setting']}, {stub['particles']} particles, seed "
              f"{stub['seed']}", file=sys.stderr, flush=True)

    todo = []
    for stub, job in jobs:
        if ds.is_cached(job):
            record(stub, job, ds.execute(job)[0])
        else:
            todo.append((stub, job))
    if workers > 1 and len(todo) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
            futures = {pool.submit(ds.execute, job): (stub, job) for stub, job in todo}
            for f in as_completed(futures):
                stub, job = futures[f]
                record(stub, job, f.result()[0])
    else:
        for stub, job in todo:
            record(stub, job, ds.execute(job)[0])
    return pd.DataFrame(rows).sort_values(["rubber_fraction", "particles", "seed"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m post.size_series", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the series' heaps and write their table")
    r.add_argument("--root", type=Path, default=Path("."))
    r.add_argument("--scale", default="default")
    r.add_argument("--measured", type=Path, required=True)
    r.add_argument("--restitution", nargs="+", required=True)
    r.add_argument("--runs", type=Path, required=True)
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--particles", type=int, nargs="+")
    r.add_argument("--seeds", type=int)
    r.add_argument("--workers", type=int, default=1)
    args = ap.parse_args(argv)
    try:
        run_series(args.root.resolve(), args.scale, args.measured, args.restitution, args.runs, args.out,
                   args.particles, args.seeds, args.workers)
    except (config.TableError, measured.MeasuredDataError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
