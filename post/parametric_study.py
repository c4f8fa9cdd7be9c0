"""Workflow steps of the parametric study (rules in ``rules/parametric.smk``).

    python -m post.parametric_study heap      --scale S --key K --seed N --runs DIR --out JSON
    python -m post.parametric_study summarize --scale S --heaps JSON... --outdir DIR

A heap is one configuration (a pair of ingredients, ``post.parametric``) and one seed. Its
segregation coefficient Cs (Eq. 5) is that of ingredient A: the paper defines W_I and W_O as
VOLUME proportions of A in the inner core and the outer ring of the heap sliced at mid height,
so the reported Cs is the volume estimator of ``post.segregation`` (``Cs``); the plan-view area
estimator, what a photograph of the cut would give, is reported beside it (``Cs_plan_view``).
Every value is a mean over seeds with a 95 % Student-t interval.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from post import config, heap, parametric, repose, segregation
from post.io import write_csv, write_json
from post.stats import mean_ci95

#: Cs columns of a heap: name -> estimator of ``segregation.analyse_heap``.
ESTIMATORS = {"Cs": "volume", "Cs_plan_view": "plan_view"}


def study_configurations(tables: dict) -> list[dict]:
    """The configurations of ``decks/parametric.yaml`` at the scale's stiffness scale."""
    scale = tables["scale"]["parametric"]
    return parametric.configurations(tables["parametric"], scale["stiffness_scale"], scale["stiffness_check"])


def run_heap(tables: dict, key: str, seed: int, runs_root: Path) -> dict:
    """Run (or reuse) one configuration's heap and measure Cs of ingredient A."""
    configs = parametric.by_key(study_configurations(tables))
    if key not in configs:
        raise KeyError(f"no configuration of decks/parametric.yaml has key {key!r} at this scale")
    config_ = configs[key]
    scale = tables["scale"]["parametric"]
    context = parametric.heap_context({**config_, "id": key}, tables, scale["particles"], seed, ranks=scale["ranks"])
    workdir = runs_root / key / f"seed{seed}"
    summary = heap.run_heap(workdir, context, tables["repose"]["funnel"], tables["repose"]["heap"]["min_insert_fraction"])
    positions, radii, types = repose.read_dump(workdir / "final.vtk")
    in_heap = repose.split_heap(positions, radii)
    p, r, is_a = positions[in_heap], radii[in_heap], types[in_heap] == 1  # type 1 is A (post.heap numbering)
    analysis = segregation.analyse_heap(p, r, is_a, cut_fraction=tables["segregation"]["cut_fraction"])
    out = {"key": key, "ids": config_["ids"], "seed": seed, "workdir": str(workdir), "A": config_["A"], "B": config_["B"],
           **summary, "hard_particles": bool(context["props"]["hard_particles"]),
           "soft_particles": bool(context["props"]["soft_particles"]),
           "n_heap": analysis["n_heap"], "apex_height": analysis["apex_z"], "base_radius": analysis["base_radius"]}
    for column, estimator in ESTIMATORS.items():
        fractions = analysis[estimator]
        out[column] = fractions["Cs"]
        out[f"{column}_A_fraction_inner"] = fractions["sand_fraction_inner"]
        out[f"{column}_A_fraction_outer"] = fractions["sand_fraction_outer"]
    print(f"[parametric {key} seed {seed}] {', '.join(config_['ids'])}: Cs {out['Cs']:.3f} "
          f"(plan view {out['Cs_plan_view']:.3f}), {summary['wall_time_s']:.0f} s", file=sys.stderr)
    return out


# ---------------------------------------------------------------------- statistics


def linear_fit(x, y) -> dict:
    """Ordinary least squares ``y = X beta`` with 95 % Student-t intervals.

    ``x``: (n, p) regressors WITHOUT the intercept column (added here), ``y``: (n,).
    Returns ``beta`` (p+1,), ``ci95`` (p+1,) half-widths and ``dof``; intervals are NaN when
    there are no residual degrees of freedom.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float).T).T
    y = np.asarray(y, dtype=float)
    design = np.column_stack([np.ones(len(y)), x])
    beta, *_ = np.linalg.lstsq(design, y, rcond=None)
    dof = len(y) - design.shape[1]
    if dof <= 0:
        return {"beta": beta, "ci95": np.full(len(beta), math.nan), "dof": dof}
    residual = y - design @ beta
    sigma2 = float(residual @ residual) / dof
    cov = sigma2 * np.linalg.pinv(design.T @ design)
    return {"beta": beta, "ci95": stats.t.ppf(0.975, dof) * np.sqrt(np.diag(cov)), "dof": dof}


def welch_difference(a, b) -> tuple[float, float]:
    """Mean of ``a`` minus mean of ``b`` and its 95 % half-width (Welch-Satterthwaite)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = math.sqrt(va + vb)
    if se == 0:
        return float(a.mean() - b.mean()), 0.0
    dof = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    return float(a.mean() - b.mean()), float(stats.t.ppf(0.975, dof) * se)


# ------------------------------------------------------------------------- tables


def heap_rows(heap_jsons: list[str]) -> pd.DataFrame:
    """One row per heap JSON (key, seed, Cs estimators, cost)."""
    return pd.DataFrame([json.loads(Path(p).read_text()) for p in heap_jsons])


def per_configuration(configs: list[dict], heaps: pd.DataFrame) -> pd.DataFrame:
    """Per configuration: Cs mean and 95 % interval over seeds, both estimators, and cost."""
    rows = []
    for config_ in configs:
        sub = heaps[heaps["key"] == config_["key"]]
        if sub.empty:
            raise ValueError(f"configuration {config_['id']!r} (key {config_['key']}): no heap among the inputs")
        entry = {"id": config_["id"], "study": config_["study"], "key": config_["key"],
                 "differs_in": "+".join(parametric.differing_properties(config_)) or "nothing",
                 "stiffness_scale": config_["stiffness_scale"],
                 "density_ratio": config_["A"]["density"] / config_["B"]["density"],
                 "sliding_friction": config_["A"]["sliding_friction"]}
        for column in ESTIMATORS:
            entry[f"{column}_mean"], entry[f"{column}_ci95"] = mean_ci95(sub[column])
        entry.update(n_seeds=len(sub), timestep_s=float(sub["timestep_s"].iloc[0]), steps_mean=float(sub["steps"].mean()),
                     wall_time_s_mean=float(sub["wall_time_s"].mean()), wall_time_s_total=float(sub["wall_time_s"].sum()),
                     particle_steps_per_s_mean=float(sub["particle_steps_per_s"].mean()),
                     hard_particles=bool(sub["hard_particles"].iloc[0]), n_inserted_mean=float(sub["n_inserted"].mean()),
                     apex_height_mm_mean=1e3 * float(sub["apex_height"].mean()))
        rows.append(entry)
    return pd.DataFrame(rows)


def claims(table: pd.DataFrame, heaps: pd.DataFrame, configs: list[dict], paper: dict,
           estimator: str = "Cs") -> pd.DataFrame:
    """The paper's claims, each with the statistic that tests it and whether the runs support it.

    - density: per sliding friction, the OLS slope of per-heap Cs on the density ratio; supported
      when every slope's 95 % interval lies above 0.
    - friction: among density ratios above 1, the OLS coefficient of the sliding friction in
      ``Cs ~ 1 + ratio + friction``; supported when its interval lies below 0.
    - marginal: per Table 3 case whose ingredients have equal densities, Cs's interval contains 0.
    - stiffness: per stiffness scale of the check, the Welch difference of Cs from the grid's
      scale; supported when every interval contains 0.
    - paper case values: the paper's Cs inside this study's interval.

    ``estimator`` is the Cs column tested (``Cs``: volume, ``Cs_plan_view``: plan-view area).
    """
    heaps = heaps.assign(Cs=heaps[estimator].astype(float))
    rows = []

    def add(claim, statistic, estimate, ci95, supported, detail):
        rows.append({"estimator": estimator, "claim": claim, "statistic": statistic, "estimate": estimate, "ci95": ci95,
                     "low": estimate - ci95, "high": estimate + ci95, "supported": supported, "detail": detail})

    grid = [c for c in configs if c["study"] == "density_friction"]

    def heap_values(config_list):
        out = []
        for c in config_list:
            cs = heaps.loc[heaps["key"] == c["key"], "Cs"].to_numpy()
            out += [(c["density_ratio"], c["sliding_friction"], v) for v in cs]
        return np.array(out, dtype=float).reshape(-1, 3)

    frictions = sorted({c["sliding_friction"] for c in grid})
    slopes = []
    for fs in frictions:
        values = heap_values([c for c in grid if c["sliding_friction"] == fs])
        if len({v for v in values[:, 0]}) < 2:
            continue
        fit = linear_fit(values[:, 0], values[:, 2])
        slopes.append(fit["beta"][1] - fit["ci95"][1] > 0)
        add("Cs grows with the density ratio", f"slope dCs/d(ratio) at sliding friction {fs:g}", fit["beta"][1],
            fit["ci95"][1], bool(slopes[-1]), f"OLS over {len(values)} heaps, {fit['dof']} dof")
    if slopes:
        add("Cs grows with the density ratio", "all slopes above 0", math.nan, math.nan, bool(all(slopes)),
            f"{sum(slopes)} of {len(slopes)} friction levels")
    values = heap_values([c for c in grid if c["density_ratio"] > 1])
    if len({v for v in values[:, 1]}) >= 2 and len({v for v in values[:, 0]}) >= 1:
        regressors = values[:, :2] if len({v for v in values[:, 0]}) >= 2 else values[:, 1:2]
        fit = linear_fit(regressors, values[:, 2])
        i = regressors.shape[1]  # the friction coefficient is the last one
        add("higher sliding friction reduces Cs", "dCs/d(friction) in Cs ~ 1 + ratio + friction (ratios > 1)",
            fit["beta"][i], fit["ci95"][i], bool(fit["beta"][i] + fit["ci95"][i] < 0),
            f"OLS over {len(values)} heaps, {fit['dof']} dof")
    marginal = []
    for c in (c for c in configs if c["study"] == "table3"):
        if c["A"]["density"] != c["B"]["density"]:
            continue
        row = table[table["id"] == c["id"]].iloc[0]
        contains = bool(abs(row[f"{estimator}_mean"]) <= row[f"{estimator}_ci95"])
        marginal.append(contains)
        add("property differences other than density are marginal", f"Cs of {c['id']} ({row['differs_in']})",
            row[f"{estimator}_mean"], row[f"{estimator}_ci95"], contains, f"{row['n_seeds']} seeds; supported if the interval contains 0")
    if marginal:
        add("property differences other than density are marginal", "every such case consistent with 0", math.nan,
            math.nan, bool(all(marginal)), f"{sum(marginal)} of {len(marginal)} cases")
    check = [c for c in configs if c["study"] == "stiffness_check"]
    if len(check) >= 2:
        # the grid's own stiffness scale is always among the check's factors: the reference
        grid_scale = next(c["stiffness_scale"] for c in configs if c["study"] != "stiffness_check")
        reference = next(c for c in check if c["stiffness_scale"] == grid_scale)
        ref_cs = heaps.loc[heaps["key"] == reference["key"], "Cs"].to_numpy()
        same = []
        for c in check:
            if c["key"] == reference["key"]:
                continue
            diff, ci = welch_difference(heaps.loc[heaps["key"] == c["key"], "Cs"].to_numpy(), ref_cs)
            same.append(abs(diff) <= ci)
            add("stiffness scaling does not change Cs", f"Cs at stiffness x{c['stiffness_scale']:g} minus "
                f"x{reference['stiffness_scale']:g} ({c['case']})", diff, ci, bool(same[-1]),
                "Welch interval; supported if it contains 0")
    for case_id, value in paper.get("Cs", {}).items():
        row = table[table["id"] == case_id]
        if row.empty:
            continue
        row = row.iloc[0]
        add(f"the paper's Cs of {case_id}", f"this study's Cs minus the paper's {value:g}", row[f"{estimator}_mean"] - value,
            row[f"{estimator}_ci95"], bool(abs(row[f"{estimator}_mean"] - value) <= row[f"{estimator}_ci95"]),
            "supported if the paper's value lies inside this study's interval")
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------ figures


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


LABELS = {"Cs": "volume (the paper's definition)", "Cs_plan_view": "plan-view area (what a photograph sees)"}


def plot_table3(table: pd.DataFrame, paper: dict, path: Path) -> None:
    """Figure 15 analogue: Cs per Table 3 case, both estimators (mean over seeds, 95 % interval)."""
    plt = _pyplot()
    rows = table[table["study"] == "table3"]
    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    x = np.arange(len(rows))
    for j, column in enumerate(ESTIMATORS):
        ax.bar(x + 0.38 * (j - 0.5), 100 * rows[f"{column}_mean"], width=0.36, yerr=100 * rows[f"{column}_ci95"].fillna(0),
               capsize=4, color=f"C{j}", alpha=0.85, label=LABELS[column])
    for i, case_id in enumerate(rows["id"]):
        if case_id in paper.get("Cs", {}):
            ax.plot(i, 100 * paper["Cs"][case_id], "k*", ms=14, label="paper")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, [f"{i}\n({d})" for i, d in zip(rows["id"], rows["differs_in"])], fontsize=8)
    ax.set(ylabel="Cs of ingredient A (%)", title="Table 3 cases: segregation coefficient (Figure 15), 95 % intervals")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_density_friction(table: pd.DataFrame, path: Path) -> None:
    """Figure 16 analogue: Cs against the density ratio, one line per sliding friction, one panel
    per estimator."""
    plt = _pyplot()
    rows = table[table["study"] == "density_friction"]
    fig, axes = plt.subplots(1, len(ESTIMATORS), figsize=(11, 4.2), constrained_layout=True, sharey=True)
    for ax, column in zip(np.atleast_1d(axes), ESTIMATORS):
        for j, (fs, sub) in enumerate(rows.groupby("sliding_friction")):
            sub = sub.sort_values("density_ratio")
            ax.errorbar(sub["density_ratio"] + 0.04 * (j - 1), 100 * sub[f"{column}_mean"],
                        yerr=100 * sub[f"{column}_ci95"].fillna(0), fmt="o-", capsize=3, label=f"sliding friction {fs:g}")
        ax.axhline(0, color="k", lw=0.8)
        ax.set(xlabel="density ratio rho_A / rho_B", title=f"Cs by {LABELS[column]}")
        ax.legend(fontsize=8)
    np.atleast_1d(axes)[0].set_ylabel("Cs of ingredient A (%)")
    fig.suptitle("Density ratio against sliding friction (Figure 16): mean over seeds, 95 % intervals")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_stiffness_check(table: pd.DataFrame, path: Path) -> None:
    """Cs of the check's case against the stiffness scale (log axis)."""
    plt = _pyplot()
    rows = table[table["study"] == "stiffness_check"].sort_values("stiffness_scale")
    fig, ax = plt.subplots(figsize=(5.5, 4), constrained_layout=True)
    if not rows.empty:
        ax.errorbar(rows["stiffness_scale"], 100 * rows["Cs_mean"], yerr=100 * rows["Cs_ci95"].fillna(0), fmt="o-",
                    capsize=3, label="volume")
        ax.plot(rows["stiffness_scale"], 100 * rows["Cs_plan_view_mean"], "s--", label="plan-view area")
        ax.set_xscale("log")
        ax2 = ax.twinx()
        ax2.plot(rows["stiffness_scale"], rows["wall_time_s_mean"], "x:", color="0.4")
        ax2.set_ylabel("wall time per heap (s)", color="0.4")
        ax.legend(fontsize=8, loc="upper left")
    ax.set(xlabel="stiffness scale (factor on every ingredient modulus)", ylabel="Cs of ingredient A (%)",
           title="Stiffness scaling check")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_heaps(configs: list[dict], heaps: pd.DataFrame, cut_fraction: float, path: Path, size: int = 480) -> None:
    """Truncated heaps seen from above (A blue, B green), seed 0: Table 3's cases and the grid's
    lowest and highest density ratio at its lowest friction."""
    from post import render

    plt = _pyplot()
    grid = [c for c in configs if c["study"] == "density_friction"]
    shown = [c for c in configs if c["study"] == "table3"]
    if grid:
        low_friction = min(c["sliding_friction"] for c in grid)
        ends = sorted((c for c in grid if c["sliding_friction"] == low_friction), key=lambda c: c["density_ratio"])
        shown += [ends[0], ends[-1]] if len(ends) > 1 else ends[:1]
    first = heaps.sort_values("seed").drop_duplicates("key").set_index("key")
    plotter = render.make_plotter((size, size))
    ncols = min(4, len(shown))
    nrows = -(-len(shown) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.6 * ncols, 2.9 * nrows), constrained_layout=True, squeeze=False)
    for ax in axes.flat[len(shown):]:
        ax.set_axis_off()
    for ax, c in zip(axes.flat, shown):
        run = first.loc[c["key"]]
        positions, radii, types = repose.read_dump(Path(run["workdir"]) / "final.vtk")
        in_heap = repose.split_heap(positions, radii)
        p, r, is_a = positions[in_heap], radii[in_heap], types[in_heap] == 1
        apex, _ = segregation.heap_geometry(p, r)
        kept = segregation.truncate(p, r, segregation.cut_height(apex, fraction=cut_fraction))
        rgb, _ = render.render_heap(p[kept], r[kept], is_a[kept], view="plan", palette="paper",
                                    window_size=(size, size), plotter=plotter)
        ax.imshow(rgb)
        ax.set_axis_off()
        ax.set_title(f"{c['id']}\nCs {100 * run['Cs']:.1f} %", fontsize=8)
    plotter.close()
    fig.suptitle("Heaps cut at mid height, seen from above (A blue, B green; seed 0)", fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def summarize(tables: dict, heap_jsons: list[str], outdir: Path) -> dict[str, pd.DataFrame]:
    """Write table3.csv, density_friction.csv, stiffness_check.csv, claims.csv, heaps.csv and four figures."""
    configs = study_configurations(tables)
    heaps = heap_rows(heap_jsons)
    table = per_configuration(configs, heaps)
    paper = tables["parametric"].get("paper", {})
    out = {
        "table3": table[table["study"] == "table3"].rename(columns={"id": "case"}),
        "density_friction": table[table["study"] == "density_friction"],
        "stiffness_check": table[table["study"] == "stiffness_check"],
        "claims": pd.concat([claims(table, heaps, configs, paper, estimator) for estimator in ESTIMATORS],
                            ignore_index=True),
    }
    first = {"table3": ["case", "Cs_mean", "Cs_ci95", "n_seeds"],
             "density_friction": ["density_ratio", "sliding_friction", "Cs_mean", "Cs_ci95", "n_seeds"],
             "stiffness_check": ["stiffness_scale", "Cs_mean", "Cs_ci95", "n_seeds"]}
    outdir.mkdir(parents=True, exist_ok=True)
    plot_table3(table, paper, outdir / "table3.png")
    plot_density_friction(table, outdir / "density_friction.png")
    plot_stiffness_check(table, outdir / "stiffness_check.png")
    plot_heaps(configs, heaps, tables["segregation"]["cut_fraction"], outdir / "heaps.png")
    write_csv(heaps.drop(columns=["A", "B"]).assign(ids=heaps["ids"].map(";".join)), outdir / "heaps.csv")
    for name, frame in out.items():
        if name in first:
            frame = frame[first[name] + [c for c in frame.columns if c not in first[name]]]
        write_csv(frame, outdir / f"{name}.csv")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.parametric_study")
    sub = parser.add_subparsers(dest="step", required=True)
    for name in ("heap", "summarize"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
    sub.choices["heap"].add_argument("--key", required=True)
    sub.choices["heap"].add_argument("--seed", type=int, required=True)
    sub.choices["heap"].add_argument("--runs", required=True)
    sub.choices["heap"].add_argument("--out", required=True)
    sub.choices["summarize"].add_argument("--heaps", nargs="+", required=True)
    sub.choices["summarize"].add_argument("--outdir", required=True)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "heap":
            write_json(run_heap(tables, args.key, args.seed, Path(args.runs)), args.out)
        else:
            summarize(tables, args.heaps, Path(args.outdir))
    except (config.TableError, ValueError, KeyError, OSError) as err:
        print(f"{parser.prog} {args.step}: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
