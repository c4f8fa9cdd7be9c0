"""Workflow steps of the repose study (rules in ``rules/repose.smk``).

    python -m post.repose_study heap      --scale S --case ID --seed K --restitution CSV... --runs DIR [--calibration JSON...] --out JSON
    python -m post.repose_study calibrate --scale S --case ID --restitution CSV... --runs DIR --out JSON [--figure PNG]
    python -m post.repose_study size      --scale S --restitution CSV... --runs DIR --out CSV --figure PNG
    python -m post.repose_study summarize --scale S --heaps JSON... [--calibration JSON...] --out CSV --figure PNG --methods CSV

One heap is one sample: the summary reports per case the mean over seeds with a 95 % interval
(Student t) of every operator's angle (slicing, slicing by the paper's circle rule, cone fit on
the slicing band, the laboratory's 2H/D), and ``--methods`` the paired differences between them.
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

from post.restitution import restitution_of  # re-exported: the studies' import of it
from post import cli, config, heap, repose
from post.dumps import read_dump
from post.stats import mean_ci95
from post.liggghts import LiggghtsError
from post.io import write_csv, write_json
from post.plotting import pyplot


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
    positions, radii, _ = read_dump(workdir / "final.vtk")
    about = {"case": case_id, "seed": seed, "workdir": str(workdir),
             "rolling_friction": ";".join(f"{m}={v:.4g}" for m, v in rolling.items())}
    # A heap without a slope (a layer, a plateau) is flagged, its angles null: never a number in a mean.
    result = repose.measure_repose(positions, radii, disagreement_threshold_deg=rep["analysis"]["disagreement_deg"])
    if not result.no_slope:
        repose.plot_slicing(result, workdir / "slicing.png")
    return {**about, **summary, **result.to_dict()}


ANGLE_KEYS = {"slicing": "angle_slicing_deg", "conefit": "angle_conefit_deg", "lab": "angle_lab_deg",
              "slicing_c2max": "angle_slicing_c2max_deg"}


def _angle(run: dict, operator: str) -> float:
    value = run.get(ANGLE_KEYS[operator])
    return math.nan if value is None else float(value)


def calibrate_rolling(tables: dict, case_id: str, restitution: dict, runs_root: Path, jobs: int = 1,
                      run=None) -> dict:
    """Rolling friction of a one-material case whose mean angle matches the measured angle.

    The angle is read by the operator the measurement was obtained with
    (``operator`` in ``decks/measured/repose.yaml``: ``lab`` for the paper's
    height-and-diameter reading). Each evaluation is the mean over the scale's
    seeds (the same seeds at every rolling friction: paired). A scan of
    ``rolling_friction_range``'s ends and the table's value finds a bracketing
    pair; regula falsi (Illinois) then stops when the mean angle is within
    ``angle_tolerance_deg`` of the target or after ``max_evaluations``. An
    evaluation with a heap without a slope has no mean angle: it counts as
    below any target (it has no flank), and the step next to it bisects. When no
    scanned pair encloses the target, the result says so (status
    ``unreachable``, with the reachable range) and reports no calibrated value.

    The interval (``ci95``; ``ci95_seed_noise`` without the measurement's
    uncertainty) is Fieller's inverse prediction (:mod:`post.calibration`) from
    the heaps of the evaluations nearest the solution; an end that reaches the
    range is None ("at least ..."). ``jobs`` heaps of one evaluation run side
    by side. ``run`` replaces :func:`run_case` (same arguments), for tests.
    """
    run = run or run_case
    rep, cal = tables["repose"], tables["repose"]["calibration"]
    case = next(c for c in rep["cases"] if c["id"] == case_id)
    (material,) = case["composition"]
    measured = tables["measured_repose"]["angles_deg"][case["measured"]]
    target, operator = measured["value"], measured["operator"]
    seeds = range(tables["scale"]["repose"]["seeds"])
    evaluations = []

    def angle(rf: float) -> float:
        args = [(tables, case_id, k, restitution, runs_root, {material: rf}) for k in seeds]
        if jobs > 1:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                runs = list(pool.map(run, *zip(*args)))
        else:
            runs = [run(*a) for a in args]
        angles = [_angle(r, operator) for r in runs]
        n_flat = sum(bool(r.get("no_slope")) for r in runs)
        mean, ci = mean_ci95(angles) if n_flat == 0 else (math.nan, math.nan)
        evaluations.append({
            "rolling_friction": rf, f"angle_{operator}_deg": mean, f"angle_{operator}_ci95": ci,
            "n_no_slope": n_flat, "seeds": list(seeds), "angles": angles,
            **{f"angle_{op}_deg": float(np.mean([_angle(r, op) for r in runs])) if n_flat == 0 else math.nan
               for op in ANGLE_KEYS if op != operator},
        })
        shown = f"{mean:.2f} +- {ci:.2f} deg" if n_flat == 0 else f"no slope on {n_flat} of {len(runs)} heaps"
        print(f"[calibrate {case_id}] rolling friction {rf:.4f}: {operator} angle {shown} (target {target})",
              file=sys.stderr)
        return mean - target if n_flat == 0 else -math.inf

    # A first scan: the range's ends and the table's value. Rolling resistance saturates, so the
    # angle need not grow monotonically up to the range's end: look for a bracketing pair.
    lo, hi = cal["rolling_friction_range"]
    table_value = tables["materials"]["materials"][material]["rolling_friction"]
    scan = sorted({lo, hi, table_value} if lo < table_value < hi else {lo, hi})
    values = [angle(x) for x in scan]
    result = {"case": case_id, "material": material, "measured_deg": target, "operator": operator,
              "range": [lo, hi]}
    pairs = [(scan[i], values[i], scan[i + 1], values[i + 1]) for i in range(len(scan) - 1)
             if values[i] * values[i + 1] <= 0 or (math.isinf(values[i]) and values[i + 1] > 0)]
    best = min(zip(scan, values), key=lambda p: abs(p[1]))
    if abs(best[1]) <= cal["angle_tolerance_deg"]:
        pairs = []  # the scan already hit the target
    elif not pairs:
        finite = [v + target for v in values if math.isfinite(v)]
        reach = f"{min(finite):.1f}-{max(finite):.1f} deg" if finite else "no slope at any value"
        result.update(status="unreachable", rolling_friction=None, ci95=None, ci95_seed_noise=None,
                      message=f"no rolling friction in [{lo}, {hi}] reaches {target} deg by the {operator} "
                              f"operator: the angle spans {reach} at this scale")
    if pairs:
        lo, f_lo, hi, f_hi = pairs[0]
        side = 0
        while abs(best[1]) > cal["angle_tolerance_deg"] and len(evaluations) < cal["max_evaluations"]:
            if math.isfinite(f_lo) and math.isfinite(f_hi):
                x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            else:
                x = 0.5 * (lo + hi)  # no slope at one end: its angle is not a number to interpolate
            f_x = angle(x)
            if abs(f_x) < abs(best[1]):
                best = (x, f_x)
            if f_x * f_hi < 0:
                lo, f_lo = hi, f_hi
                side = 0
            else:
                f_lo = f_lo / 2 if side == -1 and math.isfinite(f_lo) else f_lo  # Illinois: halve the retained end
                side = -1
            hi, f_hi = x, f_x
    if "status" not in result:
        converged = abs(best[1]) <= cal["angle_tolerance_deg"]
        result.update(status="calibrated" if converged else "not_converged", rolling_friction=best[0],
                      **{f"angle_{operator}_deg": best[1] + target})
        result.update(calibration_interval(evaluations, best[0], target, measured["uncertainty"],
                                           cal["rolling_friction_range"]))
        result["message"] = (f"rolling friction {best[0]:.4f} gives {best[1] + target:.2f} deg by the {operator} "
                             f"operator (target {target}); {result['interval_text']}")
    result["evaluations"] = evaluations
    print(f"[calibrate {case_id}] {result['message']}", file=sys.stderr)
    return result


def calibration_interval(evaluations: list[dict], best: float, target: float, target_sd: float,
                         bounds: list[float]) -> dict:
    """Fieller interval of the calibrated rolling friction from the evaluations nearest ``best``.

    Uses the evaluations with a mean angle (no heap without a slope), the three
    nearest ``best`` in rolling friction (at least two): local linearity, since
    rolling resistance saturates over the whole range. The interval is searched
    over their span only; an end that reaches the span is None ("at least" the
    lower end when the angle is flat up to the largest rolling friction used).
    """
    from post.calibration import inverse_prediction

    usable = sorted((e for e in evaluations if e["n_no_slope"] == 0), key=lambda e: abs(e["rolling_friction"] - best))
    near = usable[:3]
    if len({e["rolling_friction"] for e in near}) < 2:
        return {"ci95": None, "ci95_seed_noise": None, "interval_text": "no interval: fewer than two evaluations"}
    x = np.concatenate([[e["rolling_friction"]] * len(e["angles"]) for e in near])
    y = np.concatenate([e["angles"] for e in near])
    seed = np.concatenate([e["seeds"] for e in near])
    # searched only over the span of the evaluations used: a straight line extrapolated beyond
    # them, with its growing variance, would "reach" any target
    span = (max(bounds[0], float(x.min())), min(bounds[1], float(x.max())))
    noise = inverse_prediction(x, y, seed, target, 0.0, span)
    full = inverse_prediction(x, y, seed, target, target_sd, span)
    return {"ci95": list(full.ci95), "ci95_seed_noise": list(noise.ci95), "interval_inputs": list(full.inputs),
            "angle_slope_per_unit": full.slope, "angle_slope_se": full.slope_se,
            "interval_text": "95 % interval (seed noise and the measurement's uncertainty): "
                             + full.describe("rolling friction")
                             + "; seed noise alone: " + noise.describe("rolling friction")}


def summarize(tables: dict, heap_jsons: list[str], calibration_jsons: list[str] = ()) -> pd.DataFrame:
    """Per case: rolling friction, every operator's angle (mean, 95 % interval), seeds, flags, calibration.

    A case with a heap without a slope has no mean angle (NaN, ``n_no_slope`` > 0): dropping the
    flat heaps would bias the mean upwards.
    """
    runs = heap_table(heap_jsons)
    by_material = {c["material"]: c for c in (json.loads(Path(p).read_text()) for p in calibration_jsons)}
    measured = tables["measured_repose"]["angles_deg"]
    rows = []
    for case in tables["repose"]["cases"]:
        sub = runs[runs["case"] == case["id"]]
        if sub.empty:
            continue
        n_flat = int(sub["no_slope"].sum())
        angles = {}
        for op, key in ANGLE_KEYS.items():
            mean, ci = mean_ci95(sub[key]) if n_flat == 0 else (math.nan, math.nan)
            angles[key], angles[key.replace("_deg", "_ci95")] = mean, ci
        m = measured.get(case.get("measured") or "", {})
        rows.append({
            "case": case["id"], "material": "+".join(case["composition"]), "rolling_friction": sub["rolling_friction"].iloc[0],
            **angles,
            "methods_disagree": bool(abs(angles["angle_slicing_deg"] - angles["angle_conefit_deg"])
                                     > tables["repose"]["analysis"]["disagreement_deg"]),
            "n_methods_disagree": int(sub["methods_disagree"].sum()),
            "measured_deg": m.get("value", math.nan), "measured_operator": m.get("operator", ""),
            "n_seeds": len(sub), "n_no_slope": n_flat, "n_inserted_mean": sub["n_inserted"].mean(),
            "n_scattered_mean": sub["n_scattered"].mean(), "n_rolled_off_mean": sub["n_rolled_off"].mean(),
            "apex_height_mm_mean": 1e3 * sub["apex_height"].mean(), "lab_diameter_mm_mean": 1e3 * sub["lab_diameter"].mean(),
            "wall_time_s_mean": sub["wall_time_s"].mean(), "steps_mean": sub["steps"].mean(),
            "timestep_s": sub["timestep_s"].iloc[0], "particle_steps_per_s_mean": sub["particle_steps_per_s"].mean(),
            "ranks": int(sub["ranks"].iloc[0]),
            "calibration": ";".join(f"{m}={by_material.get(m, {}).get('status', 'table value')}" for m in case["composition"]),
            "calibration_message": " ".join(by_material.get(m, {}).get("message", "") for m in case["composition"]).strip(),
        })
    return pd.DataFrame(rows)


def heap_table(heap_jsons: list[str]) -> pd.DataFrame:
    """One row per heap (the heap JSONs); a heap without a slope has NaN angles."""
    runs = pd.DataFrame([json.loads(Path(p).read_text()) for p in heap_jsons])
    for key in ANGLE_KEYS.values():
        runs[key] = pd.to_numeric(runs[key], errors="coerce")
    return runs


METHOD_PAIRS = [("slicing", "conefit"), ("slicing", "lab"), ("conefit", "lab"), ("slicing", "slicing_c2max")]


def method_differences(runs: pd.DataFrame, threshold_deg: float) -> pd.DataFrame:
    """Per case and pair of operators: the paired difference over heaps (mean, 95 % interval, sd).

    ``runs``: :func:`heap_table`. Heaps without a slope are left out and counted. ``threshold_deg``:
    the slicing/cone-fit disagreement threshold; ``share_beyond_threshold`` is the share of heaps
    whose pair differs by more.
    """
    rows = []
    for case, sub in runs.groupby("case", sort=False):
        ok = sub[~sub["no_slope"].astype(bool)]
        for a, b in METHOD_PAIRS:
            diff = (ok[ANGLE_KEYS[a]] - ok[ANGLE_KEYS[b]]).to_numpy()
            mean, ci = mean_ci95(diff) if len(diff) >= 2 else (math.nan, math.nan)
            rows.append({"case": case, "pair": f"{a} - {b}", "mean_deg": mean, "ci95_deg": ci,
                         "sd_deg": float(np.std(diff, ddof=1)) if len(diff) >= 2 else math.nan,
                         "share_beyond_threshold": float(np.mean(np.abs(diff) > threshold_deg)) if len(diff) else math.nan,
                         "n_heaps": len(diff), "n_no_slope": int(len(sub) - len(ok))})
    return pd.DataFrame(rows)


def size_study(tables: dict, restitution: dict, runs_root: Path) -> pd.DataFrame:
    """Angle of repose against particle count for the scale's ``size_study`` (one case, fixed friction)."""
    spec = tables["scale"]["repose"]["size_study"]
    rows = []
    for n in spec["particles"]:
        for seed in range(spec["seeds"]):
            run = run_case(tables, spec["case"], seed, restitution, runs_root, particles=n)
            rows.append({key: run.get(key) for key in (
                "case", "seed", "rolling_friction", "n_requested", "n_inserted", *ANGLE_KEYS.values(),
                "apex_height", "lab_diameter", "no_slope", "t_settled_s", "wall_time_s", "steps", "particle_steps_per_s")})
            shown = ", ".join(f"{op} {_angle(run, op):.1f}" for op in ("slicing", "conefit", "lab"))
            print(f"[size study] {n} particles, seed {seed}: {shown} deg, {run['wall_time_s']:.0f} s", file=sys.stderr)
    return pd.DataFrame(rows)


def plot_size_study(frame: pd.DataFrame, path: Path) -> None:
    """Angle of repose and heap height against particle count."""
    plt = pyplot()

    fig, (ax, ax_h) = plt.subplots(1, 2, figsize=(10.0, 4.0), constrained_layout=True)
    ax.plot(frame["n_inserted"], frame["angle_slicing_deg"], "o", label="circle slicing")
    ax.plot(frame["n_inserted"], frame["angle_conefit_deg"], "s", mfc="none", label="cone fit")
    ax.plot(frame["n_inserted"], frame["angle_lab_deg"], "^", mfc="none", label="laboratory (2H/D)")
    ax.set(xscale="log", xlabel="particles in the heap", ylabel="angle of repose (deg)",
           title=f"{frame['case'].iloc[0]}, rolling friction {frame['rolling_friction'].iloc[0]}")
    ax.legend()
    ax_h.plot(frame["n_inserted"], 1e3 * frame["apex_height"], "o")
    ax_h.set(xscale="log", xlabel="particles in the heap", ylabel="heap height (mm)", title="heap height")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_summary(summary: pd.DataFrame, path: Path) -> None:
    """Angle of repose per case, both methods, with 95 % intervals."""
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(6.0, 4.0), constrained_layout=True)
    x = np.arange(len(summary))
    shown = (("angle_slicing_deg", "o", "circle slicing (paper's method)"),
             ("angle_slicing_c2max_deg", "D", "slicing, paper's circle rule (max C2)"),
             ("angle_conefit_deg", "s", "cone fit (slicing band)"),
             ("angle_lab_deg", "^", "laboratory (2H/D)"))
    for k, (key, marker, label) in enumerate(shown):
        ax.errorbar(x + 0.12 * (k - 1.5), summary[key], yerr=summary[key.replace("_deg", "_ci95")], fmt=marker,
                    capsize=3, mfc="none" if k else None, label=label)
    ax.plot(x, summary["measured_deg"], "k*", ms=10, label="measured (paper; operator in the table)")
    ax.set_xticks(x, summary["case"])
    ax.set(ylabel="angle of repose (deg)", title="Funnel heaps: mean over seeds, 95 % interval")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_calibration(result: dict, path: Path) -> None:
    """The calibration's evaluations: every operator's mean angle against rolling friction, the
    calibrated operator's heaps, the target with its uncertainty, and the interval found."""
    plt = pyplot()

    operator = result["operator"]
    evals = sorted(result["evaluations"], key=lambda e: e["rolling_friction"])
    x = np.array([e["rolling_friction"] for e in evals])
    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    labels = {"lab": "laboratory (2H/D)", "slicing": "circle slicing", "conefit": "cone fit (slicing band)",
              "slicing_c2max": "slicing, max C2"}
    for op, label in labels.items():
        y = np.array([np.nan if e.get(f"angle_{op}_deg") is None else e[f"angle_{op}_deg"] for e in evals], float)
        style = dict(lw=2.0, marker="o") if op == operator else dict(lw=1.0, marker=".", alpha=0.7)
        ax.plot(x, y, label=label + (" (calibrated against)" if op == operator else ""), **style)
    for e in evals:
        seeds = [a for a in e["angles"] if a is not None]
        ax.plot([e["rolling_friction"]] * len(seeds), seeds, "k.", ms=3, alpha=0.5)
        if e["n_no_slope"]:
            ax.annotate("no slope", (e["rolling_friction"], 0), textcoords="offset points", xytext=(0, 4),
                        ha="center", fontsize=7)
    target = result["measured_deg"]
    ax.axhline(target, color="k", lw=1, ls="--", label=f"measured {target} deg")
    ci = result.get("ci95")
    if result.get("rolling_friction") is not None and ci:
        low = ci[0] if ci[0] is not None else min(result.get("interval_inputs", x))
        high = ci[1] if ci[1] is not None else max(result.get("interval_inputs", x))
        if np.isfinite(low) and np.isfinite(high):
            ax.axvspan(low, high, color="tab:green", alpha=0.12, label="95 % interval (open end: one-sided)")
    ax.set(xlabel="rolling friction", ylabel="angle of repose (deg)",
           title=f"{result['case']}: {result['status']}", ylim=(0, None))
    ax.legend(fontsize=7, loc="lower right")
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
    sub.choices["calibrate"].add_argument("--figure", help="the evaluations against the target (PNG)")
    h = sub.choices["heap"]
    h.add_argument("--seed", type=int, required=True)
    h.add_argument("--calibration", nargs="*", default=[], help="calibrated rolling frictions (JSON)")
    sub.choices["size"].add_argument("--figure", required=True)
    s = sub.choices["summarize"]
    s.add_argument("--heaps", nargs="+", required=True)
    s.add_argument("--figure", required=True)
    s.add_argument("--methods", required=True, help="paired differences between the operators (CSV)")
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
            result = calibrate_rolling(tables, args.case, restitution, Path(args.runs), jobs)
            if args.figure:
                plot_calibration(result, Path(args.figure))
            write_json(result, args.out)
        elif args.step == "size":
            frame = size_study(tables, restitution, Path(args.runs))
            plot_size_study(frame, Path(args.figure))
            write_csv(frame, args.out)
        else:
            summary = summarize(tables, args.heaps, args.calibration)
            plot_summary(summary, Path(args.figure))
            methods = method_differences(heap_table(args.heaps), tables["repose"]["analysis"]["disagreement_deg"])
            write_csv(methods, args.methods)
            write_csv(summary, args.out)
    except (config.TableError, LiggghtsError, ValueError, KeyError, OSError) as err:
        return cli.fail(str(err), f"{parser.prog} {args.step}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
