"""Speed-up of the heap shortcuts over the reference decks, each shortcut alone and all together.

    python benchmarks/bench_shortcuts.py [--case sand] [--particles 6000] [--seeds 1] [--scale default]

Runs the same heaps (same seeds, same packings) with the reference decks of
``decks/equivalence.yaml``, with each candidate shortcut alone (its ``bisect`` entries and the
cutoff-sized neighbour bins) and with the decks the studies use, 1-rank heaps two at a time, and prints per variant the LIGGGHTS steps, time step, wall time, particle-steps per second,
the share of pair, neighbour and other (walls, fixes) time, and the speed-ups over the reference
measured in this one run. Prints figures; asserts nothing. Whether the heaps stay the same is
the equivalence study's job (``results/equivalence/heap_shortcuts.csv``), not this benchmark's.
"""

from __future__ import annotations

import argparse
import copy
import re
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from post import config, heap  # noqa: E402
from post.equivalence_study import bisect_variants, procedure  # noqa: E402

def variants(tables: dict) -> dict[str, dict]:
    """Reference, each candidate of ``decks/equivalence.yaml``'s bisect alone, the bins alone, the studies' decks."""
    reference = procedure(tables, "reference")
    out = {"reference": reference}
    for name in bisect_variants(tables):
        out[f"{name} alone"] = procedure(tables, name)
    out["cutoff bins alone"] = {**copy.deepcopy(reference), "neighbor_bins": "cutoff"}
    out["the studies' decks"] = procedure(tables, "shortcut")
    return out


def loop_shares(screen: Path) -> dict[str, float]:
    """Seconds of LIGGGHTS's Pair, Neigh and Other time summed over every ``run`` of a screen."""
    text = screen.read_text(errors="replace")
    return {k: sum(float(v) for v in re.findall(rf"^{k}\s+time \(%\) = (\S+)", text, re.M))
            for k in ("Pair", "Neigh", "Other")}


def run_one(args: tuple) -> dict:
    name, block, tables, case_id, particles, seed, restitution, workdir = args
    rep = tables["repose"]
    case = next(c for c in rep["cases"] if c["id"] == case_id)
    context = heap.heap_context(case, block, rep["funnel"], tables["materials"], restitution, particles, seed, ranks=1)
    summary = heap.run_heap(workdir, context, rep["funnel"], rep["heap"]["min_insert_fraction"])
    return {"variant": name, "seed": seed, **summary, **loop_shares(workdir / "screen.txt")}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--case", default="sand")
    parser.add_argument("--particles", type=int, default=6000)
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--scale", default="default")
    args = parser.parse_args()
    tables = config.load_tables(ROOT, args.scale)
    calibration = ROOT / "results/restitution/calibration.csv"
    restitution = {"sand": 0.703, "rubber": 0.290}  # the default calibration's values, if none ran here
    if calibration.exists():
        import pandas as pd

        cal = pd.read_csv(calibration)
        cal = cal[cal.mapping == "calibrated"]
        restitution = dict(zip(cal.material, cal.e_input))
    work = Path(tempfile.mkdtemp(prefix="bench_shortcuts_"))
    jobs = [(name, block, tables, args.case, args.particles, seed, restitution, work / f"v{i}" / f"seed{seed}")
            for seed in range(args.seeds) for i, (name, block) in enumerate(variants(tables).items())]
    with ProcessPoolExecutor(max_workers=2) as pool:  # two 1-rank LIGGGHTS processes at a time
        results = list(pool.map(run_one, jobs))
    print(f"{args.case}, {args.particles} particles, {args.seeds} seed(s), 1 rank each, two at a time ({work})")
    print(f"{'variant':36s} {'steps':>8s} {'dt (s)':>9s} {'wall (s)':>9s} {'Mpart-steps/s':>13s} "
          f"{'pair/neigh/other %':>19s} {'speed-up steps':>14s} {'speed-up wall':>13s}")
    ref = {r["seed"]: r for r in results if r["variant"] == "reference"}
    for name in dict.fromkeys(r["variant"] for r in results):
        rows = [r for r in results if r["variant"] == name]
        steps = sum(r["steps"] for r in rows) / len(rows)
        wall = sum(r["wall_time_s"] for r in rows) / len(rows)
        rate = sum(r["particle_steps_per_s"] for r in rows) / len(rows) / 1e6
        loop = sum(r["Pair"] + r["Neigh"] + r["Other"] for r in rows)
        shares = "/".join(f"{100 * sum(r[k] for r in rows) / loop:.0f}" for k in ("Pair", "Neigh", "Other"))
        speed_steps = sum(ref[r["seed"]]["steps"] / r["steps"] for r in rows) / len(rows)
        speed_wall = sum(ref[r["seed"]]["wall_time_s"] / r["wall_time_s"] for r in rows) / len(rows)
        print(f"{name:36s} {steps:8.0f} {rows[0]['timestep_s']:9.3g} {wall:9.1f} {rate:13.2f} {shares:>19s} "
              f"{speed_steps:14.2f} {speed_wall:13.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
