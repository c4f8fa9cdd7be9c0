"""Workflow steps of the segregation study (rules in ``rules/segregation.smk``).

    python -m post.segregation_study analyse   --scale S --heap JSON --outdir DIR --out JSON
    python -m post.segregation_study summarize --scale S --analyses JSON... --out CSV --figure PNG

A mixture heap of the repose study (same tables, same calibrated parameters) is truncated at mid
height and measured two ways: from the particle data (several estimators) and by DIP
(``post/dip.py``) of a rendering of the truncated heap seen from above.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

from post import config, repose, segregation
from post.io import write_csv, write_json
from post.stats import mean_ci95

#: Estimators written to the summary: method name -> key of ``segregation.analyse_heap``.
PARTICLE_METHODS = {"particles": "plan_view", "particles_volume_layer": "volume_layer", "particles_volume": "volume"}


def analyse(tables: dict, heap_json: Path, outdir: Path) -> dict:
    """Truncate one mixture heap, measure it from the particle data and by DIP of renderings."""
    from post import dip, render

    spec = tables["segregation"]
    run = json.loads(heap_json.read_text())
    case = next(c for c in tables["repose"]["cases"] if c["id"] == run["case"])
    types = [m for m in case["composition"] if case["composition"][m] > 0] + ["wall"]  # as post.heap numbers them
    sand_type = types.index(spec["sand_material"]) + 1
    positions, radii, type_ids = repose.read_dump(Path(run["workdir"]) / "final.vtk")
    in_heap = repose.split_heap(positions, radii)
    p, r, is_sand = positions[in_heap], radii[in_heap], type_ids[in_heap] == sand_type
    result = segregation.analyse_heap(p, r, is_sand, cut_fraction=spec["cut_fraction"])
    kept = segregation.truncate(p, r, result["z_cut"])
    outdir.mkdir(parents=True, exist_ok=True)
    size = (spec["render_size"], spec["render_size"])
    plotter = render.make_plotter(size)
    views = {
        "elevation_paper": (p, r, is_sand, "elevation", "paper"),
        "plan_paper": (p, r, is_sand, "plan", "paper"),
        "truncated_plan_paper": (p[kept], r[kept], is_sand[kept], "plan", "paper"),
        "truncated_plan_photo": (p[kept], r[kept], is_sand[kept], "plan", "photo"),
    }
    for name, (pp, rr, ss, view, palette) in views.items():
        rgb, pixels = render.render_heap(pp, rr, ss, view=view, palette=palette, window_size=size, plotter=plotter)
        render.save_png(rgb, outdir / f"{name}.png")
        if name == "truncated_plan_photo":
            found = dip.analyse_image(rgb, threshold=spec["dip"]["threshold"], background=spec["dip"]["background"])
            render.save_png(dip.overlay(rgb, found), outdir / "truncated_plan_dip_overlay.png")
            result["dip_render"] = found.to_dict()
            result["dip_render"]["radius_true_px"] = pixels.length_to_pixels(result["base_radius"])
    plotter.close()
    result.update(case=run["case"], seed=run["seed"], n_inserted=run["n_inserted"], workdir=run["workdir"],
                  **{k: run[k] for k in ("steps", "timestep_s", "wall_time_s", "particle_steps_per_s", "ranks")})
    return result


def rows_of(result: dict) -> list[dict]:
    """Summary rows of one analysed heap: one per method."""
    rows = []
    methods = {**PARTICLE_METHODS, "dip_render": "dip_render"}
    for method, key in methods.items():
        r = result[key]
        rows.append({"case": result["case"], "seed": result["seed"], "method": method,
                     "sand_fraction_inner": r["sand_fraction_inner"], "sand_fraction_outer": r["sand_fraction_outer"],
                     "Cs": r["Cs"], "base_radius_mm": 1e3 * result["base_radius"], "n_heap": result["n_heap"],
                     **{k: result[k] for k in ("steps", "timestep_s", "wall_time_s", "particle_steps_per_s", "ranks")}})
    return rows


def summarize(analyses: list[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per-heap rows and, per method, mean and 95 % interval over seeds."""
    rows = pd.DataFrame([row for path in analyses for row in rows_of(json.loads(Path(path).read_text()))])
    stats = []
    for (case, method), sub in rows.groupby(["case", "method"], sort=False):
        entry = {"case": case, "method": method, "n_seeds": len(sub)}
        for column in ("sand_fraction_inner", "sand_fraction_outer", "Cs"):
            entry[f"{column}_mean"], entry[f"{column}_ci95"] = mean_ci95(sub[column])
        stats.append(entry)
    return rows, pd.DataFrame(stats)


def plot_summary(stats: pd.DataFrame, paper: dict, path: Path) -> None:
    """Sand fractions of circle and ring per method (95 % intervals) beside the paper's values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.5), constrained_layout=True)
    for k, (region, label) in enumerate((("inner", "central circle"), ("outer", "peripheral ring"))):
        y = k * 1.0
        for j, row in enumerate(stats.itertuples()):
            ax.errorbar(getattr(row, f"sand_fraction_{region}_mean") * 100, y + 0.12 * (j + 1),
                        xerr=getattr(row, f"sand_fraction_{region}_ci95") * 100, fmt="o", capsize=3,
                        color=f"C{j}", label=row.method if k == 0 else None)
        key = f"sand_fraction_{region}"
        ax.errorbar(paper["measured"][key]["value"] * 100, y, xerr=paper["measured"][key]["uncertainty"] * 100,
                    fmt="k*", ms=12, capsize=3, label="paper, measured" if k == 0 else None)
        ax.errorbar(paper["simulated"][key]["value"] * 100, y, xerr=paper["simulated"][key]["uncertainty"] * 100,
                    fmt="kx", ms=10, capsize=3, label="paper, simulated" if k == 0 else None)
    ax.set_yticks([0.3, 1.3], ["central circle", "peripheral ring"])
    ax.set(xlabel="sand fraction (%)", title="Truncated mixture heap: sand fractions (mean over seeds, 95 % interval)")
    ax.legend(fontsize=8, loc="best")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.segregation_study")
    sub = parser.add_subparsers(dest="step", required=True)
    for name in ("analyse", "summarize"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
        p.add_argument("--out", required=True)
    sub.choices["analyse"].add_argument("--heap", required=True)
    sub.choices["analyse"].add_argument("--outdir", required=True)
    sub.choices["summarize"].add_argument("--analyses", nargs="+", required=True)
    sub.choices["summarize"].add_argument("--figure", required=True)
    sub.choices["summarize"].add_argument("--stats", required=True)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "analyse":
            write_json(analyse(tables, Path(args.heap), Path(args.outdir)), args.out)
        else:
            rows, stats = summarize(args.analyses)
            plot_summary(stats, tables["measured_segregation"], Path(args.figure))
            write_csv(stats, args.stats)
            write_csv(rows, args.out)
    except (config.TableError, ValueError, KeyError, OSError) as err:
        print(f"{parser.prog} {args.step}: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
