"""Workflow steps of the equivalence study (rules in ``rules/equivalence.smk``).

    python -m post.equivalence_study heap      --scale S --variant shortcut|reference --case ID --seed K --restitution CSV... --runs DIR --out JSON
    python -m post.equivalence_study summarize --scale S --heaps JSON... --out CSV --cost CSV --figure PNG

Every case and seed is run twice: with the repose table's heap block (the shortcuts) and with
``decks/equivalence.yaml``'s reference procedure, the same seed giving the same packing. Each
observable is compared per seed (shortcut minus reference) by two one-sided tests against its
margin (``post.stats.tost_paired``); the shortcuts are accepted when every test passes.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from post import config, repose, segregation, stats
from post.io import write_csv, write_json
from post.liggghts import LiggghtsError
from post.repose_study import restitution_of, rolling_frictions, run_case

VARIANTS = ("reference", "shortcut")
#: observable -> (margin key, applies to mixtures only)
OBSERVABLES = {
    "angle_slicing_deg": False, "angle_conefit_deg": False, "apex_height_mm": False, "base_radius_mm": False,
    "rolled_off_fraction": False, "scattered_fraction": False, "Cs_plan_view": True, "Cs_volume": True,
}
COST = ("steps", "wall_time_s", "particle_steps_per_s", "timestep_s")


def procedure(tables: dict, variant: str) -> dict:
    """The heap block of one variant: the repose table's, or it with the reference's entries replaced."""
    block = copy.deepcopy(tables["repose"]["heap"])
    if variant == "reference":
        for key, value in tables["equivalence"]["reference"].items():
            if isinstance(value, dict):
                block[key] = {**block[key], **value}
            else:
                block[key] = value
    elif variant != "shortcut":
        raise ValueError(f"unknown variant {variant!r} (known: {', '.join(VARIANTS)})")
    return block


def measure(run: dict, case: dict, sand_material: str, cut_fraction: float) -> dict:
    """The compared observables of one heap (``run``: a ``repose_study.run_case`` result)."""
    out = {"angle_slicing_deg": math.nan, "angle_conefit_deg": math.nan, "apex_height_mm": math.nan,
           "base_radius_mm": math.nan, "Cs_plan_view": math.nan, "Cs_volume": math.nan}
    n = run["n_inserted"]
    out["rolled_off_fraction"] = run["n_rolled_off"] / n
    out["scattered_fraction"] = run["n_scattered"] / n
    if run["no_heap"]:
        return out
    out.update(angle_slicing_deg=run["angle_slicing_deg"], angle_conefit_deg=run["angle_conefit_deg"],
               apex_height_mm=1e3 * run["apex_height"])
    positions, radii, type_ids = repose.read_dump(Path(run["workdir"]) / "final.vtk")
    in_heap = repose.split_heap(positions, radii)
    p, r = positions[in_heap], radii[in_heap]
    types = [m for m in case["composition"] if case["composition"][m] > 0]
    if sand_material in types and len(types) > 1:
        is_sand = type_ids[in_heap] == types.index(sand_material) + 1
        result = segregation.analyse_heap(p, r, is_sand, cut_fraction=cut_fraction)
        out.update(base_radius_mm=1e3 * result["base_radius"], Cs_plan_view=result["plan_view"]["Cs"],
                   Cs_volume=result["volume"]["Cs"])
    else:
        out["base_radius_mm"] = 1e3 * segregation.heap_geometry(p, r)[1]
    return out


def run_variant(tables: dict, variant: str, case_id: str, seed: int, restitution: dict, runs_root: Path) -> dict:
    """One heap of one variant, measured; rolling friction is the materials table's value."""
    case = next(c for c in tables["repose"]["cases"] if c["id"] == case_id)
    rolling = rolling_frictions(tables, case, {})
    run = run_case(tables, case_id, seed, restitution, runs_root, rolling, procedure=procedure(tables, variant))
    seg = tables["segregation"]
    return {"variant": variant, "case": case_id, "seed": seed, "workdir": run["workdir"],
            "no_heap": run["no_heap"], "n_inserted": run["n_inserted"],
            **{k: run[k] for k in COST}, **measure(run, case, seg["sand_material"], seg["cut_fraction"])}


def summarize(tables: dict, heap_jsons: list[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per case and observable the paired TOST; per case the paired cost ratios."""
    runs = pd.DataFrame([json.loads(Path(p).read_text()) for p in heap_jsons])
    spec = tables["equivalence"]
    factor = tables["scale"]["equivalence"]["margin_factor"]
    rows, cost = [], []
    for case in spec["cases"]:
        ref = runs[(runs["case"] == case) & (runs["variant"] == "reference")].set_index("seed").sort_index()
        new = runs[(runs["case"] == case) & (runs["variant"] == "shortcut")].set_index("seed").sort_index()
        seeds = ref.index.intersection(new.index)
        if len(seeds) < 2:
            raise ValueError(f"case {case!r}: {len(seeds)} seeds ran with both variants; a paired test needs 2")
        ref, new = ref.loc[seeds], new.loc[seeds]
        mixture = len(next(c for c in tables["repose"]["cases"] if c["id"] == case)["composition"]) > 1
        for observable, mixtures_only in OBSERVABLES.items():
            if mixtures_only and not mixture:
                continue
            a, b = ref[observable].to_numpy(float), new[observable].to_numpy(float)
            ok = np.isfinite(a) & np.isfinite(b)
            row = {"case": case, "observable": observable, "n_seeds": len(seeds), "n_pairs": int(ok.sum()),
                   "n_excluded_no_heap": int((~ok).sum())}
            margin = spec["margins"][observable] * factor
            if ok.sum() < 2:
                rows.append({**row, "margin": margin, "verdict": "no heap: not tested"})
                continue
            test = stats.tost_paired(a[ok], b[ok], margin, spec["alpha"])
            rows.append({**row, **{("mean_reference" if k == "mean_a" else "mean_shortcut" if k == "mean_b" else k): v
                                   for k, v in test.to_dict().items()}})
        entry = {"case": case, "n_seeds": len(seeds)}
        for column in ("steps", "wall_time_s"):
            ratio, low, high = stats.paired_ratio(new[column], ref[column])
            entry[f"{column}_ratio"], entry[f"{column}_ratio_ci95_low"], entry[f"{column}_ratio_ci95_high"] = ratio, low, high
            entry[f"{column}_reference_mean"], entry[f"{column}_shortcut_mean"] = ref[column].mean(), new[column].mean()
        entry["particle_steps_per_s_reference_mean"] = ref["particle_steps_per_s"].mean()
        entry["particle_steps_per_s_shortcut_mean"] = new["particle_steps_per_s"].mean()
        entry["timestep_s_reference"], entry["timestep_s_shortcut"] = ref["timestep_s"].iloc[0], new["timestep_s"].iloc[0]
        cost.append(entry)
    table = pd.DataFrame(rows)
    accepted = bool((table["verdict"] == "equivalent").all())
    table["shortcuts_accepted"] = accepted
    return table, pd.DataFrame(cost)


def plot(table: pd.DataFrame, path: Path) -> None:
    """Paired differences in units of their margin: 90 % intervals against the +-1 band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tested = table[table["verdict"].isin(["equivalent", "not resolved", "different"])].reset_index(drop=True)
    fig, ax = plt.subplots(figsize=(7.0, 0.45 * len(tested) + 1.5), constrained_layout=True)
    y = np.arange(len(tested))[::-1]
    colors = {"equivalent": "C2", "not resolved": "C1", "different": "C3"}
    for yi, row in zip(y, tested.itertuples()):
        m = row.margin
        ax.errorbar(row.mean_difference / m, yi, xerr=[[(row.mean_difference - row.ci_low) / m],
                                                       [(row.ci_high - row.mean_difference) / m]],
                    fmt="o", color=colors[row.verdict], capsize=3)
    ax.axvspan(-1, 1, color="0.9", zorder=0)
    ax.axvline(0, color="0.5", lw=0.8)
    ax.set_yticks(y, [f"{r.case}: {r.observable} (margin {r.margin:g})" for r in tested.itertuples()], fontsize=8)
    ax.set(xlabel="shortcut - reference, in units of the margin (90 % interval)",
           title="Heap shortcuts: paired equivalence (grey: the margins)")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.equivalence_study")
    sub = parser.add_subparsers(dest="step", required=True)
    for name in ("heap", "summarize"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
        p.add_argument("--out", required=True)
    h = sub.choices["heap"]
    h.add_argument("--variant", choices=VARIANTS, required=True)
    h.add_argument("--case", required=True)
    h.add_argument("--seed", type=int, required=True)
    h.add_argument("--restitution", nargs="+", required=True)
    h.add_argument("--runs", required=True)
    s = sub.choices["summarize"]
    s.add_argument("--heaps", nargs="+", required=True)
    s.add_argument("--cost", required=True)
    s.add_argument("--figure", required=True)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "heap":
            restitution = restitution_of(args.restitution, tables["repose"]["heap"]["restitution_mapping"])
            write_json(run_variant(tables, args.variant, args.case, args.seed, restitution, Path(args.runs)), args.out)
        else:
            table, cost = summarize(tables, args.heaps)
            plot(table, Path(args.figure))
            write_csv(cost, args.cost)
            write_csv(table, args.out)
    except (config.TableError, LiggghtsError, ValueError, KeyError, OSError) as err:
        print(f"{parser.prog} {args.step}: error: {err!s}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
