"""Workflow steps of the repose study (rules in ``rules/repose.smk``).

    python -m post.repose_study heap      --scale S --case ID --seed K --restitution CSV... --runs DIR [--calibration JSON...] --out JSON
    python -m post.repose_study calibrate --scale S --case ID --restitution CSV... --runs DIR --out JSON
    python -m post.repose_study size      --scale S --restitution CSV... --runs DIR --out CSV --figure PNG
    python -m post.repose_study summarize --scale S --heaps JSON... [--calibration JSON...] --out CSV --figure PNG

One heap is one sample: the summary reports per case the mean over seeds with a 95 % interval
(Student t).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from post import config, heap, repose
from post.stats import mean_ci95
from post.liggghts import LiggghtsError
from post.io import write_csv, write_json


def restitution_of(calibration_csvs: list[str | Path], mapping: str) -> dict[str, float]:
    """Material -> input restitution under ``mapping`` from the restitution study's rows."""
    table = pd.concat([pd.read_csv(p) for p in calibration_csvs], ignore_index=True)
    rows = table[table["mapping"] == mapping]
    if rows.empty:
        raise ValueError(f"{', '.join(map(str, calibration_csvs))}: no rows for restitution mapping {mapping!r}")
    return dict(zip(rows["material"], rows["e_input"]))


def rolling_frictions(tables: dict, case: dict, calibrated: dict[str, float]) -> dict[str, float]:
    """Rolling friction of each material of ``case``: calibrated value, case override, or table value."""
    mats = tables["materials"]["materials"]
    out = {}
    for m in case["composition"]:
        out[m] = calibrated.get(m, case.get("overrides", {}).get(m, {}).get("rolling_friction", mats[m]["rolling_friction"]))
    return out


def run_dir(runs_root: Path, case_id: str, rolling: dict[str, float], particles: int, seed: int) -> Path:
    """Run directory of one heap: named by what varies, so calibration and study share heaps."""
    tag = "-".join(f"{m}{v:.4f}" for m, v in sorted(rolling.items()))
    return runs_root / case_id / f"n{particles}" / f"rf-{tag}" / f"seed{seed}"


def run_case(tables: dict, case_id: str, seed: int, restitution: dict, runs_root: Path,
             rolling: dict[str, float] | None = None, particles: int | None = None,
             procedure: dict | None = None) -> dict:
    """Run (or reuse) one heap and measure its angle of repose by both methods.

    ``procedure`` replaces the repose table's ``heap`` block (the equivalence study's reference).
    """
    rep, scale = tables["repose"], tables["scale"]["repose"]
    case = next(c for c in rep["cases"] if c["id"] == case_id)
    rolling = rolling or rolling_frictions(tables, case, {})
    particles = particles or scale["particles"]
    case = dict(case, overrides={m: dict(case.get("overrides", {}).get(m, {}), rolling_friction=v) for m, v in rolling.items()})
    context = heap.heap_context(case, procedure or rep["heap"], rep["funnel"], tables["materials"], restitution,
                                particles, seed, ranks=scale["ranks"])
    workdir = run_dir(runs_root, case_id, rolling, particles, seed)
    summary = heap.run_heap(workdir, context, rep["funnel"], rep["heap"]["min_insert_fraction"])
    positions, radii, _ = repose.read_dump(workdir / "final.vtk")
    about = {"case": case_id, "seed": seed, "workdir": str(workdir),
             "rolling_friction": ";".join(f"{m}={v:.4g}" for m, v in rolling.items())}
    try:
        result = repose.measure_repose(positions, radii, disagreement_threshold_deg=rep["analysis"]["disagreement_deg"])
    except ValueError as err:
        # The particles spread into a layer with no connected body at the axis: a heap with no
        # slope. Its angle is recorded as 0 (what a protractor would read), flagged as no_heap.
        in_heap = int(repose.split_heap(positions, radii).sum())
        return {**about, **summary, "no_heap": True, "no_heap_reason": str(err), "angle_slicing_deg": 0.0,
                "angle_conefit_deg": 0.0, "methods_disagree": False, "apex_height": 0.0,
                "n_heap": in_heap, "n_scattered": len(radii) - in_heap}
    repose.plot_slicing(result, workdir / "slicing.png")
    return {**about, **summary, "no_heap": False, **result.to_dict()}


def calibrate_rolling(tables: dict, case_id: str, restitution: dict, runs_root: Path, jobs: int = 1) -> dict:
    """Rolling friction of a one-material case whose mean slicing angle matches the measured angle.

    Each evaluation is the mean over the scale's seeds. A scan of ``rolling_friction_range``'s
    ends and the table's value finds a bracketing pair; regula falsi (Illinois) then stops when
    the mean angle is within ``angle_tolerance_deg`` of the target or after ``max_evaluations``.
    When no scanned pair encloses the target, the result says so (status ``unreachable``, with
    the reachable range) and reports no calibrated value. ``jobs`` heaps of one evaluation run
    side by side (each on the scale's ranks).
    """
    rep, cal = tables["repose"], tables["repose"]["calibration"]
    case = next(c for c in rep["cases"] if c["id"] == case_id)
    (material,) = case["composition"]
    target = tables["measured_repose"]["angles_deg"][case["measured"]]["value"]
    seeds = range(tables["scale"]["repose"]["seeds"])
    evaluations = []

    def angle(rf: float) -> float:
        args = [(tables, case_id, k, restitution, runs_root, {material: rf}) for k in seeds]
        if jobs > 1:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                runs = list(pool.map(run_case, *zip(*args)))
        else:
            runs = [run_case(*a) for a in args]
        mean, ci = mean_ci95([r["angle_slicing_deg"] for r in runs])
        evaluations.append({"rolling_friction": rf, "angle_slicing_deg": mean, "angle_slicing_ci95": ci,
                            "angle_conefit_deg": float(np.mean([r["angle_conefit_deg"] for r in runs]))})
        print(f"[calibrate {case_id}] rolling friction {rf:.4f}: slicing angle {mean:.2f} +- {ci:.2f} deg "
              f"(target {target})", file=sys.stderr)
        return mean - target

    # A first scan: the range's ends and the table's value. Rolling resistance saturates, so the
    # angle need not grow monotonically up to the range's end: look for a bracketing pair.
    lo, hi = cal["rolling_friction_range"]
    table_value = tables["materials"]["materials"][material]["rolling_friction"]
    scan = sorted({lo, hi, table_value} if lo < table_value < hi else {lo, hi})
    values = [angle(x) for x in scan]
    result = {"case": case_id, "material": material, "measured_deg": target, "range": [lo, hi]}
    pairs = [(scan[i], values[i], scan[i + 1], values[i + 1]) for i in range(len(scan) - 1)
             if values[i] * values[i + 1] <= 0]
    best = min(zip(scan, values), key=lambda p: abs(p[1]))
    if abs(best[1]) <= cal["angle_tolerance_deg"]:
        pairs = []  # the scan already hit the target
    elif not pairs:
        reach = [min(values) + target, max(values) + target]
        result.update(status="unreachable", rolling_friction=None,
                      message=f"no rolling friction in [{lo}, {hi}] reaches {target} deg: the slicing angle "
                              f"spans {reach[0]:.1f}-{reach[1]:.1f} deg at this scale")
    if pairs:
        lo, f_lo, hi, f_hi = pairs[0]
        side = 0
        while abs(best[1]) > cal["angle_tolerance_deg"] and len(evaluations) < cal["max_evaluations"]:
            x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            f_x = angle(x)
            if abs(f_x) < abs(best[1]):
                best = (x, f_x)
            if f_x * f_hi < 0:
                lo, f_lo = hi, f_hi
                side = 0
            else:
                f_lo = f_lo / 2 if side == -1 else f_lo  # Illinois: halve the retained end
                side = -1
            hi, f_hi = x, f_x
    if "status" not in result:
        converged = abs(best[1]) <= cal["angle_tolerance_deg"]
        result.update(status="calibrated" if converged else "not_converged", rolling_friction=best[0],
                      angle_slicing_deg=best[1] + target,
                      message=f"rolling friction {best[0]:.4f} gives {best[1] + target:.2f} deg (target {target})")
    result["evaluations"] = evaluations
    print(f"[calibrate {case_id}] {result['message']}", file=sys.stderr)
    return result


def summarize(tables: dict, heap_jsons: list[str], calibration_jsons: list[str] = ()) -> pd.DataFrame:
    """Per case: rolling friction used, both angles (mean, 95 % interval), seeds, flags, calibration."""
    runs = pd.DataFrame([json.loads(Path(p).read_text()) for p in heap_jsons])
    by_material = {c["material"]: c for c in (json.loads(Path(p).read_text()) for p in calibration_jsons)}
    rows = []
    for case in tables["repose"]["cases"]:
        sub = runs[runs["case"] == case["id"]]
        if sub.empty:
            continue
        slicing, slicing_ci = mean_ci95(sub["angle_slicing_deg"])
        conefit, conefit_ci = mean_ci95(sub["angle_conefit_deg"])
        rolling = sub["rolling_friction"].iloc[0]
        rows.append({
            "case": case["id"], "material": "+".join(case["composition"]), "rolling_friction": rolling,
            "angle_slicing_deg": slicing, "angle_slicing_ci95": slicing_ci,
            "angle_conefit_deg": conefit, "angle_conefit_ci95": conefit_ci,
            "methods_disagree": bool(abs(slicing - conefit) > tables["repose"]["analysis"]["disagreement_deg"]),
            "measured_deg": tables["measured_repose"]["angles_deg"].get(case.get("measured") or "", {}).get("value", math.nan),
            "n_seeds": len(sub), "n_no_heap": int(sub["no_heap"].sum()), "n_inserted_mean": sub["n_inserted"].mean(),
            "n_scattered_mean": sub["n_scattered"].mean(), "n_rolled_off_mean": sub["n_rolled_off"].mean(), "apex_height_mm_mean": 1e3 * sub["apex_height"].mean(),
            "wall_time_s_mean": sub["wall_time_s"].mean(), "steps_mean": sub["steps"].mean(),
            "timestep_s": sub["timestep_s"].iloc[0], "particle_steps_per_s_mean": sub["particle_steps_per_s"].mean(),
            "ranks": int(sub["ranks"].iloc[0]),
            "calibration": ";".join(f"{m}={by_material.get(m, {}).get('status', 'table value')}" for m in case["composition"]),
            "calibration_message": " ".join(by_material.get(m, {}).get("message", "") for m in case["composition"]).strip(),
        })
    return pd.DataFrame(rows)


def size_study(tables: dict, restitution: dict, runs_root: Path) -> pd.DataFrame:
    """Angle of repose against particle count for the scale's ``size_study`` (one case, fixed friction)."""
    spec = tables["scale"]["repose"]["size_study"]
    rows = []
    for n in spec["particles"]:
        for seed in range(spec["seeds"]):
            run = run_case(tables, spec["case"], seed, restitution, runs_root, particles=n)
            rows.append({key: run.get(key) for key in (
                "case", "seed", "rolling_friction", "n_requested", "n_inserted", "angle_slicing_deg", "angle_conefit_deg",
                "apex_height", "no_heap", "t_settled_s", "wall_time_s", "steps", "particle_steps_per_s")})
            print(f"[size study] {n} particles, seed {seed}: slicing {run['angle_slicing_deg']:.1f} deg, "
                  f"cone fit {run['angle_conefit_deg']:.1f} deg, {run['wall_time_s']:.0f} s", file=sys.stderr)
    return pd.DataFrame(rows)


def plot_size_study(frame: pd.DataFrame, path: Path) -> None:
    """Angle of repose and heap height against particle count."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax_h) = plt.subplots(1, 2, figsize=(10.0, 4.0), constrained_layout=True)
    ax.plot(frame["n_inserted"], frame["angle_slicing_deg"], "o", label="circle slicing")
    ax.plot(frame["n_inserted"], frame["angle_conefit_deg"], "s", mfc="none", label="cone fit")
    ax.set(xscale="log", xlabel="particles in the heap", ylabel="angle of repose (deg)",
           title=f"{frame['case'].iloc[0]}, rolling friction {frame['rolling_friction'].iloc[0]}")
    ax.legend()
    ax_h.plot(frame["n_inserted"], 1e3 * frame["apex_height"], "o")
    ax_h.set(xscale="log", xlabel="particles in the heap", ylabel="heap height (mm)", title="heap height")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_summary(summary: pd.DataFrame, path: Path) -> None:
    """Angle of repose per case, both methods, with 95 % intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0), constrained_layout=True)
    x = np.arange(len(summary))
    ax.errorbar(x - 0.1, summary["angle_slicing_deg"], yerr=summary["angle_slicing_ci95"], fmt="o", capsize=4,
                label="circle slicing (paper's method)")
    ax.errorbar(x + 0.1, summary["angle_conefit_deg"], yerr=summary["angle_conefit_ci95"], fmt="s", capsize=4,
                label="cone fit (independent)")
    ax.plot(x, summary["measured_deg"], "k*", ms=10, label="measured (paper)")
    ax.set_xticks(x, summary["case"])
    ax.set(ylabel="angle of repose (deg)", title="Funnel heaps: mean over seeds, 95 % interval")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def _calibrated(paths: list[str]) -> dict[str, float]:
    out = {}
    for p in paths or []:
        cal = json.loads(Path(p).read_text())
        # not converged within max_evaluations: the best value found is still the best estimate
        if cal["status"] in ("calibrated", "not_converged"):
            out[cal["material"]] = cal["rolling_friction"]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.repose_study")
    sub = parser.add_subparsers(dest="step", required=True)
    for name in ("heap", "calibrate", "summarize", "size"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
        p.add_argument("--out", required=True)
    for name in ("heap", "calibrate", "size"):
        p = sub.choices[name]
        if name != "size":
            p.add_argument("--case", required=True)
        p.add_argument("--restitution", nargs="+", required=True, help="restitution calibration rows (CSV)")
        p.add_argument("--runs", required=True, help="root directory of the heap runs")
    sub.choices["calibrate"].add_argument("--jobs", type=int, default=1, help="cores for heaps side by side")
    h = sub.choices["heap"]
    h.add_argument("--seed", type=int, required=True)
    h.add_argument("--calibration", nargs="*", default=[], help="calibrated rolling frictions (JSON)")
    sub.choices["size"].add_argument("--figure", required=True)
    s = sub.choices["summarize"]
    s.add_argument("--heaps", nargs="+", required=True)
    s.add_argument("--figure", required=True)
    s.add_argument("--calibration", nargs="*", default=[])
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step in ("heap", "calibrate", "size"):
            restitution = restitution_of(args.restitution, tables["repose"]["heap"]["restitution_mapping"])
        if args.step == "heap":
            case = next(c for c in tables["repose"]["cases"] if c["id"] == args.case)
            rolling = rolling_frictions(tables, case, _calibrated(args.calibration))
            write_json(run_case(tables, args.case, args.seed, restitution, Path(args.runs), rolling), args.out)
        elif args.step == "calibrate":
            jobs = max(1, args.jobs // tables["scale"]["repose"]["ranks"])
            write_json(calibrate_rolling(tables, args.case, restitution, Path(args.runs), jobs), args.out)
        elif args.step == "size":
            frame = size_study(tables, restitution, Path(args.runs))
            plot_size_study(frame, Path(args.figure))
            write_csv(frame, args.out)
        else:
            summary = summarize(tables, args.heaps, args.calibration)
            plot_summary(summary, Path(args.figure))
            write_csv(summary, args.out)
    except (config.TableError, LiggghtsError, ValueError, KeyError, OSError) as err:
        print(f"{parser.prog} {args.step}: error: {err!s}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
