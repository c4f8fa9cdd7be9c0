"""Workflow steps of the equivalence study (rules in ``rules/equivalence.smk``).

    python -m post.equivalence_study heap      --scale S --variant shortcut|reference --case ID --seed K --restitution CSV... --runs DIR --out JSON
    python -m post.equivalence_study summarize --scale S --heaps JSON... --out CSV --cost CSV --figure PNG [--variants V...] [--cases C...]
    python -m post.equivalence_study sweeps    --scale S --heaps JSON... --out CSV --limits CSV --figure PNG

Unlike-pair rules (``pair_rules`` in ``decks/equivalence.yaml``): the same paired comparison with
the sand-rubber pair values from another rule (``pair_rules-max`` ...), summarised by
``summarize --variants pair_rules-...`` into ``results/equivalence/pair_rules.csv``.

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

from post import cli, config, repose, segregation, stats
from post.dumps import read_dump
from post.io import write_csv, write_json
from post.liggghts import LiggghtsError
from post.plotting import pyplot
from post.repose_study import rolling_frictions, run_case
from post.restitution import restitution_of

VARIANTS = ("reference", "shortcut")
#: observable -> (margin key, applies to mixtures only)
OBSERVABLES = {
    "angle_slicing_deg": False, "angle_conefit_deg": False, "angle_lab_deg": False, "apex_height_mm": False,
    "base_radius_mm": False,
    "rolled_off_fraction": False, "scattered_fraction": False, "Cs_plan_view": True, "Cs_volume": True,
}
COST = ("steps", "wall_time_s", "particle_steps_per_s", "timestep_s")


SWEPT = ("rayleigh_fraction", "youngs_modulus_cap")
#: Settings a variant may change from the reference (the swept ones and the neighbour bins), with
#: the values each accepts.
BINS = ("cutoff", "half_cutoff")


def sweep_variant(setting: str, value) -> str:
    """Name of the variant that changes one setting from the reference, e.g. ``rayleigh_fraction-0.25``
    or ``neighbor_bins-cutoff``."""
    return f"{setting}-{value}" if isinstance(value, str) else f"{setting}-{value:g}"


def sweep_variants(tables: dict) -> list[tuple[str, str, float]]:
    """``(variant, setting, value)`` of every sweep point of ``decks/equivalence.yaml``."""
    sweeps = tables["equivalence"]["sweeps"]
    return [(sweep_variant(s, v), s, v) for s in SWEPT for v in sweeps[s]]


def bisect_variants(tables: dict) -> list[str]:
    """Each candidate shortcut of ``decks/equivalence.yaml``'s ``bisect`` alone: the reference with one setting."""
    return [sweep_variant(setting, value) for setting, value in tables["equivalence"]["bisect"].items()]


def powered_variant(tables: dict) -> str:
    """The variant of ``decks/equivalence.yaml``'s ``powered`` test (its one setting)."""
    spec = tables["equivalence"]["powered"]
    (setting, value), = ((k, v) for k, v in spec.items() if k != "cases")
    return sweep_variant(setting, value)


def procedure(tables: dict, variant: str) -> dict:
    """The heap block of one variant: the repose table's (``shortcut``), the reference's, or the
    reference with one setting changed (``rayleigh_fraction-0.3``, ``youngs_modulus_cap-3e+05``,
    ``neighbor_bins-cutoff``)."""
    block = copy.deepcopy(tables["repose"]["heap"])
    if variant == "shortcut":
        return block
    for key, value in tables["equivalence"]["reference"].items():
        block[key] = {**block[key], **value} if isinstance(value, dict) else value
    if variant == "reference" or pair_rule_of(variant):
        return block  # an unlike-pair variant changes the materials, not the procedure
    if variant.startswith("neighbor_bins-"):
        bins = variant[len("neighbor_bins-"):]
        if bins not in BINS:
            raise ValueError(f"unknown variant {variant!r}: neighbor_bins is one of {', '.join(BINS)}")
        block["neighbor_bins"] = bins
        return block
    setting = next((name for name in SWEPT if variant.startswith(f"{name}-")), None)
    try:
        value = float(variant[len(setting) + 1:]) if setting else None
    except ValueError:
        value = None
    if value is None or not value > 0:
        raise ValueError(f"unknown variant {variant!r} (known: {', '.join(VARIANTS)}, or "
                         f"<setting>-<value> with a setting of {', '.join(SWEPT)}, or neighbor_bins-<{'|'.join(BINS)}>)")
    if setting == "rayleigh_fraction":
        step = block["timestep"]
        block["timestep"] = {**step, "rayleigh_fraction": value, "rayleigh_limit": max(step["rayleigh_limit"], value)}
    else:
        block["youngs_modulus_cap"] = value
    return block


def measure(run: dict, case: dict, sand_material: str, cut_fraction: float) -> dict:
    """The compared observables of one heap (``run``: a ``repose_study.run_case`` result)."""
    out = {"angle_slicing_deg": math.nan, "angle_conefit_deg": math.nan, "angle_lab_deg": math.nan,
           "apex_height_mm": math.nan,
           "base_radius_mm": math.nan, "Cs_plan_view": math.nan, "Cs_volume": math.nan,
           "sand_fraction_inner": math.nan, "sand_fraction_outer": math.nan}
    n = run["n_inserted"]
    out["rolled_off_fraction"] = run["n_rolled_off"] / n
    out["scattered_fraction"] = run["n_scattered"] / n
    if run["no_slope"]:
        return out
    out.update(angle_slicing_deg=run["angle_slicing_deg"], angle_conefit_deg=run["angle_conefit_deg"],
               angle_lab_deg=run["angle_lab_deg"], apex_height_mm=1e3 * run["apex_height"])
    positions, radii, type_ids = read_dump(Path(run["workdir"]) / "final.vtk")
    in_heap = repose.split_heap(positions, radii)
    p, r = positions[in_heap], radii[in_heap]
    types = [m for m in case["composition"] if case["composition"][m] > 0]
    if sand_material in types and len(types) > 1:
        is_sand = type_ids[in_heap] == types.index(sand_material) + 1
        result = segregation.analyse_heap(p, r, is_sand, cut_fraction=cut_fraction)
        plan = result["plan_view"]
        out.update(base_radius_mm=1e3 * result["base_radius"], Cs_plan_view=plan["Cs"], Cs_volume=result["volume"]["Cs"],
                   sand_fraction_inner=plan["sand_fraction_inner"], sand_fraction_outer=plan["sand_fraction_outer"])
    else:
        out["base_radius_mm"] = 1e3 * segregation.heap_geometry(p, r)[1]
    return out


PAIR_PROPERTIES = ("restitution", "sliding_friction", "rolling_friction")


def pair_rule_of(variant: str) -> str | None:
    """The unlike-pair rule of a ``pair_rules-<rule>`` variant (None for any other variant)."""
    return variant[len("pair_rules-"):] if variant.startswith("pair_rules-") else None


def pair_rule_variants(tables: dict) -> list[str]:
    """The unlike-pair variants of ``decks/equivalence.yaml``'s ``pair_rules``."""
    return [f"pair_rules-{rule}" for rule in tables["equivalence"]["pair_rules"]["rules"]]


def with_pair_rule(tables: dict, rule: str) -> dict:
    """``tables`` with every unlike-pair rule of ``PAIR_PROPERTIES`` set to ``rule`` (explicit
    pair values in the materials table still override it)."""
    out = copy.deepcopy(tables)
    out["materials"]["pair_rules"] = {**out["materials"]["pair_rules"], **{k: rule for k in PAIR_PROPERTIES}}
    return out


def run_variant(tables: dict, variant: str, case_id: str, seed: int, restitution: dict, runs_root: Path) -> dict:
    """One heap of one variant, measured; rolling friction is the materials table's value.

    A ``pair_rules-<rule>`` variant is the reference procedure with the sand-rubber pair values
    from ``rule`` (``decks/materials.yaml``'s ``pair_rules`` replaced for restitution and both
    frictions): the same seeds as the reference, so its heaps pair with the reference's.
    """
    rule = pair_rule_of(variant)
    if rule:
        tables = with_pair_rule(tables, rule)
    case = next(c for c in tables["repose"]["cases"] if c["id"] == case_id)
    rolling = rolling_frictions(tables, case, {})
    run = run_case(tables, case_id, seed, restitution, runs_root, rolling, procedure=procedure(tables, variant))
    seg = tables["segregation"]
    return {"variant": variant, "case": case_id, "seed": seed, "workdir": run["workdir"],
            "no_slope": run["no_slope"], "n_inserted": run["n_inserted"],
            **{k: run[k] for k in COST}, **measure(run, case, seg["sand_material"], seg["cut_fraction"])}


def summarize(tables: dict, heap_jsons: list[str], variants: list[str] = ("shortcut",),
              cases: list[str] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per variant, case and observable the paired TOST against the reference; the paired cost ratios.

    ``shortcuts_accepted`` is True for a variant when every one of its tests is ``equivalent``
    (intersection-union: no multiplicity correction is needed for an all-must-pass rule), on every
    case of decks/equivalence.yaml (a test of some cases cannot accept a shortcut for all) and with
    no pair left out for a heap without a slope (a shortcut that costs a heap its slope, or a test
    on fewer pairs than it ran, accepts nothing).
    """
    runs = pd.DataFrame([json.loads(Path(p).read_text()) for p in heap_jsons])
    spec = tables["equivalence"]
    factor = tables["scale"]["equivalence"]["margin_factor"]
    rows, cost = [], []
    for variant, case in ((v, c) for v in variants for c in (cases or spec["cases"])):
        ref = runs[(runs["case"] == case) & (runs["variant"] == "reference")].set_index("seed").sort_index()
        new = runs[(runs["case"] == case) & (runs["variant"] == variant)].set_index("seed").sort_index()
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
            row = {"variant": variant, "case": case, "observable": observable, "n_seeds": len(seeds), "n_pairs": int(ok.sum()),
                   "n_excluded_no_slope": int((~ok).sum())}
            margin = spec["margins"][observable] * factor
            if ok.sum() < 2:
                rows.append({**row, "margin": margin, "verdict": "no slope: not tested"})
                continue
            test = stats.tost_paired(a[ok], b[ok], margin, spec["alpha"])
            rows.append({**row, **{("mean_reference" if k == "mean_a" else "mean_shortcut" if k == "mean_b" else k): v
                                   for k, v in test.to_dict().items()}})
        entry = {"variant": variant, "case": case, "n_seeds": len(seeds)}
        for column in ("steps", "wall_time_s"):
            # speed-up: reference over shortcut, per seed, geometric mean
            ratio, low, high = stats.paired_ratio(new[column], ref[column])
            entry[f"speedup_{column}"], entry[f"speedup_{column}_ci95_low"], entry[f"speedup_{column}_ci95_high"] = ratio, low, high
            entry[f"{column}_reference_mean"], entry[f"{column}_shortcut_mean"] = ref[column].mean(), new[column].mean()
        entry["particle_steps_per_s_reference_mean"] = ref["particle_steps_per_s"].mean()
        entry["particle_steps_per_s_shortcut_mean"] = new["particle_steps_per_s"].mean()
        entry["timestep_s_reference"], entry["timestep_s_shortcut"] = ref["timestep_s"].iloc[0], new["timestep_s"].iloc[0]
        cost.append(entry)
    table = pd.DataFrame(rows)
    every_case = set(spec["cases"]) <= set(cases or spec["cases"])
    accepted = {v: bool(every_case and (g["verdict"] == "equivalent").all() and (g["n_excluded_no_slope"] == 0).all())
                for v, g in table.groupby("variant")}
    table["shortcuts_accepted"] = table["variant"].map(accepted)
    return table, pd.DataFrame(cost)


def power_table(pilots: dict[str, pd.DataFrame], pairs: list[int], alpha: float, target: float) -> pd.DataFrame:
    """The power of the paired TOST at each number of ``pairs`` for every tested observable of the
    ``pilots`` (name -> a ``summarize`` table): the pilot's paired spread taken as the truth, at a
    true difference of 0 and at the pilot's mean difference. ``pairs_for_target``: the fewest of
    ``pairs`` whose power at 0 reaches ``target`` (empty when none does).

    A planning table: the pilot's spread is itself an estimate from few pairs. Observables whose
    pilot differences have no spread (a count that is 0 in every heap) have no row."""
    rows = []
    for pilot, table in pilots.items():
        for _, test in table.iterrows():
            sd, margin = test.get("sd_difference"), test["margin"]
            if not (np.isfinite(sd) and sd > 0):
                continue
            powers = {n: stats.tost_power(sd, margin, n, alpha) for n in pairs}
            enough = [n for n in pairs if powers[n] >= target]
            for n in pairs:
                rows.append({"pilot": pilot, "variant": test["variant"], "case": test["case"],
                             "observable": test["observable"], "pilot_pairs": int(test["n_pairs"]),
                             "pilot_sd": sd, "pilot_mean": test["mean_difference"], "margin": margin,
                             "pairs": n, "power_at_zero": powers[n],
                             "power_at_pilot_mean": stats.tost_power(sd, margin, n, alpha, test["mean_difference"]),
                             "target": target, "pairs_for_target": enough[0] if enough else None})
    return pd.DataFrame(rows)


def summarize_sweeps(tables: dict, heap_jsons: list[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per sweep point and observable: paired difference from the reference, TOST within the
    reference heaps' seed-to-seed standard deviation; and per setting the last value that holds.

    The margin (the spread) is estimated from every reference seed of the sweep case; the pairs
    are the sweep's seeds. ``holds`` is False at the first value (in the order of the table)
    where any observable is not equivalent, and stays False beyond it. A per-value test of a few
    pairs rarely resolves one seed-to-seed deviation, so each setting is also read through a paired
    linear trend over all its heaps (`stats.trend_equivalence`, ``trend_*`` columns, ``holds_trend``
    and ``last_value_that_holds_trend``), refused where the line does not fit.
    """
    runs = pd.DataFrame([json.loads(Path(p).read_text()) for p in heap_jsons])
    spec = tables["equivalence"]
    case = spec["sweeps"]["case"]
    ref = runs[(runs["case"] == case) & (runs["variant"] == "reference")].set_index("seed").sort_index()
    rows = []
    for variant, setting, value in sweep_variants(tables):
        new = runs[(runs["case"] == case) & (runs["variant"] == variant)].set_index("seed").sort_index()
        seeds = new.index.intersection(ref.index)
        for observable in spec["sweeps"]["observables"]:
            spread = float(ref[observable].std(ddof=1))
            a, b = ref.loc[seeds, observable].to_numpy(float), new.loc[seeds, observable].to_numpy(float)
            row = {"setting": setting, "value": value, "observable": observable, "n_pairs": len(seeds),
                   "spread_sd": spread, "n_reference": int(ref[observable].notna().sum()),
                   "steps_mean": float(new.loc[seeds, "steps"].mean()), "timestep_s": float(new["timestep_s"].iloc[0]),
                   "timestep_reference_s": float(ref["timestep_s"].iloc[0]),
                   "speedup_steps": float(stats.paired_ratio(new.loc[seeds, "steps"], ref.loc[seeds, "steps"])[0])}
            if not (np.isfinite(a).all() and np.isfinite(b).all() and spread > 0):
                rows.append({**row, "verdict": "no slope: not tested"})
                continue
            test = stats.tost_paired(a, b, spread, spec["alpha"])
            rows.append({**row, "mean_difference": test.mean_difference, "ci_low": test.ci_low,
                         "ci_high": test.ci_high, "p_tost": test.p_tost, "verdict": test.verdict,
                         "resolved_below": test.resolved_below})
    table = pd.DataFrame(rows)
    trends = _sweep_trends(tables, runs, ref)
    table = table.merge(trends, on=["setting", "value", "observable"], how="left")
    limits = []
    for setting in SWEPT:
        sub = table[table["setting"] == setting]
        holding, last, holding_trend, last_trend = True, None, True, None
        for value in spec["sweeps"][setting]:
            at = sub[sub["value"] == value]
            holding = holding and bool((at["verdict"] == "equivalent").all())
            holding_trend = holding_trend and bool(at["trend_holds"].fillna(False).astype(bool).all())
            where = (table["setting"] == setting) & (table["value"] == value)
            table.loc[where, "holds"] = holding
            table.loc[where, "holds_trend"] = holding_trend
            last = value if holding else last
            last_trend = value if holding_trend else last_trend
        rejected = sorted(set(sub.loc[sub["trend_linear"] == False, "observable"]))  # noqa: E712
        limits.append({"setting": setting, "case": case, "last_value_that_holds": last,
                       "last_value_that_holds_trend": last_trend, "trend_not_linear": ";".join(rejected),
                       "values": ";".join(f"{v:g}" for v in spec["sweeps"][setting]),
                       "observables": ";".join(spec["sweeps"]["observables"])})
    return table, pd.DataFrame(limits)


def sweep_coordinate(tables: dict, setting: str, value: float | None) -> float:
    """The coordinate along which a sweep's trend is fitted: the time-step fraction itself, or for
    the modulus cap log10(E_max / min(cap, E_max)), E_max the stiffest material of the sweep case
    (0 for the reference, uncapped; 1 per decade of softening). ``value`` None is the reference."""
    if setting == "rayleigh_fraction":
        return tables["equivalence"]["reference"]["timestep"]["rayleigh_fraction"] if value is None else float(value)
    case = next(c for c in tables["repose"]["cases"] if c["id"] == tables["equivalence"]["sweeps"]["case"])
    stiffest = max(tables["materials"]["materials"][m]["youngs_modulus"] for m in case["composition"])
    if value is not None and float(value) >= stiffest:
        raise ValueError(f"decks/equivalence.yaml sweeps.youngs_modulus_cap: {value:g} Pa caps nothing (the case's "
                         f"stiffest material is {stiffest:g} Pa): it is the reference, not a sweep point")
    return 0.0 if value is None else math.log10(stiffest / float(value))


def _sweep_trends(tables: dict, runs: pd.DataFrame, ref: pd.DataFrame) -> pd.DataFrame:
    """Per setting and observable, `stats.trend_equivalence` over the reference heaps and every
    sweep heap of that setting; one row per swept value (``trend_*`` columns)."""
    spec = tables["equivalence"]
    case = spec["sweeps"]["case"]
    rows = []
    for setting in SWEPT:
        x_ref = sweep_coordinate(tables, setting, None)
        heaps = [(seed, x_ref, r) for seed, r in ref.iterrows()]
        for variant, s, value in sweep_variants(tables):
            if s != setting:
                continue
            new = runs[(runs["case"] == case) & (runs["variant"] == variant)].set_index("seed")
            heaps += [(seed, sweep_coordinate(tables, setting, value), r) for seed, r in new.iterrows()]
        by_x = {sweep_coordinate(tables, setting, v): v for v in spec["sweeps"][setting]}
        for observable in spec["sweeps"]["observables"]:
            seeds = np.array([h[0] for h in heaps])
            x = np.array([h[1] for h in heaps], dtype=float)
            y = np.array([float(h[2][observable]) if h[2][observable] is not None else np.nan for h in heaps])
            spread = float(ref[observable].std(ddof=1))
            ok = np.isfinite(y)
            try:
                fit = stats.trend_equivalence(seeds[ok], x[ok], y[ok], x_ref, spread, spec["alpha"])
            except ValueError as err:
                rows += [{"setting": setting, "value": v, "observable": observable, "trend_note": str(err)}
                         for v in spec["sweeps"][setting]]
                continue
            for level, shift, low, high, holds in zip(fit.levels, fit.shift, fit.ci_low, fit.ci_high, fit.holds):
                rows.append({"setting": setting, "value": by_x[level], "observable": observable,
                             "trend_shift": shift, "trend_ci_low": low, "trend_ci_high": high, "trend_holds": holds,
                             "trend_linear": fit.linear, "trend_lack_of_fit_p": fit.lack_of_fit_p,
                             "trend_slope_heterogeneity_p": fit.slope_heterogeneity_p,
                             "trend_slope": fit.slope, "trend_slope_se": fit.slope_se})
    return pd.DataFrame(rows, columns=["setting", "value", "observable", "trend_shift", "trend_ci_low",
                                       "trend_ci_high", "trend_holds", "trend_linear", "trend_lack_of_fit_p",
                                       "trend_slope_heterogeneity_p", "trend_slope", "trend_slope_se", "trend_note"])


def plot_sweeps(table: pd.DataFrame, path: Path) -> None:
    """Paired difference from the reference in units of the seed-to-seed spread, per setting: per
    value the paired 90 % interval (points), and the pooled trend's shift with its 90 % band."""
    plt = pyplot()

    fig, axes = plt.subplots(1, len(SWEPT), figsize=(11.0, 4.0), constrained_layout=True)
    for ax, setting in zip(axes, SWEPT):
        sub = table[(table["setting"] == setting) & table["verdict"].isin(["equivalent", "not resolved", "different"])]
        for k, (observable, obs) in enumerate(sub.groupby("observable", sort=False)):
            x = obs["value"].to_numpy(float) * (1.0 + 0.03 * (k - 1.5))
            s = obs["spread_sd"].to_numpy(float)
            m = obs["mean_difference"].to_numpy(float)
            bar = ax.errorbar(x, m / s, yerr=[(m - obs["ci_low"]) / s, (obs["ci_high"] - m) / s], fmt="o", capsize=3,
                              label=observable)
            if "trend_shift" in obs and obs["trend_shift"].notna().all():
                # the pooled trend's shift and its 90 % interval (dashed: the line was rejected)
                order = np.argsort(x)
                style = "-" if bool(obs["trend_linear"].all()) else ":"
                colour = bar[0].get_color()
                ax.plot(x[order], (obs["trend_shift"].to_numpy(float) / s)[order], style, color=colour, lw=1.2)
                ax.fill_between(x[order], (obs["trend_ci_low"].to_numpy(float) / s)[order],
                                (obs["trend_ci_high"].to_numpy(float) / s)[order], color=colour, alpha=0.12)
        ax.axhspan(-1, 1, color="0.9", zorder=0)
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set(xscale="log" if setting == "youngs_modulus_cap" else "linear",
               xlabel={"rayleigh_fraction": "time step / Rayleigh time", "youngs_modulus_cap": "particle modulus cap (Pa)"}[setting],
               ylabel="difference from reference / seed-to-seed sd", title=f"sweep of {setting}")
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot(table: pd.DataFrame, path: Path) -> None:
    """Paired differences in units of their margin: 90 % intervals against the +-1 band."""
    plt = pyplot()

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
    several = tested["variant"].nunique() > 1
    ax.set_yticks(y, [f"{r.variant + ', ' if several else ''}{r.case}: {r.observable} (margin {r.margin:g})"
                      for r in tested.itertuples()], fontsize=8)
    pairs = "/".join(str(n) for n in sorted(set(tested["n_pairs"].astype(int))))
    ax.set_xlabel("variant - reference, in margins (90 % interval; grey: inside)", fontsize=9)
    ax.set_title(f"{', '.join(tested['variant'].unique())}: paired equivalence, {pairs} pairs", fontsize=10)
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
    h.add_argument("--variant", required=True, help="shortcut, reference, or a sweep point such as rayleigh_fraction-0.3")
    h.add_argument("--case", required=True)
    h.add_argument("--seed", type=int, required=True)
    h.add_argument("--restitution", nargs="+", required=True)
    h.add_argument("--runs", required=True)
    s = sub.choices["summarize"]
    s.add_argument("--heaps", nargs="+", required=True)
    s.add_argument("--cost", required=True)
    s.add_argument("--figure", required=True)
    s.add_argument("--variants", nargs="+", default=["shortcut"])
    s.add_argument("--cases", nargs="*", default=None)
    q = sub.add_parser("power", help="the paired TOST's power against the number of pairs, from pilot tables")
    q.add_argument("--scale", default="default")
    q.add_argument("--root", default=".")
    q.add_argument("--out", required=True)
    q.add_argument("--pilot", nargs="+", required=True, metavar="NAME=CSV")
    q.add_argument("--pairs", nargs="+", type=int, default=[6, 8, 10, 12, 15, 18, 21, 24, 30])
    q.add_argument("--target", type=float, default=0.8)
    w = sub.add_parser("sweeps")
    w.add_argument("--scale", default="default")
    w.add_argument("--root", default=".")
    w.add_argument("--out", required=True)
    w.add_argument("--heaps", nargs="+", required=True)
    w.add_argument("--limits", required=True)
    w.add_argument("--figure", required=True)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "heap":
            restitution = restitution_of(args.restitution, tables["repose"]["heap"]["restitution_mapping"])
            write_json(run_variant(tables, args.variant, args.case, args.seed, restitution, Path(args.runs)), args.out)
        elif args.step == "power":
            pilots = {}
            for item in args.pilot:
                name, _, path = item.partition("=")
                pilots[name] = pd.read_csv(path)
            write_csv(power_table(pilots, args.pairs, tables["equivalence"]["alpha"], args.target), args.out)
        elif args.step == "sweeps":
            table, limits = summarize_sweeps(tables, args.heaps)
            plot_sweeps(table, Path(args.figure))
            write_csv(limits, args.limits)
            write_csv(table, args.out)
        else:
            table, cost = summarize(tables, args.heaps, args.variants, args.cases)
            plot(table, Path(args.figure))
            write_csv(cost, args.cost)
            write_csv(table, args.out)
    except (config.TableError, LiggghtsError, ValueError, KeyError, OSError) as err:
        return cli.fail(str(err), f"{parser.prog} {args.step}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
