"""Workflow steps of the repose study (rules in ``rules/repose.smk``).

    python -m post.repose_study heap      --scale S --case ID --seed K --restitution CSV --workdir DIR --out JSON
    python -m post.repose_study summarize --scale S --heaps JSON... --out CSV --figure PNG

One heap is one sample: the summary reports per case the mean over seeds with a 95 % interval
(Student t).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from post import config, heap, repose
from post.liggghts import LiggghtsError
from post.restitution_study import write_csv


def restitution_of(calibration_csv: str | Path, mapping: str) -> dict[str, float]:
    """Material -> input restitution under ``mapping`` from the restitution study's table."""
    table = pd.read_csv(calibration_csv)
    rows = table[table["mapping"] == mapping]
    if rows.empty:
        raise ValueError(f"{calibration_csv}: no rows for restitution mapping {mapping!r}")
    return dict(zip(rows["material"], rows["e_input"]))


def run_case(tables: dict, case_id: str, seed: int, restitution: dict, workdir: Path) -> dict:
    """Run one heap and measure its angle of repose by both methods."""
    rep, scale = tables["repose"], tables["scale"]["repose"]
    case = next(c for c in rep["cases"] if c["id"] == case_id)
    context = heap.heap_context(case, rep["heap"], rep["funnel"], tables["materials"], restitution,
                                scale["particles"], seed, ranks=scale["ranks"])
    summary = heap.run_heap(workdir, context, rep["funnel"], rep["heap"]["min_insert_fraction"])
    positions, radii, _ = repose.read_dump(workdir / "final.vtk")
    result = repose.measure_repose(positions, radii)
    repose.plot_slicing(result, workdir / "slicing.png")
    return {"case": case_id, "seed": seed, **summary, **result.to_dict()}


def mean_ci95(values) -> tuple[float, float]:
    """Mean and half-width of its 95 % confidence interval (Student t; NaN for one value)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n < 2:
        return float(values.mean()), math.nan
    return float(values.mean()), float(stats.t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n))


def summarize(tables: dict, heap_jsons: list[str]) -> pd.DataFrame:
    """Per case: materials' rolling friction, both angles (mean, 95 % interval), seeds, flags."""
    runs = pd.DataFrame([json.loads(Path(p).read_text()) for p in heap_jsons])
    mats = tables["materials"]["materials"]
    rows = []
    for case in tables["repose"]["cases"]:
        sub = runs[runs["case"] == case["id"]]
        if sub.empty:
            continue
        slicing, slicing_ci = mean_ci95(sub["angle_slicing_deg"])
        conefit, conefit_ci = mean_ci95(sub["angle_conefit_deg"])
        rolling = ";".join(f"{m}={case.get('overrides', {}).get(m, {}).get('rolling_friction', mats[m]['rolling_friction'])}"
                           for m in case["composition"])
        rows.append({
            "case": case["id"], "material": "+".join(case["composition"]), "rolling_friction": rolling,
            "angle_slicing_deg": slicing, "angle_slicing_ci95": slicing_ci,
            "angle_conefit_deg": conefit, "angle_conefit_ci95": conefit_ci,
            "methods_disagree": bool(abs(slicing - conefit) > 1.5),
            "measured_deg": tables["measured_repose"]["angles_deg"].get(case.get("measured") or "", {}).get("value", math.nan),
            "n_seeds": len(sub), "n_inserted_mean": sub["n_inserted"].mean(),
            "n_scattered_mean": sub["n_scattered"].mean(), "apex_height_mm_mean": 1e3 * sub["apex_height"].mean(),
            "wall_time_s_mean": sub["wall_time_s"].mean(),
        })
    return pd.DataFrame(rows)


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.repose_study")
    sub = parser.add_subparsers(dest="step", required=True)
    for name in ("heap", "summarize"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
        p.add_argument("--out", required=True)
    h = sub.choices["heap"]
    h.add_argument("--case", required=True)
    h.add_argument("--seed", type=int, required=True)
    h.add_argument("--restitution", required=True, help="results/restitution/calibration.csv")
    h.add_argument("--workdir", required=True)
    s = sub.choices["summarize"]
    s.add_argument("--heaps", nargs="+", required=True)
    s.add_argument("--figure", required=True)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "heap":
            mapping = tables["repose"]["heap"]["restitution_mapping"]
            result = run_case(tables, args.case, args.seed, restitution_of(args.restitution, mapping), Path(args.workdir))
            out = Path(args.out)
            tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
            tmp.write_text(json.dumps(result, indent=2))
            os.replace(tmp, out)
        else:
            summary = summarize(tables, args.heaps)
            plot_summary(summary, Path(args.figure))
            write_csv(summary, args.out)
    except (config.TableError, LiggghtsError, ValueError) as err:
        print(f"{parser.prog} {args.step}: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
