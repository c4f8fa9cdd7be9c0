"""Workflow steps of the parametric study (rules in ``rules/parametric.smk``).

    python -m post.parametric_study heap      --scale S --key K --seed N --runs DIR --out JSON
    python -m post.parametric_study summarize --scale S --heaps JSON... --outdir DIR
    python -m post.parametric_study friction_geometry --scale S --heaps JSON... --out CSV --geometry CSV
                                              [--levels CSV] [--figure PNG] [--shuffles N]

A heap is one configuration (a pair of ingredients, ``post.parametric``) and one seed. Its
segregation coefficient Cs (Eq. 5) is that of ingredient A: the paper defines W_I and W_O as
VOLUME proportions of A in the inner core and the outer ring of the heap sliced at mid height,
so the reported Cs is the volume estimator of ``post.segregation`` (``Cs``); the plan-view area
estimator, what a photograph of the cut would give, is reported beside it (``Cs_plan_view``).
The tables give each configuration's mean over seeds with a 95 % Student-t interval.

Replicate ``k`` of every configuration uses the same seeds (``heap.case_seeds(k)``) and so starts
from the same packing: the claims (``claims``) compare configurations through per-seed
differences and fit regressions per seed, the seed being the replicate (``post.stats``). Claims of
no effect are two one-sided tests against the margins of ``decks/parametric.yaml``
(``claim_margins``); the family of claims is controlled by Holm's adjustment (``claims_table``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats as scipy_stats

from post import cli, config, heap, parametric, repose, segregation, stats
from post.dumps import read_dump
from post.io import write_csv, write_json
from post.plotting import pyplot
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
    positions, radii, types = read_dump(workdir / "final.vtk")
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

#: Level of every claim's test: one-sided tests and TOST at 5 %, their intervals 90 %.
ALPHA = 0.05


def seed_matrix(heaps: pd.DataFrame, keys: list[str], column: str = "Cs") -> pd.DataFrame:
    """``column`` per seed (rows) and configuration key (columns, in the order of ``keys``).

    Replicate ``k`` of every configuration starts from the same packing (``heap.case_seeds``
    depends on ``k`` alone), so a row is one block of the design. Only seeds present for every
    key are kept (complete blocks); a key run twice with one seed is an error.
    """
    sub = heaps[heaps["key"].isin(keys)]
    if sub.duplicated(["key", "seed"]).any():
        raise ValueError("a configuration has two heaps with the same seed")
    matrix = sub.pivot(index="seed", columns="key", values=column).reindex(columns=list(dict.fromkeys(keys)))
    return matrix.dropna().astype(float)


def equivalence(a, b, margin: float | None) -> dict:
    """TOST of ``b - a`` as a claims row's fields: paired by seed (``a`` an array), or one sample
    over seeds against a fixed value (``a`` a number). Without a margin: the interval and ``not
    resolved below X`` only."""
    b = np.asarray(b, dtype=float)
    paired = np.ndim(a) > 0
    if margin is None:
        mean, low, high = stats.paired_interval(a if paired else np.full(b.shape, float(a)), b, 1 - 2 * ALPHA)
        bound = max(abs(low), abs(high))
        return {"estimate": mean, "low": low, "high": high, "margin": math.nan, "p_value": math.nan,
                "resolved_below": bound, "verdict": f"not resolved below {bound:.3g} (no margin stated)"}
    test = stats.tost_paired(a, b, margin, ALPHA) if paired else stats.tost_one_sample(b, float(a), margin, ALPHA)
    return {"estimate": test.mean_difference, "low": test.ci_low, "high": test.ci_high, "margin": margin,
            "p_value": test.p_tost, "resolved_below": test.resolved_below,
            "verdict": f"not resolved below {test.resolved_below:.3g}" if test.verdict == "not resolved" else test.verdict}


def direction(values, sign: int) -> dict:
    """One-sided t over per-seed values as a claims row's fields."""
    test = stats.direction_test(values, sign, ALPHA)
    return {"estimate": test.mean, "low": test.ci_low, "high": test.ci_high, "margin": math.nan,
            "p_value": test.p_value, "resolved_below": math.nan, "verdict": test.verdict}


def intersection(parts: list[dict], no_effect: bool) -> dict:
    """A claim that every part must hold (intersection-union test): each part at ALPHA, the claim's
    p-value the largest of theirs; refuted if any part is; for a claim of no effect, otherwise
    resolved below the largest of the parts' bounds."""
    positive = "equivalent" if no_effect else "supported"
    negative = "different" if no_effect else "contradicted"
    verdicts = [p["verdict"] for p in parts]
    bound = max(p["resolved_below"] for p in parts) if no_effect else math.nan
    if all(v == positive for v in verdicts):
        verdict = positive
    elif negative in verdicts:
        verdict = negative
    else:
        verdict = f"not resolved below {bound:.3g}" if no_effect else "not resolved"
    p_values = [p["p_value"] for p in parts]
    return {"estimate": math.nan, "low": math.nan, "high": math.nan,
            "margin": max(p["margin"] for p in parts) if no_effect else math.nan,
            "p_value": math.nan if any(math.isnan(v) for v in p_values) else max(p_values),
            "resolved_below": bound, "verdict": verdict}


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


#: The paper's claims (per estimator), in the order of claims.csv; the last three claim no effect.
CLAIMS = {
    "density": "Cs grows with the density ratio",
    "friction": "higher sliding friction reduces Cs",
    "marginal": "property differences other than density are marginal",
    "stiffness": "stiffness scaling does not change Cs",
    "paper": "the paper's Cs of {case} is reproduced",
}


def identical_reference(config_: dict, configs: list[dict]) -> dict | None:
    """The configuration of identical ingredients (A = B) made of one of ``config_``'s two ingredients."""
    return next((c for c in configs if c["A"] == c["B"] and c["A"] in (config_["A"], config_["B"])), None)


def claims(table: pd.DataFrame, heaps: pd.DataFrame, configs: list[dict], paper: dict,
           estimator: str = "Cs", margins: dict | None = None) -> pd.DataFrame:
    """The paper's claims, each with the test that matches the design and its verdict.

    Every configuration runs the same seeds, so seed ``k`` is one packing shared by all of them:
    comparisons are per-seed differences and regressions are fitted per seed, the seed being the
    replicate (``post.stats.block_coefficients``). Tests at ALPHA, intervals (1 - 2 ALPHA):

    - density: per sliding friction, the per-seed OLS slope of Cs on the density ratio, one-sided
      t over seeds (> 0); the claim is the intersection over frictions.
    - friction: among density ratios above 1, the per-seed coefficient of the sliding friction in
      ``Cs ~ 1 + ratio + friction``, one-sided t over seeds (< 0).
    - marginal: per Table 3 case with equal densities, TOST of its Cs minus that of identical
      ingredients, paired by seed (the shared packings' offset cancels); intersection over cases.
    - stiffness: per factor of the check, TOST of Cs minus Cs at the grid's factor, paired by seed;
      intersection over factors.
    - paper: TOST of the case's Cs against the paper's value (one sample over seeds).

    Claims of no effect use ``margins`` (``decks/parametric.yaml``'s ``claim_margins``: marginal,
    stiffness, paper; Cs as a fraction); without one the verdict is only ``not resolved below X``.
    Rows: ``role`` ``part`` (one test), ``claim`` (the claim's verdict and p-value; several parts:
    intersection-union) and ``reference`` (Cs of identical ingredients, whose expectation is 0: its
    mean is the shared packings' offset, not a claim). ``estimator``: the Cs column tested.
    """
    margins = margins or {}
    heaps = heaps.assign(Cs=heaps[estimator].astype(float))
    rows = []

    def add(name, role, statistic, test, n, fields, detail=""):
        rows.append({"estimator": estimator, "claim": CLAIMS.get(name, name), "role": role, "statistic": statistic,
                     "test": test, "n_seeds": n, **fields, "confidence": 1 - 2 * ALPHA, "detail": detail})

    def claim_row(name, parts, no_effect, what):
        """The claim of several parts (fields, statistic, test, n): intersection-union; of one: that part."""
        if len(parts) == 1:
            fields, statistic, test, n = parts[0]
            add(name, "claim", statistic, test, n, fields, "one part")
        elif parts:
            positive = "equivalent" if no_effect else "supported"
            add(name, "claim", f"all {len(parts)} {what}", "intersection-union (each part at alpha)",
                min(p[3] for p in parts), intersection([p[0] for p in parts], no_effect),
                f"{sum(p[0]['verdict'] == positive for p in parts)} of {len(parts)} parts {positive}")

    grid = [c for c in configs if c["study"] == "density_friction"]

    def per_seed(config_list, regressors, coefficient):
        """Per-seed OLS coefficient over ``config_list`` (complete seeds only)."""
        matrix = seed_matrix(heaps, [c["key"] for c in config_list])
        x = np.array([[c[r] for r in regressors] for c in config_list], dtype=float)
        seeds = np.repeat(matrix.index.to_numpy(), len(config_list))
        _, beta = stats.block_coefficients(np.tile(x, (len(matrix), 1)), matrix.to_numpy().ravel(), seeds)
        return beta[:, coefficient], len(matrix)

    # density: slope per friction level
    parts = []
    for fs in sorted({c["sliding_friction"] for c in grid}):
        level = [c for c in grid if c["sliding_friction"] == fs]
        if len({c["density_ratio"] for c in level}) < 2:
            continue
        slopes, n = per_seed(level, ["density_ratio"], 1)
        if n < 2:
            continue
        fields = direction(slopes, +1)
        statistic = f"slope dCs/d(ratio) at sliding friction {fs:g}"
        test = "per-seed OLS slope, one-sided t over seeds"
        add("density", "part", statistic, test, n, fields, f"OLS over {len(level)} ratios per seed")
        parts.append((fields, statistic, test, n))
    claim_row("density", parts, False, "friction levels' slopes above 0")

    # friction: coefficient among ratios above 1, per seed
    above = [c for c in grid if c["density_ratio"] > 1]
    if len({c["sliding_friction"] for c in above}) >= 2:
        regressors = ["density_ratio", "sliding_friction"] if len({c["density_ratio"] for c in above}) >= 2 \
            else ["sliding_friction"]
        coefficients, n = per_seed(above, regressors, len(regressors))
        if n >= 2:
            fields = direction(coefficients, -1)
            add("friction", "claim", "dCs/d(friction) in Cs ~ 1 + ratio + friction (ratios > 1)",
                "per-seed OLS coefficient, one-sided t over seeds", n, fields,
                f"OLS over {len(above)} configurations per seed")

    # marginal: Table 3 cases with equal densities against identical ingredients, paired by seed
    parts = []
    for c in (c for c in configs if c["study"] == "table3" and c["A"]["density"] == c["B"]["density"]
              and c["A"] != c["B"]):  # a case of identical ingredients differs in nothing: a reference, below
        row = table[table["id"] == c["id"]].iloc[0]
        reference = identical_reference(c, configs)
        statistic = f"Cs of {c['id']} ({row['differs_in']})"
        if reference is None:
            values = seed_matrix(heaps, [c["key"]])[c["key"]].to_numpy()
            n = len(values)
            if n < 2:
                continue
            fields, test = equivalence(0.0, values, margins.get("marginal")), "TOST against 0 (one sample over seeds)"
            detail = "no configuration of identical ingredients among the runs: unpaired against 0"
        else:
            matrix = seed_matrix(heaps, [reference["key"], c["key"]])
            n = len(matrix)
            if n < 2:
                continue
            a, b = matrix[reference["key"]].to_numpy(), matrix[c["key"]].to_numpy()
            fields = equivalence(a, b, margins.get("marginal"))
            statistic += f" minus identical ingredients ({reference['id']})"
            test = "paired TOST (per-seed differences)"
            detail = f"sd over seeds: {np.std(b - a, ddof=1):.3g} paired, {np.std(b, ddof=1):.3g} of the case alone"
        add("marginal", "part", statistic, test, n, fields, detail)
        parts.append((fields, statistic, test, n))
    claim_row("marginal", parts, True, "cases equivalent to identical ingredients")

    # stiffness: every factor against the grid's, paired by seed
    check = [c for c in configs if c["study"] == "stiffness_check"]
    parts = []
    if len(check) >= 2:
        # the grid's own stiffness scale is always among the check's factors: the reference
        grid_scale = next(c["stiffness_scale"] for c in configs if c["study"] != "stiffness_check")
        reference = next(c for c in check if c["stiffness_scale"] == grid_scale)
        for c in check:
            if c["key"] == reference["key"]:
                continue
            matrix = seed_matrix(heaps, [reference["key"], c["key"]])
            if len(matrix) < 2:
                continue
            fields = equivalence(matrix[reference["key"]].to_numpy(), matrix[c["key"]].to_numpy(), margins.get("stiffness"))
            statistic = (f"Cs at stiffness x{c['stiffness_scale']:g} minus x{reference['stiffness_scale']:g} "
                         f"({c['case']})")
            add("stiffness", "part", statistic, "paired TOST (per-seed differences)", len(matrix), fields)
            parts.append((fields, statistic, "paired TOST (per-seed differences)", len(matrix)))
    claim_row("stiffness", parts, True, "factors equivalent to the grid's")

    # the paper's values: one sample over seeds against a fixed number
    for case_id, value in paper.get("Cs", {}).items():
        case = next((c for c in configs if c["id"] == case_id), None)
        if case is None:
            continue
        values = seed_matrix(heaps, [case["key"]])[case["key"]].to_numpy()
        if len(values) < 2:
            continue
        add(CLAIMS["paper"].format(case=case_id), "claim", f"this study's Cs of {case_id} minus the paper's {value:g}",
            "TOST against the paper's value (one sample over seeds)", len(values),
            equivalence(value, values, margins.get("paper")))

    # identical ingredients: not a claim, the common offset of the shared packings that pairing removes
    seen = set()
    for c in configs:
        if c["A"] != c["B"] or c["key"] in seen:
            continue
        seen.add(c["key"])
        values = seed_matrix(heaps, [c["key"]])[c["key"]].to_numpy()
        if len(values) < 2:
            continue
        mean, low, high = stats.paired_interval(np.zeros(len(values)), values, 1 - 2 * ALPHA)
        add("identical ingredients: the offset of the shared packings", "reference",
            f"Cs of {c['id']} (identical ingredients, expected 0)",
            "t interval over seeds", len(values),
            {"estimate": mean, "low": low, "high": high, "margin": math.nan, "p_value": math.nan,
             "resolved_below": math.nan, "verdict": "reference"},
            "not a claim: with identical ingredients the expected Cs is 0, so a mean away from 0 is the offset "
            "of the packings every configuration shares seed by seed, which pairing removes")
    return pd.DataFrame(rows)


def claims_table(table: pd.DataFrame, heaps: pd.DataFrame, configs: list[dict], paper: dict,
                 margins: dict | None = None) -> pd.DataFrame:
    """``claims`` for every estimator, with Holm's adjustment over the family of claims.

    The family is every ``claim`` row of both estimators (5 claims each when every part ran:
    density, friction, marginal, stiffness, the paper's case 1). ``p_holm`` is Holm's adjusted
    p-value; ``verdict_family`` keeps a claim's ``supported``/``equivalent`` only when ``p_holm`` <
    ALPHA, so the probability that any claim of the family is confirmed falsely is at most ALPHA;
    ``different``/``contradicted`` verdicts keep their per-test level. Parts and references carry
    no family verdict.
    """
    out = pd.concat([claims(table, heaps, configs, paper, estimator, margins) for estimator in ESTIMATORS],
                    ignore_index=True)
    if out.empty:  # nothing the runs can test (e.g. one configuration)
        return pd.DataFrame(columns=["estimator", "claim", "role", "statistic", "verdict", "verdict_family", "p_holm",
                                     "family_size"])
    is_claim = out["role"] == "claim"
    out["family_size"] = int(is_claim.sum())
    out["p_holm"] = math.nan
    out.loc[is_claim, "p_holm"] = stats.holm(out.loc[is_claim, "p_value"].to_numpy())
    family = []
    for row in out.itertuples():
        if row.role != "claim":
            family.append("")
        elif row.verdict in ("supported", "equivalent") and not row.p_holm < ALPHA:
            family.append(f"not resolved at the family level (Holm p {row.p_holm:.2g})")
        else:
            family.append(row.verdict)
    out["verdict_family"] = family
    return out


# ------------------------------------------------------------------------ figures


LABELS = {"Cs": "volume (the paper's definition)", "Cs_plan_view": "plan-view area (what a photograph sees)"}


def plot_table3(table: pd.DataFrame, paper: dict, path: Path) -> None:
    """Figure 15 analogue: Cs per Table 3 case, both estimators (mean over seeds, 95 % interval)."""
    plt = pyplot()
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
    plt = pyplot()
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
    plt = pyplot()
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

    plt = pyplot()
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
        positions, radii, types = read_dump(Path(run["workdir"]) / "final.vtk")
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
        "claims": claims_table(table, heaps, configs, paper, tables["parametric"].get("claim_margins")),
    }
    first = {"table3": ["case", "Cs_mean", "Cs_ci95", "n_seeds"],
             "density_friction": ["density_ratio", "sliding_friction", "Cs_mean", "Cs_ci95", "n_seeds"],
             "stiffness_check": ["stiffness_scale", "Cs_mean", "Cs_ci95", "n_seeds"],
             "claims": ["estimator", "claim", "role", "statistic", "verdict", "verdict_family", "estimate", "low", "high",
                        "margin", "n_seeds"]}
    outdir.mkdir(parents=True, exist_ok=True)
    plot_table3(table, paper, outdir / "table3.png")
    plot_density_friction(table, outdir / "density_friction.png")
    plot_stiffness_check(table, outdir / "stiffness_check.png")
    plot_heaps(configs, heaps, tables["segregation"]["cut_fraction"], outdir / "heaps.png")
    write_csv(heaps.drop(columns=["A", "B"]).assign(ids=heaps["ids"].map(";".join)), outdir / "heaps.csv")
    for name, frame in out.items():
        if name in first:
            lead = [c for c in first[name] if c in frame.columns]
            frame = frame[lead + [c for c in frame.columns if c not in lead]]
        write_csv(frame, outdir / f"{name}.csv")
    return out


#: What the friction decomposition regresses on the sliding friction: column -> (kind, meaning).
#: Per estimator, Cs and its parts: the depth profile (the share of A per depth stratum below the
#: free surface) read through the heap's regions (``Cs_depth``), split by counterfactual swaps
#: within a seed and density ratio into the shape's channel (the lowest friction's profile read
#: through this heap) and the profile's channel (this heap's profile read through the lowest
#: friction's heap), the remainder (core-ring contrast at equal depth) and a null control. Per heap:
#: composition by depth (independent of R) and the shape.
FRICTION_QUANTITIES = {
    "Cs": ("estimator", "Cs"),
    "Cs_depth": ("estimator", "depth profile read through this heap's regions"),
    "Cs_shape_channel": ("estimator", "lowest friction's depth profile read through this heap (shape's channel)"),
    "Cs_profile_channel": ("estimator", "this heap's depth profile read through the lowest friction's heap (profile's channel)"),
    "Cs_remainder": ("estimator", "Cs minus the depth profile's: core-ring contrast at equal depth"),
    "Cs_shuffle_mean": ("estimator", "null control: labels shuffled over the heap (0 by construction)"),
    "sand_shell0": ("heap", "A fraction 0-1 diameters below the free surface"),
    "sand_shell1": ("heap", "A fraction 1-2 diameters below the free surface"),
    "sand_shell2": ("heap", "A fraction 2-3 diameters below the free surface"),
    "apex_height_mm": ("heap", "apex height (mm)"),
    "face_ratio": ("heap", "cut-face radius over R/2"),
    "toe_mm": ("heap", "toe (mm)"),
    "slope_upper_deg": ("heap", "flank slope above mid height (deg)"),
    "slope_lower_deg": ("heap", "flank slope below mid height (deg)"),
}


def grid_geometry(tables: dict, heaps: pd.DataFrame, n_shuffles: int = 200) -> pd.DataFrame:
    """The segregation study's geometry record (``post.segregation_study.geometry_rows``) of every
    density-friction heap, ingredient A counted as "sand", and the depth-profile counterfactuals.

    ``heaps``: rows with ``key``, ``seed``, ``workdir`` (the heap's run directory, holding
    ``final.vtk``). Returns one row per heap and estimator with ``key``, ``density_ratio``,
    ``sliding_friction`` and the :data:`FRICTION_QUANTITIES` columns. The swaps pair each heap with
    the heap of the same seed and density ratio at the lowest sliding friction among ``heaps`` (its
    own reference there, where both channels equal ``Cs_depth``). A heap without a core has NaN
    Cs parts (its shape columns stay). Raises ``ValueError`` when no heap belongs to the grid.
    """
    from post import segregation_geometry, segregation_study

    grid = {c["key"]: c for c in study_configurations(tables) if c["study"] == "density_friction"}
    chosen = heaps[heaps["key"].isin(grid)]
    if chosen.empty:
        raise ValueError("no heap of the density-friction grid among the heaps given")
    cut = tables["segregation"]["cut_fraction"]
    # a deck numbers the particle types in the composition's order from 1 (post.heap.heap_context)
    type_of_a = list(parametric.COMPOSITION).index("A") + 1
    frames, strata_of = [], {}
    for _, heap_row in chosen.iterrows():
        dump = Path(heap_row["workdir"]) / "final.vtk"
        config_ = grid[heap_row["key"]]
        seed = int(heap_row["seed"])
        # one read per heap: its geometry record and its depth strata come from the same arrays
        p, r, is_a = segregation_study.heap_particles(dump, type_of_a)
        rows, _ = segregation_study.heap_geometry_rows(p, r, is_a, cut, group=heap_row["key"], seed=seed,
                                                       dump=str(dump), n_shuffles=n_shuffles)
        frames.append(pd.DataFrame(rows).assign(key=heap_row["key"], density_ratio=config_["density_ratio"],
                                                sliding_friction=config_["sliding_friction"]))
        try:
            _, _, kept, weights, strata = segregation_geometry.truncated_strata(p, r, cut_fraction=cut)
        except segregation_geometry.NoCoreError:
            continue
        n_strata = int(strata.max()) + 1
        strata_of[(seed, heap_row["key"])] = (weights, strata, segregation_geometry.depth_profile(strata, is_a[kept], n_strata))
    out = pd.concat(frames, ignore_index=True)
    parts = {column: np.full(len(out), np.nan) for column in ("Cs_depth", "Cs_shape_channel", "Cs_profile_channel")}
    for (seed, ratio), group in out.groupby(["seed", "density_ratio"]):
        reference_key = group.loc[group["sliding_friction"].idxmin(), "key"]
        reference = strata_of.get((seed, reference_key))
        for key, rows in group.groupby("key"):
            own = strata_of.get((seed, key))
            if own is None:
                continue
            weights, strata, profile = own
            depth = segregation_geometry.profile_cs(weights, strata, profile)
            if reference is None or len(reference[2]) != len(profile):
                shape_channel = profile_channel = {name: math.nan for name in depth}
            else:
                shape_channel = segregation_geometry.profile_cs(weights, strata, reference[2])
                profile_channel = segregation_geometry.profile_cs(reference[0], reference[1], profile)
            for index, estimator in zip(rows.index, rows["estimator"]):
                parts["Cs_depth"][index] = depth[estimator]
                parts["Cs_shape_channel"][index] = shape_channel[estimator]
                parts["Cs_profile_channel"][index] = profile_channel[estimator]
    for column, values in parts.items():
        out[column] = values
    out["Cs_remainder"] = out["Cs"] - out["Cs_depth"]
    return out


def _complete_seeds(frame: pd.DataFrame, n_configs: int) -> pd.DataFrame:
    """The rows of the seeds whose every configuration has a heap with a core (one seed set for every row)."""
    cored = frame[frame["has_core"] == True]  # noqa: E712  (NaN for a heap without a record)
    complete = cored.groupby("seed")["key"].nunique() == n_configs
    return frame[frame["seed"].isin(complete[complete].index)]


def friction_decomposition(geometry: pd.DataFrame) -> pd.DataFrame:
    """How the sliding friction moves Cs and its parts.

    ``geometry``: :func:`grid_geometry`'s rows. For each of :data:`FRICTION_QUANTITIES` (per
    estimator where it has one), the per-seed OLS coefficient of the sliding friction in
    ``q ~ 1 + ratio + friction`` over the density ratios above 1 (the claims' design: seeds are
    shared packings, so the seed is the replicate), its mean with a two-sided 95 % t interval over
    seeds, the p-value of "no effect" and Holm's adjustment over every row of the table (the rows
    are descriptive: no row is a claim by itself). Every row uses the same seeds: those whose every
    configuration has a heap with a core (``n_seeds``). With fewer than two such seeds the rows have
    no number (``note``). Raises ``ValueError`` with fewer than two friction levels among ratios
    above 1.
    """
    above = geometry[geometry["density_ratio"] > 1]
    if above["sliding_friction"].nunique() < 2:
        raise ValueError("the friction decomposition needs at least two sliding frictions among ratios above 1")
    n_configs = above["key"].nunique()
    used = _complete_seeds(above, n_configs)
    n = used["seed"].nunique()
    rows = []
    # without a complete seed every row is still listed, with no number
    groups = list(used.groupby("estimator", sort=False)) if n else [(e, used) for e in above["estimator"].unique()]
    for estimator, sub in groups:
        for quantity, (kind, meaning) in FRICTION_QUANTITIES.items():
            entry = {"estimator": estimator if kind == "estimator" else "heap", "quantity": quantity,
                     "meaning": meaning, "n_seeds": n, "n_configurations": n_configs}
            frame = sub[["seed", "key", "density_ratio", "sliding_friction", quantity]]
            if n < 2 or frame[quantity].isna().any():
                rows.append({**entry, "per_unit_friction": math.nan, "ci95_low": math.nan, "ci95_high": math.nan,
                             "p_value": math.nan,
                             "note": f"{n} complete seed(s): no interval" if n < 2 else "a part is missing on a heap"})
                continue
            regressors = ["density_ratio", "sliding_friction"] if frame["density_ratio"].nunique() >= 2 \
                else ["sliding_friction"]
            _, beta = stats.block_coefficients(frame[regressors].to_numpy(), frame[quantity].to_numpy(),
                                               frame["seed"].to_numpy())
            coefficient = beta[:, len(regressors)]
            mean, half = mean_ci95(coefficient)
            sd = np.std(coefficient, ddof=1)
            if sd > 0:
                p_value = float(2 * scipy_stats.t.sf(abs(mean) / (sd / math.sqrt(n)), n - 1))
            else:  # every seed the same slope: certain, unless that slope is 0
                p_value = 1.0 if mean == 0 else 0.0
            rows.append({**entry, "per_unit_friction": mean, "ci95_low": mean - half, "ci95_high": mean + half,
                         "p_value": p_value, "note": ""})
    out = pd.DataFrame(rows)
    # heap-level quantities are the same for every estimator: keep one row each
    out = out.drop_duplicates(subset=["estimator", "quantity"]).reset_index(drop=True)
    tested = out["p_value"].notna()
    out["p_holm"] = math.nan
    if tested.any():
        out.loc[tested, "p_holm"] = stats.holm(out.loc[tested, "p_value"].to_numpy())
    return out


def friction_levels(geometry: pd.DataFrame) -> pd.DataFrame:
    """Mean over the density ratios above 1 and the seeds of Cs and its parts, per estimator and
    sliding friction (the levels the slopes of :func:`friction_decomposition` connect)."""
    above = geometry[geometry["density_ratio"] > 1]
    used = _complete_seeds(above, above["key"].nunique())
    columns = [q for q, (kind, _) in FRICTION_QUANTITIES.items() if kind == "estimator"]
    return used.groupby(["estimator", "sliding_friction"], sort=False)[columns].mean().reset_index()


def plot_friction_decomposition(table: pd.DataFrame, path: Path) -> None:
    """The friction coefficient of Cs and of its parts per estimator, and of the composition by depth."""
    plt = pyplot()
    cs_rows = table[table["estimator"] != "heap"]
    heap_rows_ = table[table["quantity"].str.startswith("sand_shell")]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.4), constrained_layout=True, gridspec_kw={"width_ratios": [2.2, 1]})
    labels = {"Cs": "Cs", "Cs_depth": "depth profile\nthrough the regions", "Cs_shape_channel": "its shape\nchannel",
              "Cs_profile_channel": "its profile\nchannel", "Cs_remainder": "remainder\n(equal depth)",
              "Cs_shuffle_mean": "null control\n(shuffled)"}
    estimators = list(dict.fromkeys(cs_rows["estimator"]))
    for j, estimator in enumerate(estimators):
        sub = cs_rows[cs_rows["estimator"] == estimator].set_index("quantity").reindex(list(labels))
        x = np.arange(len(labels)) + 0.8 * (j - (len(estimators) - 1) / 2) / max(len(estimators), 1)
        axes[0].errorbar(x, sub["per_unit_friction"], yerr=[sub["per_unit_friction"] - sub["ci95_low"],
                         sub["ci95_high"] - sub["per_unit_friction"]], fmt="o", capsize=3, label=estimator)
    axes[0].axhline(0, color="k", lw=0.8)
    axes[0].set_xticks(np.arange(len(labels)), list(labels.values()))
    axes[0].set(ylabel="dCs / d(sliding friction), per unit", title="Cs and its parts (95 % over seeds)")
    axes[0].legend(fontsize=8)
    x = np.arange(len(heap_rows_))
    axes[1].errorbar(x, heap_rows_["per_unit_friction"], yerr=[heap_rows_["per_unit_friction"] - heap_rows_["ci95_low"],
                     heap_rows_["ci95_high"] - heap_rows_["per_unit_friction"]], fmt="s", capsize=3, color="C3")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_xticks(x, [f"{k}-{k + 1} d" for k in range(len(heap_rows_))])
    axes[1].set(xlabel="depth below the free surface (mean diameters)", ylabel="d(fraction of A) / d(friction)",
                title="Composition by depth (independent of R)")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.parametric_study")
    sub = parser.add_subparsers(dest="step", required=True)
    for name in ("heap", "summarize", "friction_geometry"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
    sub.choices["heap"].add_argument("--key", required=True)
    sub.choices["heap"].add_argument("--seed", type=int, required=True)
    sub.choices["heap"].add_argument("--runs", required=True)
    sub.choices["heap"].add_argument("--out", required=True)
    sub.choices["summarize"].add_argument("--heaps", nargs="+", required=True)
    sub.choices["summarize"].add_argument("--outdir", required=True)
    sub.choices["friction_geometry"].add_argument("--heaps", nargs="+", required=True)
    sub.choices["friction_geometry"].add_argument("--out", required=True)
    sub.choices["friction_geometry"].add_argument("--geometry", required=True)
    sub.choices["friction_geometry"].add_argument("--figure")
    sub.choices["friction_geometry"].add_argument("--levels")
    sub.choices["friction_geometry"].add_argument("--shuffles", type=int, default=200)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "heap":
            write_json(run_heap(tables, args.key, args.seed, Path(args.runs)), args.out)
        elif args.step == "friction_geometry":
            geometry = grid_geometry(tables, heap_rows(args.heaps), args.shuffles)
            write_csv(geometry, args.geometry)
            table = friction_decomposition(geometry)
            write_csv(table, args.out)
            if args.levels:
                write_csv(friction_levels(geometry), args.levels)
            if args.figure:
                plot_friction_decomposition(table, Path(args.figure))
            print(table.to_string(index=False))
        else:
            summarize(tables, args.heaps, Path(args.outdir))
    except (config.TableError, ValueError, KeyError, OSError) as err:
        return cli.fail(str(err), f"{parser.prog} {args.step}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
