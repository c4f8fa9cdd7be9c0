"""Heap benchmarks: settling-based stopping, throughput, and the time spent outside LIGGGHTS.

    python benchmarks/bench_heap.py [--case rubber] [--particles 1500] [--seed 0]

1. The same heap (same seeds) twice: once stopped by the settling test, once for a fixed
   duration (twice the settled time). From the fixed run's VTK snapshots, the moment the heap
   actually came to rest is the first snapshot after which no particle on the base moves more
   than a tenth of the mean diameter any more; prints both simulated and wall times, and how
   far the settling stop is from that moment (target: within 15 %).
2. Throughput of the settling run: particle-steps per second, simulated and wall time.
3. The whole workflow step (`python -m post.repose_study heap`, which renders the deck, runs
   LIGGGHTS and measures the angle) against LIGGGHTS's own wall time: the fraction spent
   outside LIGGGHTS (target under 5 %). Snakemake's own scheduling adds about a second per job.
Prints figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyvista as pv

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from post import config, heap  # noqa: E402


def snapshots(workdir: Path) -> list[tuple[int, Path]]:
    files = [p for p in (workdir / "snapshots").glob("heap_*.vtk") if "boundingBox" not in p.name]
    return sorted((int(p.stem.split("_")[-1]), p) for p in files)


def rest_time(workdir: Path, timestep: float, t_open: float, tolerance: float) -> float:
    """First snapshot time after the plate opened from which no particle moves more than ``tolerance`` (m)."""
    frames = []
    for step, path in snapshots(workdir):
        if step * timestep < t_open:
            continue
        mesh = pv.read(path)
        frames.append((step * timestep, dict(zip(mesh["id"].astype(int), np.asarray(mesh.points, dtype=float)))))
    final_t, final = frames[-1]
    for t, frame in frames:
        common = [i for i in final if i in frame]
        moved = max(np.linalg.norm(final[i] - frame[i]) for i in common)
        if moved < tolerance:
            return t
    return final_t


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--case", default="rubber")
    parser.add_argument("--particles", type=int, default=1500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    loaded = config.load_tables(ROOT, "smoke")
    rep, mats = loaded["repose"], loaded["materials"]
    case = next(c for c in rep["cases"] if c["id"] == args.case)
    calibration = ROOT / "results/restitution/calibration.csv"
    if calibration.exists():
        import pandas as pd

        cal = pd.read_csv(calibration)
        restitution = dict(zip(cal[cal.mapping == "calibrated"].material, cal[cal.mapping == "calibrated"].e_input))
    else:
        restitution = {"sand": 0.70, "rubber": 0.29}
    work = Path(tempfile.mkdtemp(prefix="bench_heap_"))

    settle_ctx = heap.heap_context(case, rep["heap"], rep["funnel"], mats, restitution, args.particles, args.seed, ranks=2)
    settled = heap.run_heap(work / "settling", settle_ctx, rep["funnel"], rep["heap"]["min_insert_fraction"])
    duration = 2.0 * (settled["t_settled_s"] - settled["t_plate_removed_s"])
    fixed_heap = dict(rep["heap"], discharge=dict(rep["heap"]["discharge"], max_time=duration))
    fixed_ctx = heap.heap_context(case, fixed_heap, rep["funnel"], mats, restitution, args.particles, args.seed, ranks=2)
    fixed_ctx["stop_on_settling"] = False
    fixed = heap.run_heap(work / "fixed", fixed_ctx, rep["funnel"], rep["heap"]["min_insert_fraction"])
    mean_d = float(np.mean(rep["heap"]["particle_diameters"]))
    t_rest = rest_time(work / "fixed", fixed_ctx["timestep"], fixed["t_plate_removed_s"], 0.1 * mean_d)
    t_open = settled["t_plate_removed_s"]
    print(f"heap: {args.case}, {settled['n_inserted']} particles, seed {args.seed}, 2 MPI ranks")
    print(f"settling stop : simulated {settled['t_settled_s']:.3f} s, wall {settled['wall_time_s']:.1f} s")
    print(f"fixed duration: simulated {fixed['t_settled_s']:.3f} s, wall {fixed['wall_time_s']:.1f} s")
    print(f"came to rest at t = {t_rest:.3f} s (snapshots every {rep['heap']['snapshot_interval']} s); "
          f"settling stop at {settled['t_settled_s']:.3f} s: discharge time off by "
          f"{100 * (settled['t_settled_s'] - t_rest) / (t_rest - t_open):+.1f} % (target within 15 %)")
    print(f"throughput: {settled['particle_steps_per_s'] / 1e6:.2f} million particle-steps/s, "
          f"{settled['steps']} steps, simulated {settled['t_settled_s']:.3f} s, wall {settled['wall_time_s']:.1f} s")

    # the whole workflow step against LIGGGHTS's share
    calib = work / "calibration.csv"
    import pandas as pd

    pd.DataFrame([{"material": m, "mapping": "calibrated", "e_input": e} for m, e in restitution.items()]).to_csv(calib, index=False)
    out = work / "step.json"
    start = time.monotonic()
    subprocess.run([sys.executable, "-m", "post.repose_study", "heap", "--scale", "smoke", "--case", args.case,
                    "--seed", "7", "--restitution", str(calib), "--runs", str(work / "step"), "--out", str(out)],
                   cwd=ROOT, check=True)
    total = time.monotonic() - start
    inside = json.loads(out.read_text())["wall_time_s"]
    print(f"workflow step: {total:.1f} s in all, LIGGGHTS {inside:.1f} s: "
          f"{100 * (total - inside) / total:.1f} % outside LIGGGHTS (rendering, angle measurement, Python start-up; target < 5 %)")
    overhead_of_finished_jobs()
    return 0


def overhead_of_finished_jobs() -> None:
    """Snakemake's benchmark of each finished heap job against LIGGGHTS's own wall time."""
    import pandas as pd

    rows = []
    for bench in sorted((ROOT / "results/benchmarks/repose").glob("*/seed*.tsv")):
        heap_json = ROOT / "results/repose/heaps" / bench.parent.name / f"{bench.stem}.json"
        if not heap_json.exists():
            continue
        job_s = float(pd.read_csv(bench, sep="\t")["s"].iloc[0])
        inside = json.loads(heap_json.read_text())["wall_time_s"]
        if inside < job_s:  # jobs that reused a finished heap ran no LIGGGHTS
            rows.append((bench.parent.name, bench.stem, job_s, inside, 100 * (job_s - inside) / job_s))
    if rows:
        print("finished default-scale heap jobs (results/benchmarks/repose): job wall time, LIGGGHTS wall time, outside")
        for case, seed, job_s, inside, pct in rows:
            print(f"  {case:8s} {seed:6s} {job_s:7.1f} s {inside:7.1f} s {pct:5.1f} %")


if __name__ == "__main__":
    sys.exit(main())
