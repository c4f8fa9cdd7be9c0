"""Workflow steps of the segregation study (rules in ``rules/segregation.smk``).

    python -m post.segregation_study analyse   --scale S --heap JSON --outdir DIR --out JSON
    python -m post.segregation_study summarize --scale S --analyses JSON... --out CSV --figure PNG
    python -m post.segregation_study geometry  --scale S --dumps VTK... --out CSV [--shells CSV]

A mixture heap of the repose study (same tables, same calibrated parameters) is truncated at mid
height and measured two ways: from the particle data (several estimators) and by DIP
(``post/dip.py``) of a rendering of the truncated heap seen from above.  Its shape is recorded beside
(``post/segregation_geometry.py``): apex height, R, flank slopes, cut-face radius against R/2, centroid
offset, composition by depth below the free surface, the Cs of the same heap with shuffled labels and
Cs's sensitivity to R, the cut height and the centre.  ``geometry`` runs that part alone on any dumps
and prints the table.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import pandas as pd

from post import cli, config, repose, segregation
from post import segregation_geometry as geometry_
from post.dumps import read_dump
from post.io import write_csv, write_json
from post.plotting import pyplot
from post.stats import mean_ci95

#: Estimators written to the summary: method name -> key of ``segregation.analyse_heap``.
PARTICLE_METHODS = {"particles": "plan_view", "particles_volume_layer": "volume_layer", "particles_volume": "volume"}

#: Heap-level columns of the geometry record: column -> (key of ``HeapShape``, factor to the column's unit).
SHAPE_COLUMNS = {"apex_height_mm": ("height", 1e3), "cone_slope_deg": ("cone_slope_deg", 1.0),
                 "slope_upper_deg": ("slope_upper_deg", 1.0), "slope_lower_deg": ("slope_lower_deg", 1.0),
                 "toe_mm": ("toe", 1e3), "cut_face_radius_mm": ("cut_face_radius", 1e3),
                 "face_ratio": ("face_ratio", 1.0), "centroid_offset_mm": ("centroid_offset", 1e3)}
#: Sensitivity rows of ``segregation_geometry.cs_sensitivity`` -> column suffix: (vary, index among its rows).
SENSITIVITY_COLUMNS = {"R_minus_d": ("R", 0), "R_plus_d": ("R", 2), "cut_0.45": ("cut_fraction", 0),
                       "cut_0.55": ("cut_fraction", 2), "centroid": ("center", 1)}
#: Shells of the depth profile written as columns (depth 0-1, 1-2, 2-3 mean diameters).
SHELL_COLUMNS = 3


def _sand_type(tables: dict, case_id: str) -> int:
    """Type id of the sand in a repose case's dumps: its ingredients in order, numbered from 1 (as post.heap)."""
    case = next(c for c in tables["repose"]["cases"] if c["id"] == case_id)
    types = [m for m in case["composition"] if case["composition"][m] > 0] + ["wall"]
    return types.index(tables["segregation"]["sand_material"]) + 1


def geometry(p, r, is_sand, cut_fraction: float, *, n_shuffles: int = 200, seed: int = 0) -> dict:
    """The geometry record of one whole heap; a heap without a core is flagged (``has_core`` False), never measured."""
    try:
        return {"has_core": True, "core_problem": None,
                **geometry_.analyse_geometry(p, r, is_sand, cut_fraction=cut_fraction, n_shuffles=n_shuffles,
                                             seed=seed)}
    except geometry_.NoCoreError as err:
        return {"has_core": False, "core_problem": str(err),
                "shape": geometry_.heap_shape(p, r, cut_fraction=cut_fraction).to_dict()}


def geometry_columns(geo: dict | None, estimator: str | None) -> dict:
    """Flat columns of a geometry record for one estimator (NaN where absent, refused or not applicable).

    Heap level: ``has_core`` and :data:`SHAPE_COLUMNS`; ``sand_shell<k>`` the sand volume fraction
    ``k`` to ``k + 1`` mean diameters below the free surface.  Per estimator: ``Cs_shuffle_*`` (labels
    shuffled over the truncated heap: the shape's own Cs), ``Cs_depth_*`` (shuffled within depth
    shells: the Cs of the depth profile alone; ``mean``, 2.5 and 97.5 percentiles ``lo``/``hi``) and
    ``Cs_<sensitivity>`` (:data:`SENSITIVITY_COLUMNS`).
    """
    nan = math.nan
    shape = (geo or {}).get("shape") or {}
    out = {"has_core": (geo or {}).get("has_core", nan)}
    for column, (key, factor) in SHAPE_COLUMNS.items():
        value = shape.get(key)
        out[column] = nan if value is None else factor * value
    shells = (geo or {}).get("shells", {}).get("sand_fraction", [])
    for k in range(SHELL_COLUMNS):
        out[f"sand_shell{k}"] = shells[k] if k < len(shells) and shells[k] is not None else nan
    for prefix, key in (("Cs_shuffle", "shuffle_all"), ("Cs_depth", "shuffle_in_depth")):
        block = (geo or {}).get(key, {}).get(estimator or "", {})
        for stat in ("mean", "lo", "hi"):
            out[f"{prefix}_{stat}"] = block.get(stat, nan)
    rows = (geo or {}).get("sensitivity") or []
    for suffix, (vary, index) in SENSITIVITY_COLUMNS.items():
        picked = [row for row in rows if row["vary"] == vary]
        out[f"Cs_{suffix}"] = picked[index][estimator] if estimator and index < len(picked) else nan
    return out


def analyse(tables: dict, heap_json: Path, outdir: Path) -> dict:
    """Truncate one mixture heap, measure it from the particle data and by DIP of renderings."""
    from post import dip, render

    spec = tables["segregation"]
    run = json.loads(heap_json.read_text())
    case = next(c for c in tables["repose"]["cases"] if c["id"] == run["case"])
    sand_type = _sand_type(tables, case["id"])
    positions, radii, type_ids = read_dump(Path(run["workdir"]) / "final.vtk")
    in_heap = repose.split_heap(positions, radii)
    p, r, is_sand = positions[in_heap], radii[in_heap], type_ids[in_heap] == sand_type
    result = segregation.analyse_heap(p, r, is_sand, cut_fraction=spec["cut_fraction"])
    result["geometry"] = geometry(p, r, is_sand, spec["cut_fraction"], seed=int(run["seed"]))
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
    """Summary rows of one analysed heap: one per method, the geometry columns appended."""
    rows = []
    methods = {**PARTICLE_METHODS, "dip_render": "dip_render"}
    for method, key in methods.items():
        r = result[key]
        rows.append({"case": result["case"], "seed": result["seed"], "method": method,
                     "sand_fraction_inner": r["sand_fraction_inner"], "sand_fraction_outer": r["sand_fraction_outer"],
                     "Cs": r["Cs"], "base_radius_mm": 1e3 * result["base_radius"], "n_heap": result["n_heap"],
                     **{k: result[k] for k in ("steps", "timestep_s", "wall_time_s", "particle_steps_per_s", "ranks")},
                     # the rendering has no particle weights to shuffle: its geometry columns are NaN
                     **geometry_columns(result.get("geometry"), PARTICLE_METHODS.get(method))})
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


def _heap_label(dump: Path) -> tuple[str, int | None]:
    """Group and seed of a dump: ``.../runs/<variant>/<case>/n<N>/<tag>/seed<k>/final.vtk`` gives
    ``("<variant>/<case>/n<N>", k)``; elsewhere the grandparent directory's name and the seed or None."""
    parts = dump.parts
    seed_dir = dump.parent.name
    seed = int(seed_dir[4:]) if seed_dir.startswith("seed") and seed_dir[4:].isdigit() else None
    head = parts[parts.index("runs") + 1:-3] if "runs" in parts else (dump.parent.parent.name,)
    return "/".join(head), seed


def geometry_rows(dumps: list[str], sand_type: int, cut_fraction: float, *,
                  n_shuffles: int = 200) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Geometry of mixture heaps read from LIGGGHTS dumps.

    Returns one row per heap and estimator (``group, seed, dump, n_heap, estimator, Cs``, then
    :func:`geometry_columns`) and one row per heap and shell (``group, seed, region, shell,
    depth_lo_d, depth_hi_d`` in mean diameters, ``sand_fraction, n``; regions ``heap``, ``core``,
    ``ring`` as ``segregation_geometry.analyse_geometry``).  Shuffles are seeded by the heap's seed.
    """
    rows, shells = [], []
    for dump in map(Path, dumps):
        group, seed = _heap_label(dump)
        p, r, is_sand = heap_particles(dump, sand_type)
        heap_rows, heap_shells = heap_geometry_rows(p, r, is_sand, cut_fraction, group=group, seed=seed,
                                                    dump=str(dump), n_shuffles=n_shuffles)
        rows += heap_rows
        shells += heap_shells
    return pd.DataFrame(rows), pd.DataFrame(shells)


def heap_particles(dump, sand_type: int):
    """The heap body's particles of a LIGGGHTS dump: positions ``(N, 3)`` m, radii ``(N,)`` m and
    ``(N,)`` bool, true for particles of type ``sand_type`` (scattered particles left out)."""
    positions, radii, type_ids = read_dump(dump)
    in_heap = repose.split_heap(positions, radii)
    return positions[in_heap], radii[in_heap], type_ids[in_heap] == sand_type


def heap_geometry_rows(p, r, is_sand, cut_fraction: float, *, group, seed, dump: str,
                       n_shuffles: int = 200) -> tuple[list[dict], list[dict]]:
    """:func:`geometry_rows`'s rows of one heap given as arrays (:func:`heap_particles`)."""
    rows, shells = [], []
    geo = geometry(p, r, is_sand, cut_fraction, n_shuffles=n_shuffles, seed=seed or 0)
    for estimator in geometry_.ESTIMATORS:
        cs = geo["shuffle_all"][estimator]["Cs_real"] if geo["has_core"] else math.nan
        rows.append({"group": group, "seed": seed, "dump": dump, "n_heap": int(len(r)),
                     "estimator": estimator, "Cs": cs, **geometry_columns(geo, estimator),
                     "core_problem": geo["core_problem"]})
    if not geo["has_core"]:
        return rows, shells
    unit = geo["shape"]["mean_diameter"]
    for region in ("heap", "core", "ring"):
        block = geo["shells" if region == "heap" else f"shells_{region}"]
        for k, (lo, hi, w, n) in enumerate(zip(block["depth_lo"], block["depth_hi"], block["sand_fraction"],
                                               block["n"])):
            shells.append({"group": group, "seed": seed, "region": region, "shell": k, "depth_lo_d": lo / unit,
                           "depth_hi_d": hi / unit, "sand_fraction": math.nan if w is None else w, "n": n})
    return rows, shells


def geometry_report(rows: pd.DataFrame, shells: pd.DataFrame) -> str:
    """Markdown tables of :func:`geometry_rows`, means +- 95 % half-widths over the heaps of a group.

    1. The heaps' shape (refused heaps included: their shape is what refuses them).
    2. Per estimator: Cs; the shuffled-label Cs (mean, and the mean 95 % range of one heap's
       shuffles); the depth-only Cs (labels shuffled within depth shells) and the remainder
       ``Cs - depth-only``, the part of Cs the depth profile does not explain; then the paired
       changes of Cs when R, the cut or the centre moves.
    3. The sand fraction (%) by depth below the free surface, whole heap and truncated core / ring.
    """
    def fmt(values, scale=1.0, digits=3, sign="+"):
        v = pd.to_numeric(pd.Series(values), errors="coerce").dropna().to_numpy() * scale
        if len(v) == 0:
            return "-"
        mean, half = mean_ci95(v)
        return f"{mean:{sign}.{digits}f}" + ("" if math.isnan(half) else f" +- {half:.{digits}f}")

    def plain(values, digits):
        return fmt(values, digits=digits, sign="")

    out = ["| group | heaps | refused | apex height (mm) | cone slope (deg) | upper / lower slope (deg) | toe (mm) "
           "| cut face / (R/2) | centroid offset (mm) |", "|---|---|---|---|---|---|---|---|---|"]
    for group, sub in rows.groupby("group", sort=False):
        heap = sub.drop_duplicates("dump")
        refused = int((heap["has_core"] != True).sum())  # noqa: E712 -- NaN for absent records
        out.append(f"| {group} | {len(heap)} | {refused} | {plain(heap['apex_height_mm'], 1)} "
                   f"| {plain(heap['cone_slope_deg'], 1)} | {plain(heap['slope_upper_deg'], 1)} / "
                   f"{plain(heap['slope_lower_deg'], 1)} | {fmt(heap['toe_mm'], digits=1)} "
                   f"| {plain(heap['face_ratio'], 2)} | {plain(heap['centroid_offset_mm'], 2)} |")
    for problem in rows.drop_duplicates("dump")["core_problem"].dropna().unique():
        out.append(f"\nrefused: {problem}")
    out += ["", "| group | estimator | Cs | shuffled labels [95 % range] | depth only | Cs - depth only "
            "| R - d | R + d | cut 0.45 | cut 0.55 | centre on centroid |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    ok = rows[rows["has_core"] == True]  # noqa: E712
    # groups that differ only in their variant ("<variant>/<case>/n<N>") pooled as "all/<case>/n<N>"
    tail = ok["group"].str.split("/", n=1).str[-1]
    shared = tail.map(ok.groupby(tail)["group"].nunique()) > 1
    pooled = ok[shared].assign(group="all/" + tail[shared])
    for (group, estimator), sub in pd.concat([ok, pooled]).groupby(["group", "estimator"], sort=False):
        delta = {c: fmt(sub[f"Cs_{c}"] - sub["Cs"]) for c in SENSITIVITY_COLUMNS}
        out.append(f"| {group} | {estimator} | {fmt(sub['Cs'])} | {fmt(sub['Cs_shuffle_mean'])} "
                   f"[{sub['Cs_shuffle_lo'].mean():+.3f}, {sub['Cs_shuffle_hi'].mean():+.3f}] "
                   f"| {fmt(sub['Cs_depth_mean'])} | {fmt(sub['Cs'] - sub['Cs_depth_mean'])} "
                   f"| {delta['R_minus_d']} | {delta['R_plus_d']} | {delta['cut_0.45']} | {delta['cut_0.55']} "
                   f"| {delta['centroid']} |")
    if len(shells):
        n_shells = int(shells["shell"].max()) + 1
        out += ["", "| group | region | " + " | ".join(f"{k}-{k + 1} d" for k in range(n_shells)) + " |",
                "|---|---|" + "---|" * n_shells]
        for (group, region), sub in shells.groupby(["group", "region"], sort=False):
            cells = [plain(sub.loc[sub["shell"] == k, "sand_fraction"] * 100.0, 1) for k in range(n_shells)]
            out.append(f"| {group} | {region} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def plot_summary(stats: pd.DataFrame, paper: dict, path: Path) -> None:
    """Sand fractions of circle and ring per method (95 % intervals) beside the paper's values."""
    plt = pyplot()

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
    for name in ("analyse", "summarize", "geometry"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
        p.add_argument("--out", required=True)
    sub.choices["analyse"].add_argument("--heap", required=True)
    sub.choices["analyse"].add_argument("--outdir", required=True)
    sub.choices["summarize"].add_argument("--analyses", nargs="+", required=True)
    sub.choices["summarize"].add_argument("--figure", required=True)
    sub.choices["summarize"].add_argument("--stats", required=True)
    sub.choices["geometry"].add_argument("--dumps", nargs="+", required=True)
    sub.choices["geometry"].add_argument("--shells")
    sub.choices["geometry"].add_argument("--shuffles", type=int, default=200)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "analyse":
            write_json(analyse(tables, Path(args.heap), Path(args.outdir)), args.out)
        elif args.step == "geometry":
            spec = tables["segregation"]
            rows, shells = geometry_rows(args.dumps, _sand_type(tables, spec["case"]), spec["cut_fraction"],
                                         n_shuffles=args.shuffles)
            write_csv(rows, args.out)
            if args.shells:
                write_csv(shells, args.shells)
            print(geometry_report(rows, shells))
        else:
            rows, stats = summarize(args.analyses)
            plot_summary(stats, tables["measured_segregation"], Path(args.figure))
            write_csv(stats, args.stats)
            write_csv(rows, args.out)
    except (config.TableError, ValueError, KeyError, OSError) as err:
        return cli.fail(str(err), f"{parser.prog} {args.step}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
