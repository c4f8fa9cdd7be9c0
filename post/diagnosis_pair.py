"""Two candidates at once: the additive model of two diagnosed candidates, fitted to a dataset.

    python -m post.diagnosis_pair --scale S --measured DATA.yaml --restitution CSV... --runs DIR \
        --candidates A B --out DIR [--check] [--workers 2] [--cached-only]

When two candidates each remove a different part of a baseline's misfit (the paper's data: the
rubber's size the segregation, the particle-particle restitution the sand heap's angle), neither
alone fits, and the question is what both together do. Each candidate's design runs are the
single-candidate diagnosis's (`post.diagnosis_study.candidate_design`: the same cached runs), and
the pair's prediction adds the two effects to the baseline (`post.diagnosis.pair_predictions`).
That additivity is a hypothesis: ``--check`` runs the DEM at the pair's fitted values (every
measured condition, the scale's design heap seeds) and compares it with the additive prediction,
per measurement, in units of the prediction's and the runs' noise. Without ``--check`` the result
rests on the hypothesis, and ``pair.json`` says so (``additivity_checked``: false).

Writes ``pair.json`` (written last: its presence means the fit is complete), ``pair.md`` and
``pair.png`` (the chi-square map with both parameters' intervals; per measurement the measured
value, the baseline, each candidate alone at its fit, the pair, and the check's runs).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from scipy import stats

from post import cli, config, diagnosis, extensions, measured
from post.diagnosis_report import dropped_proposal_line
from post.diagnosis_runs import Campaign, MissingRuns, _samples, observable_values
from post.diagnosis_study import (_diagnosis_table, _num, _setup, candidate_design, design_surrogates, measured_arrays,
                                  point_groups, proposal_failures, proposal_items, select_candidates,
                                  unchanged_settings)
from post.io import write_json
from post.plotting import pyplot

__all__ = ["fit_pair_to_data", "main"]


def fit_pair_to_data(root: Path, scale: str, measured_path: Path, restitution_csvs: list[str], runs: Path,
                     names: tuple[str, str], outdir: Path, workers: int = 1, cached_only: bool = False,
                     check: bool = False) -> dict:
    """Fit candidates ``names`` together to ``measured_path`` and write ``outdir``/pair.json.

    Raises `config.TableError` for an unknown candidate or the same candidate twice, and
    `MissingRuns` with ``cached_only`` when a design run is not cached.
    """
    if len(set(names)) != 2:
        raise config.TableError(f"candidates {list(names)}: a pair needs two different candidates")
    data = measured.load_measured(measured_path, root)
    tables, exts, e = _setup(root, scale, restitution_csvs)
    exts = select_candidates(exts, list(names), root)
    thresholds = diagnosis.load_thresholds(root / "decks" / "diagnosis.yaml")
    table = _diagnosis_table(root)
    dscale = tables["scale"]["diagnosis"]
    seeds = list(range(dscale["seeds"]))
    heap_seeds = seeds[:dscale["design_heap_seeds"]]
    campaign = Campaign(workers, cached_only)
    ms = data.measurements
    arrays = measured_arrays(data)
    settings_of, settings, labels, y, u = arrays.settings_of, arrays.settings, arrays.labels, arrays.y, arrays.u

    base = _samples(campaign, tables, e, settings, seeds, runs, "baseline")
    proposals, prop_items = proposal_items(tables, table, settings)
    fits, alone, new_surrogates, dropped = {}, {}, {}, []
    for name in names:
        design, point_samples = candidate_design(campaign, tables, e, exts[name], settings, seeds, heap_seeds, runs,
                                                 proposals=proposals)
        unchanged = unchanged_settings(tables, e, exts[name], design, list(settings) + list(proposals), seeds[0], runs)
        surrogates = design_surrogates(design, point_samples, [(s, m.observable) for s, m in zip(settings_of, ms)],
                                       unchanged)
        fits[name] = (design, surrogates)
        alone[name] = diagnosis.assess_candidate(name, surrogates, y, u, labels, design, thresholds)
        failed = proposal_failures(design, point_samples, proposals)
        dropped += [{"setting": s.label, "candidate": name, **why} for s, why in failed.items()]
        new_surrogates[name] = [None if s in failed else design_surrogates(design, point_samples, [(s, o)], unchanged)[0]
                                for s, o in prop_items]
    (design_a, sur_a), (design_b, sur_b) = fits[names[0]], fits[names[1]]
    pair = diagnosis.fit_pair(names, sur_a, design_a, sur_b, design_b, y, u, labels,
                              confidence=thresholds.confidence)
    base_res = diagnosis.residuals(y, u, [observable_values(base, s, m.observable) for s, m in zip(settings_of, ms)],
                                   flag_z=thresholds.flag_z)

    checked = None
    if check:
        # the DEM at the pair's fitted values: both extensions applied, as each alone is applied
        x_a, x_b = pair.best
        both = extensions.apply(extensions.apply(tables, exts[names[0]], x_a), exts[names[1]], x_b)
        groups = point_groups(design_a, x_a, settings, seeds, heap_seeds)
        runs_at = {}
        for group_settings, group_seeds in groups:
            if group_settings:
                runs_at.update(_samples(campaign, both, e, group_settings, group_seeds, runs,
                                        f"{names[0]} = {x_a:.4g} with {names[1]} = {x_b:.4g}"))
        rows = []
        for i, (s, m) in enumerate(zip(settings_of, ms)):
            v = observable_values(runs_at, s, m.observable)
            seed_sd = max(sur_a[i].pooled_sd, sur_b[i].pooled_sd)   # the designs' seed noise of this quantity
            se = math.sqrt(pair.prediction_sd[i] ** 2 + seed_sd**2 / len(v))
            rows.append({"index": m.index, "observable": m.observable, "conditions": m.conditions,
                         "dem_mean": float(v.mean()), "dem_runs": [float(x) for x in v],
                         "additive": float(pair.prediction[i]), "additive_sd": float(pair.prediction_sd[i]),
                         "z": float((v.mean() - pair.prediction[i]) / se)})
        z = np.array([r["z"] for r in rows])
        chi2 = float(z @ z)
        checked = {"at": {names[0]: x_a, names[1]: x_b}, "measurements": rows, "chi2": chi2, "dof": len(z),
                   "p_value": float(stats.chi2.sf(chi2, len(z))),
                   "measured_chi2_of_dem": float((((np.array([r["dem_mean"] for r in rows]) - y) / u) ** 2).sum())}

    next_measurements = proposal_table(names, fits, alone, new_surrogates, prop_items, y, u,
                                       table["measurement_noise"])

    def one(name):
        r = alone[name]
        return {"value": r.fit.best, "ci95": [r.fit.low, r.fit.high], "interval_kind": r.fit.kind,
                "chi2_fitted": float(r.fit.chi2_min), "log10_bayes": r.evidence.log10_bayes,
                "log10_marginal": r.evidence.log10_marginal, "heldout_gain": _num(r.heldout.gain),
                "prediction": [float(v) for v in diagnosis.predictive(fits[name][1], r.fit)[0]]}

    out = {
        "dataset": data.dataset, "scale": scale, "candidates": list(names),
        "model": "additive: baseline + each candidate's effect from its own baseline (post.diagnosis.pair_predictions)",
        "fitted": {names[0]: pair.best[0], names[1]: pair.best[1]},
        "ci95": {names[0]: list(pair.intervals[0]), names[1]: list(pair.intervals[1])},
        "chi2": pair.chi2_min, "dof": pair.dof, "p_value": _num(pair.p_value),
        "chi2_baseline_surrogates": pair.chi2_baseline, "baseline": {"chi2": base_res.chi2, "dof": base_res.dof,
                                                                     "p_value": base_res.p_value},
        "log10_bayes": pair.log10_bayes, "log10_marginal": pair.log10_marginal,
        "log10_bayes_over_each": {n: pair.log10_marginal - alone[n].evidence.log10_marginal for n in names},
        "heldout": ({"rmse_before": pair.heldout.rmse_baseline, "rmse_after": pair.heldout.rmse_fitted,
                     "gain": _num(pair.heldout.gain),
                     "z_before": [float(v) for v in pair.heldout.z_baseline],
                     "z_after": [float(v) for v in pair.heldout.z_fitted]} if pair.heldout else None),
        "measurements": [{"index": m.index, "observable": m.observable, "conditions": m.conditions,
                          "measured": float(y[i]), "uncertainty": float(u[i]), "baseline": float(base_res.sim_mean[i]),
                          "pair": float(pair.prediction[i]), "pair_sd": float(pair.prediction_sd[i])}
                         for i, m in enumerate(ms)],
        "alone": {n: one(n) for n in names},
        "additivity_checked": checked is not None, "check": checked,
        # what would test the pair: its prediction of each proposed measurement against the simpler models
        "next_measurements": next_measurements, "next_settings": combined_by_setting(next_measurements),
        "proposals_failed": dropped,
        "min_heldout_gain": thresholds.min_heldout_gain,
        "n_dem_runs": campaign.new_runs, "heap_amount": dscale["heap_amount"],
        "measurement_noise": {k: float(v) for k, v in table["measurement_noise"].items()},
    }
    outdir.mkdir(parents=True, exist_ok=True)
    plot_pair(out, pair, design_a, design_b, sur_a, sur_b, y, u, outdir / "pair.png")
    (outdir / "pair.md").write_text(report(out))
    write_json(out, outdir / "pair.json")
    return out


def proposal_table(names, fits, alone, new_surrogates, prop_items, y, u, noise: dict) -> list[dict]:
    """Each proposed measurement both candidates could simulate: the pair's posterior predictive
    (`diagnosis.pair_predictive`), each candidate's alone (`diagnosis.predictive`) and the baseline's
    (both surrogates at their baselines), and how far the pair lies from each of the three in units of
    the combined noise (the measurement's stated noise and both predictions' sds). Ranked by the
    smallest of the three: a measurement that would tell the pair from every simpler model first."""
    (design_a, sur_a), (design_b, sur_b) = fits[names[0]], fits[names[1]]
    usable = [i for i in range(len(prop_items)) if all(new_surrogates[n][i] is not None for n in names)]
    if not usable:
        return []
    new_a = [new_surrogates[names[0]][i] for i in usable]
    new_b = [new_surrogates[names[1]][i] for i in usable]
    pair_m, pair_sd = diagnosis.pair_predictive(sur_a, design_a, sur_b, design_b, y, u, new_a, new_b)
    base_m, base_v = diagnosis.pair_predictions(new_a, design_a, [design_a.baseline], new_b, design_b,
                                                [design_b.baseline])
    others = {"baseline": (base_m[0, 0], np.sqrt(base_v[0, 0]))}
    for n, new in ((names[0], new_a), (names[1], new_b)):
        others[f"{n} alone"] = diagnosis.predictive(new, alone[n].fit)
    rows = []
    for k, i in enumerate(usable):
        s, o = prop_items[i]
        e = float(noise[o])
        row = {"setting": s.label, "observable": o, "noise": e, "pair": float(pair_m[k]), "pair_sd": float(pair_sd[k]),
               "predictions": {n: float(m[k]) for n, (m, _) in others.items()},
               "separation_in_noise": {n: float(abs(pair_m[k] - m[k]) / math.sqrt(e**2 + pair_sd[k] ** 2 + sd[k] ** 2))
                                       for n, (m, sd) in others.items()}}
        row["least_separation"] = min(row["separation_in_noise"].values())
        rows.append(row)
    return sorted(rows, key=lambda r: -r["least_separation"])


def combined_by_setting(rows: list[dict]) -> list[dict]:
    """One proposed setting (one heap, one drop) gives all its observables at once: per setting, the
    root sum of squares of each observable's separation from each simpler model (`proposal_table`'s
    rows), and the least of them, best first. It treats the observables' prediction errors as
    independent, which they are not quite (they share the fitted parameters): an approximation."""
    by: dict[str, dict[str, float]] = {}
    for r in rows:
        acc = by.setdefault(r["setting"], {})
        for n, v in r["separation_in_noise"].items():
            acc[n] = acc.get(n, 0.0) + v**2
    out = [{"setting": k, "observables": [r["observable"] for r in rows if r["setting"] == k],
            "separation_in_noise": {n: math.sqrt(v) for n, v in acc.items()},
            "least_separation": math.sqrt(min(acc.values()))} for k, acc in by.items()]
    return sorted(out, key=lambda r: -r["least_separation"])


def report(d: dict) -> str:
    a, b = d["candidates"]
    fa, fb = d["fitted"][a], d["fitted"][b]
    lines = [f"# {d['dataset']}: {a} and {b} together", "",
             f"Model: {d['model']}.", "",
             f"Fitted: {a} = {fa:.4g} (95 %: {d['ci95'][a][0]:.4g} to {d['ci95'][a][1]:.4g}), "
             f"{b} = {fb:.4g} (95 %: {d['ci95'][b][0]:.4g} to {d['ci95'][b][1]:.4g}).",
             f"chi2 {d['chi2']:.2f} on {d['dof']} dof (the baseline's runs: {d['baseline']['chi2']:.2f} on "
             f"{d['baseline']['dof']}); log10 BF against the baseline {d['log10_bayes']:.2f}; over "
             + ", ".join(f"{n} alone {v:+.2f}" for n, v in d["log10_bayes_over_each"].items()) + "."]
    h = d["heldout"]
    if h:
        lines.append(f"Held out by condition: rms z {h['rmse_before']:.2f} (baseline) -> {h['rmse_after']:.2f} "
                     f"(the pair), gain {h['gain'] if h['gain'] is None else round(h['gain'], 2)} "
                     f"(a named cause needs {d['min_heldout_gain']:g}).")
    lines += ["", "| measurement | measured | baseline | " + " | ".join(f"{n} alone" for n in (a, b)) + " | pair |",
              "|---|---|---|---|---|---|"]
    for i, m in enumerate(d["measurements"]):
        cond = ", ".join(f"{k} {v}" for k, v in m["conditions"].items())
        lines.append(f"| {m['observable']} ({cond}) | {m['measured']:.4g} +- {m['uncertainty']:.2g} | "
                     f"{m['baseline']:.4g} | " + " | ".join(f"{d['alone'][n]['prediction'][i]:.4g}" for n in (a, b))
                     + f" | {m['pair']:.4g} +- {m['pair_sd']:.2g} |")
    c = d["check"]
    if c:
        lines += ["", f"Additivity checked by DEM runs at the fitted pair: chi2 {c['chi2']:.2f} on {c['dof']} "
                      f"(p = {c['p_value']:.3g}) between the runs and the additive prediction; the runs' own "
                      f"chi2 against the measurements {c['measured_chi2_of_dem']:.2f} (measurement noise only)."]
        for r in c["measurements"]:
            lines.append(f"- {r['observable']} {r['conditions']}: DEM {r['dem_mean']:.4g}, additive "
                         f"{r['additive']:.4g} +- {r['additive_sd']:.2g}, z {r['z']:+.2f}")
    else:
        lines += ["", "Additivity not checked (run with --check): the pair's prediction rests on it."]
    nxt = d.get("next_measurements") or []
    if nxt:
        lines += ["", "What would test the pair: its prediction of each proposed measurement, and its distance "
                      "from each simpler model in units of the combined noise (best first).", "",
                  "| proposed | pair | " + " | ".join(nxt[0]["predictions"]) + " | least separation |",
                  "|---|---|" + "---|" * len(nxt[0]["predictions"]) + "---|"]
        for r in nxt:
            lines.append(f"| {r['observable']} at {r['setting']} | {r['pair']:.4g} +- {r['pair_sd']:.2g} | "
                         + " | ".join(f"{v:.4g} ({r['separation_in_noise'][n]:.2f})" for n, v in r["predictions"].items())
                         + f" | {r['least_separation']:.2f} |")
        lines += ["", "Per setting, its observables together (root sum of squares; their errors taken as "
                      "independent, an approximation):", ""]
        for r in d["next_settings"]:
            lines.append(f"- {r['setting']} ({', '.join(r['observables'])}): "
                         + ", ".join(f"{n} {v:.2f}" for n, v in r["separation_in_noise"].items())
                         + f"; least {r['least_separation']:.2f}")
    for f in d.get("proposals_failed", []):
        lines += ["", dropped_proposal_line(f)]
    lines += ["", f"DEM runs: {d['n_dem_runs']} new.", ""]
    return "\n".join(lines)


def plot_pair(d, pair, design_a, design_b, sur_a, sur_b, y, u, path: Path) -> None:
    plt = pyplot()

    a, b = d["candidates"]
    ga, gb = design_a.grid(121), design_b.grid(121)
    mean, var = diagnosis.pair_predictions(sur_a, design_a, ga, sur_b, design_b, gb)
    dev = ((mean - y) ** 2 / (var + u**2)).sum(axis=-1)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1, 1.4]})
    im = ax.contourf(gb, ga, np.log10(dev), levels=20, cmap="viridis")
    ax.contour(gb, ga, dev - dev.min(), levels=[5.99], colors="w", linewidths=1.2)
    fig.colorbar(im, ax=ax, label="log10 chi2")
    ax.plot([design_b.baseline], [design_a.baseline], "wo", ms=6, label="baseline")
    ax.plot([pair.best[1]], [pair.best[0]], "r*", ms=12, label="fitted pair")
    if d["check"]:
        ax.plot([d["check"]["at"][b]], [d["check"]["at"][a]], "kx", ms=9, label="DEM check")
    ax.set_xlabel(f"{b} ({measured.CANDIDATES[b].unit})")
    ax.set_ylabel(f"{a} ({measured.CANDIDATES[a].unit})")
    ax.set_title("chi2 of the additive pair (white: 95 % joint region)", fontsize=8)
    ax.legend(fontsize=7, loc="best")
    rows = d["measurements"]
    k = np.arange(len(rows))
    z = lambda v: (np.asarray(v) - y) / u   # noqa: E731 - in units of the measurement's uncertainty
    bx.axhspan(-1, 1, color="0.9")
    bx.plot(k, z([r["baseline"] for r in rows]), "ks", label="baseline (its runs)")
    for n, mk in ((a, "^"), (b, "v")):
        bx.plot(k, z(d["alone"][n]["prediction"]), mk, label=f"{n} alone")
    bx.errorbar(k, z([r["pair"] for r in rows]), yerr=np.array([r["pair_sd"] for r in rows]) / u, fmt="r*", ms=10,
                label="the pair (additive)")
    if d["check"]:
        bx.plot(k, z([r["dem_mean"] for r in d["check"]["measurements"]]), "kx", ms=9, label="DEM at the pair")
    bx.axhline(0, color="0.5", lw=0.8)
    bx.set_xticks(k, [f"{r['observable']}\n" + ", ".join(f"{v}" for v in r["conditions"].values()) for r in rows],
                  fontsize=6)
    bx.set_ylabel("(prediction - measured) / uncertainty")
    bx.legend(fontsize=7)
    fig.suptitle(f"{d['dataset']}: {a} and {b} together", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.diagnosis_pair", description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=".")
    parser.add_argument("--scale", default="default")
    parser.add_argument("--measured", required=True)
    parser.add_argument("--restitution", nargs="+", required=True, help="restitution calibration CSVs")
    parser.add_argument("--runs", required=True, help="run cache directory (the diagnosis's)")
    parser.add_argument("--candidates", nargs=2, required=True, metavar=("A", "B"))
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--cached-only", action="store_true", help="run no simulation (refused with --check "
                        "unless the check's runs are cached)")
    parser.add_argument("--check", action="store_true", help="run the DEM at the fitted pair to test additivity")
    args = parser.parse_args(argv)
    try:
        d = fit_pair_to_data(Path(args.root), args.scale, Path(args.measured), args.restitution, Path(args.runs),
                             tuple(args.candidates), Path(args.out), args.workers, args.cached_only, args.check)
    except (config.TableError, MissingRuns) as err:
        return cli.fail(str(err))
    print(report(d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
