"""The measured-data diagnosis as a reader sees it: ``report.md`` and the figures ``residuals.png``,
``candidates.png``, ``surrogates.png``, ``heldout.png`` and ``proposals.png``.

Drawn from a diagnosis's fields (the dict `post.diagnosis_study.diagnose` writes as
``diagnosis.json``; values in base units, m, deg, 1), the candidates' and surrogates' figures also
from its fitted candidates (`post.diagnosis.assess_candidate`'s results, the surrogates). Nothing
here runs or fits: what is drawn is what the diagnosis decided.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from post import diagnosis, measured
from post.plotting import pyplot

__all__ = ["report", "dropped_proposal_line", "evidence_record", "plot_residuals", "plot_candidates", "plot_surrogates", "plot_heldout",
           "plot_proposals"]


def _cond(c: dict) -> str:
    return ", ".join(f"{k} {v:g}" if isinstance(v, (int, float)) else f"{k} {v}" for k, v in c.items())


def _short(row: dict) -> str:
    """A measurement's axis label: observable and condition values, e.g. ``rebound_height sand 340``."""
    return " ".join([row["observable"]] + [f"{v:g}" if isinstance(v, (int, float)) else str(v)
                                            for v in row["conditions"].values()])


def dropped_proposal_line(f: dict) -> str:
    """One `proposal_failures` entry (with its candidate) as a report's sentence."""
    at = ", ".join(f"{v:.4g}" for v in f["values"])
    return (f"Proposal dropped for {f['candidate']}: {f['setting']} failed in {f['runs_failed']} of "
            f"{f['runs']} design runs (at {at}): {f['reason']}.")



def _finite(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _design_holdout_p(candidate: dict, design) -> list:
    """Per measurement, `post.diagnosis.design_holdout`'s Bonferroni p of its surrogate (None for a
    measurement the candidate leaves unchanged, or a design too small to hold a point out)."""
    out = []
    for i, values in enumerate(candidate["design_values"]):
        if i in set(candidate.get("unchanged", ())):
            out.append(None)
            continue
        try:
            out.append(float(diagnosis.design_holdout(design.points, values, log_x=design.log).p_bonferroni))
        except ValueError:
            out.append(None)
    return out


def evidence_record(r, verdict, candidate: dict, design_note: str, chi2_fitted: float, moves: list[int]) -> dict:
    """One candidate's entry of diagnosis.json ``evidence``. ``r``: its `post.diagnosis.assess_candidate`
    result; ``verdict``: its `name_cause` verdict; ``candidate``: its ``design``, ``surrogates``,
    ``design_values`` (per measurement, per design point: the runs' values, base units) and
    ``correlation``; ``design_note``: the heaps per point, appended to the design's description;
    ``chi2_fitted``: in-sample at the fitted value; ``moves``: the measurements (indices) it moves."""
    design, held = candidate["design"], r.heldout
    return {"value": r.fit.best, "ci95": [r.fit.low, r.fit.high], "interval_kind": r.fit.kind,
            "log10_bayes": r.evidence.log10_bayes, "log10_marginal": r.evidence.log10_marginal,
            "statistic": "log10 Bayes factor against the baseline, uniform prior over the range, "
                         "normalised joint Gaussian likelihood at the fitted discrepancy",
            "discrepancy_tau": r.fit.tau, "rejected": r.fit.rejected, "fit_p_value": _finite(r.fit.p_value),
            "testable": verdict.testable, "untestable": list(verdict.untestable),
            "unpredicted": list(verdict.unpredicted),
            "heldout_by_condition": [
                {"condition": c, "moved": bool(mv), "prior_sd_ratio": _finite(q), "p_value": _finite(pv),
                 "log10_density_ratio": _finite(ld)}
                for c, mv, q, pv, ld in zip(held.conditions, held.moved, held.prior_sd_ratio, held.p_condition,
                                             held.log10_density)],
            "heldout_log10_score": _finite(held.log10_score) if len(held.conditions) else None,
            "correlation": list(candidate["correlation"].notes),
            "correlation_matrix": candidate["correlation"].matrix.tolist(),
            "baseline_value": design.baseline, "design_log": design.log,
            "prior": r.evidence.prior, "heldout_gain": _finite(held.gain),
            # over the moved measurements only: reported, read by no naming rule
            "heldout_gain_moved": _finite(held.gain_moved),
            "design": design.describe() + design_note,
            "lack_of_fit_p_min": min((s.lack_of_fit_p for s in candidate["surrogates"] if math.isfinite(s.lack_of_fit_p)),
                                     default=None),
            # each design point predicted by the surrogate through the others (Bonferroni over the
            # points), per measurement: reported, read by no naming rule
            "design_holdout_p": _design_holdout_p(candidate, design),
            # measurements (0-based rows) whose decks the candidate leaves unchanged: constant surrogates
            "unchanged": list(candidate["unchanged"]),
            # in-sample, at the fitted value: how much of the baseline's misfit the candidate can
            # remove at all (the held-out gain says whether it predicts)
            "chi2_fitted": chi2_fitted,
            "moves": moves,
            # the design runs themselves, per measurement (rows) and design point (columns): mean
            # and sd over the seeds, base units
            "design_points": [float(x) for x in design.points],
            "design_means": [[float(np.mean(v)) for v in per_m] for per_m in candidate["design_values"]],
            "design_sds": [[float(np.std(v, ddof=1)) if len(v) > 1 else None for v in per_m]
                           for per_m in candidate["design_values"]]}


def report(d: dict) -> str:
    """The diagnosis as Markdown: what the baseline gets wrong, the candidates, the decision."""
    lines = [f"# Diagnosis of `{d['dataset']}` ({d['scale']} scale)", "", f"Source: {d['source']}", "",
             f"**Named cause: {d['named_cause'] or 'none'}** ({d['reason']}).", ""]
    b = d["baseline"]
    lines += [f"## What the baseline gets wrong", "",
              f"chi2 = {b['chi2']:.2f} over {b['dof']} measurements, p = {b['p_value']:.3g} "
              f"(threshold {d['thresholds']['discrepancy_p']:g}).", "",
              "Values in base units (m, deg, 1); simulated: the mean over seeds (their sd).", "",
              "| # | observable | conditions | measured | simulated (sd) | z |", "|---|---|---|---|---|---|"]
    for r in b["measurements"]:
        lines.append(f"| {r['index']} | {r['observable']} | {_cond(r['conditions'])} | {r['measured']:.5g} +- "
                     f"{r['uncertainty']:.2g} | {r['simulated']:.5g} ({r['simulated_sd']:.2g}) | {r['z']:+.2f} |")
    sc = d.get("size_check")
    if sc:
        lines += ["", f"Finite heap size: the baseline's heaps again at {sc['particles_large']} particles "
                      f"(diagnosis scale {sc['particles']}): chi2 {sc['chi2_large']:.2f}, p = {sc['p_value_large']:.3g}"
                      + (" (the discrepancy is a finite-size artefact)." if sc["artefact"] else "."), "",
                  "| # | observable | simulated | at the larger size | shift (se) | z | z larger |",
                  "|---|---|---|---|---|---|---|"]
        for r in sc["measurements"]:
            lines.append(f"| {r['index']} | {r['observable']} | {r['simulated']:.5g} | {r['simulated_large']:.5g} | "
                         f"{r['shift']:+.3g} ({r['shift_se']:.2g}) | {r['z']:+.2f} | {r['z_large']:+.2f} |")
    ss = d.get("size_series")
    if ss:
        lines += ["", f"Finite heap size, measured: the baseline's heaps at {', '.join(map(str, ss['sizes']))} particles, "
                      f"{ss['form']}, extrapolated to the measured heaps ({ss['target']}). Moved there, the "
                      f"measurements give the baseline chi2 {ss['chi2_corrected']:.2f}, p = {ss['p_value_corrected']:.3g}"
                      + (": the simulated heap is too small." if ss["artefact"] else
                         "; the candidates are fitted to the measurements so moved." if ss.get("applied", True) else
                         f". Not applied: {ss['needed']}; the candidates are fitted to the measurements as given"
                         + (", and no physical cause is named while heap size moves the misfit towards them."
                            if ss.get("unseparated") else ".")), "",
                  "| # | observable | simulated | at the measured size (se) | shift (se) | share of the gap (se) | lack of fit p |",
                  "|---|---|---|---|---|---|---|"]
        for r in ss["measurements"]:
            share = "n/a" if r["share"] is None else f"{r['share']:.2f} ({r['share_se']:.2f})"
            lof = "n/a" if r["lack_of_fit_p"] is None else f"{r['lack_of_fit_p']:.3g}"
            lines.append(f"| {r['index']} | {r['observable']} | {r['simulated']:.5g} | {r['at_target']:.5g} "
                         f"({r['at_target_se']:.2g}) | {r['shift']:+.3g} ({r['shift_se']:.2g}) | {share} | {lof} |")
    elif d.get("heap_size_as_simulated"):
        lines += ["", "Finite heap size: the measured heaps hold as many grains as the simulated ones "
                      "(heap_particles): heap size moves nothing, and neither the size series nor the size check ran."]
    elif d.get("size_check") is None:
        lines += ["", "Finite heap size: not checked (no heap measurement, or no size_check_particles at this scale)."]
    lines += ["", "## Candidates", "", f"Tried: {', '.join(d['candidates_tried'])}.", "",
              f"chi2 fitted: over all {b['dof']} measurements at the fitted value (the baseline's {b['chi2']:.1f}).", "",
              f"moves: the measurements (#) the candidate moves by more than {d['thresholds']['min_noise_units']:g} "
              "unit(s) of noise over its range; "
              "one moved setting leaves nothing to hold out.", "",
              "fits: the candidate's own chi-square at its fit passes the gate the baseline failed; tau: the "
              "fitted model discrepancy (noise units) the evidence and interval are taken at; testable: every "
              "condition it moves is predicted from the others (untestable ones named).", "",
              "| candidate | fitted value | 95 % interval | chi2 fitted (p) | fits | tau | moves | testable | log10 BF | held-out gain |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for name, ev in sorted(d["evidence"].items(), key=lambda kv: -kv[1]["log10_marginal"]):
        gain = "n/a" if ev["heldout_gain"] is None else f"{ev['heldout_gain']:.2f}"
        fit_p = "n/a" if ev.get("fit_p_value") is None else f"{ev['fit_p_value']:.2g}"
        testable = "yes" if ev.get("testable") else ("no (" + ", ".join(map(str, ev.get("untestable") or [])) + ")"
                                                     if ev.get("untestable") else "no")
        lines.append(f"| {name} | {ev['value']:.4g} | [{ev['ci95'][0]:.4g}, {ev['ci95'][1]:.4g}] "
                     f"({ev['interval_kind']}) | {ev['chi2_fitted']:.1f} ({fit_p}) | {'no' if ev.get('rejected') else 'yes'} | "
                     f"{ev.get('discrepancy_tau', 0.0):.2g} | {', '.join(map(str, ev['moves'])) or '-'} | {testable} | "
                     f"{ev['log10_bayes']:+.2f} | {gain} |")
    holdout = {name: [p for p in ev.get("design_holdout_p") or [] if p is not None] for name, ev in d["evidence"].items()}
    if any(holdout.values()):
        lines += ["", "Surrogates' shape: each design point predicted by the surrogate through the others; the "
                      "smallest p over the points (Bonferroni) and over the measurements (times their count). "
                      "Small: the polynomial does not follow the candidate's own runs, and its fit, interval and "
                      "emulated power are in doubt (reported, read by no naming rule).", ""]
        for name, ps in sorted(holdout.items()):
            if ps:
                i = int(np.argmin(ps))
                worst = [j for j, p in enumerate(d["evidence"][name]["design_holdout_p"]) if p is not None][i]
                row = d["baseline"]["measurements"][worst]
                lines.append(f"- {name}: {min(1.0, min(ps) * len(ps)):.3g} (smallest at #{row['index']}, "
                             f"{_short(row)})")
    if d["gain"]:
        g = d["gain"]
        fmt = lambda x: "n/a" if x is None else f"{x:.3g}"
        lines += ["", f"Held-out (leave-one-condition-out) rms of standardised residuals, {g['candidate']}: "
                      f"baseline {fmt(g['heldout_rmse_before'])}, extended {fmt(g['heldout_rmse_after'])}, "
                      f"ratio {fmt(g['ratio'])}."]
    nm = d["next_measurement"]
    if nm and "setting" in nm and not nm.get("resolves", True):
        lines += ["", f"Next measurement: none ({nm['reason']}; the best, {nm['observable']} at {nm['setting']}, "
                      f"separates {nm['between'][0]} and {nm['between'][1]} by {nm['separation_in_noise']:.2f})."]
    elif nm and "setting" in nm:
        lines += ["", f"Next measurement: {nm['observable']} at {nm['setting']} separates {nm['between'][0]} and "
                      f"{nm['between'][1]} by {nm['separation_in_noise']:.2f} noise units."]
    elif nm:
        lines += ["", f"Next measurement: none ({nm['reason']})."]
    for f in d.get("proposals_failed", []):
        lines += ["", dropped_proposal_line(f)]
    amount = {"solid_volume": "; a candidate that changes the sizes keeps that heap's solid volume",
              "particle_count": "; a candidate that changes the sizes keeps that count"}[d["heap_amount"]]
    lines += ["", f"DEM runs: {d['n_dem_runs']} new, {d['n_runs_used']} used ({d['particles']} particles per heap "
                  f"of the studies' sizes{amount}, "
                  f"{len(d['seeds'])} seeds at the baseline, {d['design_points']} design points per candidate, "
                  f"{d['design_heap_seeds']} heap seed(s) per spaced point).", ""]
    return "\n".join(lines)


def plot_residuals(d: dict, path: Path) -> None:
    """Standardised residuals per measurement: the baseline and the named (or leading) candidate."""
    plt = pyplot()

    rows = d["baseline"]["measurements"]
    names = [_short(r) for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(rows)), 4.0))
    ax.bar(x - 0.2, [r["z"] for r in rows], 0.4, label=f"baseline (chi2 {d['baseline']['chi2']:.1f})")
    if d["extended"]:
        ax.bar(x + 0.2, d["extended"]["z"], 0.4,
               label=f"{d['extended']['candidate']} fitted (chi2 {d['extended']['chi2']:.1f})")
    for level in (-2, 2):
        ax.axhline(level, color="0.6", lw=0.8, ls="--")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, names, fontsize=7, rotation=30, ha="right")
    ax.set_ylabel("(simulated - measured) / combined sd")
    ax.set_title(f"{d['dataset']}: named cause {d['named_cause'] or 'none'}\n({d['reason']})", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_heldout(d: dict, path: Path) -> None:
    """Held-out predictions: each measurement's standardised residual when its condition was left out
    of the fit, for the baseline and the named (else leading) candidate."""
    plt = pyplot()

    rows = d["baseline"]["measurements"]
    names = [_short(r) for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(rows)), 4.0))
    g = d["gain"]
    if g and g["heldout_z_before"] and all(v is not None for v in g["heldout_z_before"]):
        ax.bar(x - 0.2, g["heldout_z_before"], 0.4, label=f"baseline (rms {g['heldout_rmse_before']:.2f})")
        ax.bar(x + 0.2, [v if v is not None else np.nan for v in g["heldout_z_after"]], 0.4,
               label=f"{g['candidate']}, fitted without the condition (rms {g['heldout_rmse_after']:.2f})")
        ax.set_title(f"{d['dataset']}: held-out predictions, gain {g['ratio']:.2f}", fontsize=9)
        ax.legend(fontsize=8)
    else:
        ax.set_title(f"{d['dataset']}: nothing to hold out (a single condition)", fontsize=9)
    for level in (-2, 2):
        ax.axhline(level, color="0.6", lw=0.8, ls="--")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, names, fontsize=7, rotation=30, ha="right")
    ax.set_ylabel("(predicted - measured) / combined sd")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_proposals(d: dict, path: Path) -> None:
    """What to measure next: per simulated proposal (setting and observable), how far the two
    compared candidates' predictions lie apart in units of the combined noise, best on top, against
    decks/diagnosis.yaml's min_noise_units; proposals dropped because their runs failed are listed."""
    plt = pyplot()

    nm = d["next_measurement"] or {}
    rows = nm.get("ranking", [])
    dropped = sorted({f"{f['setting']} ({f['candidate']} at {', '.join(f'{v:.3g}' for v in f['values'])}: "
                      f"{f['reason'].split(': ')[-1]})" for f in nm.get("dropped", [])})
    fig, ax = plt.subplots(figsize=(7.0, 1.2 + 0.32 * max(len(rows), 3) + 0.2 * len(dropped)))
    if rows:
        y = np.arange(len(rows))[::-1]
        sep = [r["separation_in_noise"] for r in rows]
        threshold = d["thresholds"]["min_noise_units"]
        ax.barh(y, sep, color=["tab:green" if v >= threshold else "0.6" for v in sep])
        ax.axvline(threshold, color="k", lw=0.8, ls="--", label=f"min_noise_units = {threshold:g}")
        ax.set_yticks(y, [f"{r['observable']}, {r['setting']}" for r in rows], fontsize=7)
        ax.set_xlabel(f"|{nm['between'][0]} - {nm['between'][1]}| / combined noise")
        ax.legend(fontsize=8, loc="lower right")
        title = f"{d['dataset']}: what to measure next"
    else:
        ax.set_axis_off()
        title = f"{d['dataset']}: no proposal ranked ({nm.get('reason', 'no candidate')})"
    if dropped:
        import textwrap

        title += "\n" + "\n".join(textwrap.wrap("dropped (runs failed): " + "; ".join(dropped), 90))
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_candidates(results, per_candidate, base, path: Path) -> None:
    """Each candidate's chi2 profile over its range, its interval and the baseline's chi2; a figure
    without candidates (the baseline alone) says so."""
    plt = pyplot()

    n = len(results)
    if n == 0:
        fig, ax = plt.subplots(figsize=(5.0, 2.0))
        ax.axis("off")
        ax.text(0.5, 0.5, f"no candidate tried: the baseline alone (chi2 {base.chi2:.1f})", ha="center",
                va="center", fontsize=9)
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return
    cols = min(4, n)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax, r in zip(axes.flat, results):
        ax.plot(r.fit.grid, r.fit.profile, lw=1.2)
        ax.axvspan(r.fit.low, r.fit.high, color="C1", alpha=0.2, lw=0)
        ax.axvline(r.fit.design.baseline, color="k", lw=0.8, ls=":")
        ax.plot(r.fit.design.points, np.interp(r.fit.design.points, r.fit.grid, r.fit.profile), "k.", ms=4)
        ax.set_title(f"{r.name}\nlog10 BF {r.evidence.log10_bayes:+.1f}, gain {r.heldout.gain:.2f}", fontsize=8)
        ax.set_xlabel(measured.CANDIDATES[r.name].unit, fontsize=7)
        ax.set_ylabel("chi2", fontsize=7)
        if r.fit.design.log:
            ax.set_xscale("log")
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(f"chi2 profiles (baseline chi2 {base.chi2:.1f}; dotted: baseline value; band: 95 % interval)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_surrogates(results, per_candidate, d: dict, path: Path) -> None:
    """What each candidate does to each measurement: the design runs (mean and sd over seeds, dots;
    for a measurement whose deck the candidate leaves unchanged the baseline's alone, labelled),
    the surrogate (line, its 95 % band), the measured value (band of its uncertainty) and
    the fitted value with its interval (vertical band). One row per candidate, one column per
    measurement, in the measurement's base unit; a figure without candidates says so."""
    plt = pyplot()

    rows_m = d["baseline"]["measurements"]
    n_r, n_c = max(1, len(results)), max(1, len(rows_m))
    fig, axes = plt.subplots(n_r, n_c, figsize=(2.5 * n_c, 2.1 * n_r), squeeze=False)
    if not results:
        axes[0, 0].text(0.5, 0.5, f"no candidate tried ({d['reason']})", ha="center", va="center", fontsize=9)
        axes[0, 0].axis("off")
    for i, r in enumerate(results):
        info = per_candidate[r.name]
        points = np.asarray(info["design"].points, dtype=float)
        grid = np.linspace(points.min(), points.max(), 121)
        if info["design"].log:
            grid = np.geomspace(points.min(), points.max(), 121)
        for j, (row, sur, samples) in enumerate(zip(rows_m, info["surrogates"], info["design_values"])):
            ax = axes[i, j]
            mean, se = sur.predict(grid)
            ax.fill_between(grid, mean - 1.96 * se, mean + 1.96 * se, color="C0", alpha=0.2, lw=0)
            ax.plot(grid, mean, color="C0", lw=1.0)
            means = [np.mean(v) for v in samples]
            sds = [np.std(v, ddof=1) if len(v) > 1 else 0.0 for v in samples]
            if j in info.get("unchanged", ()):
                # the deck is the baseline's at every point: only the baseline's runs are data
                b = info["design"].baseline_index
                ax.errorbar(points[b], means[b], yerr=sds[b], fmt="k.", ms=3, lw=0.8, capsize=2)
                ax.text(0.03, 0.95, "deck unchanged: constant", transform=ax.transAxes, fontsize=5, va="top")
            else:
                ax.errorbar(points, means, yerr=sds, fmt="k.", ms=3, lw=0.8, capsize=2)
            ax.axhspan(row["measured"] - row["uncertainty"], row["measured"] + row["uncertainty"], color="C3",
                       alpha=0.2, lw=0)
            ax.axhline(row["measured"], color="C3", lw=0.8)
            ax.axvspan(r.fit.low, r.fit.high, color="C1", alpha=0.15, lw=0)
            ax.axvline(r.fit.best, color="C1", lw=0.8)
            if info["design"].log:
                ax.set_xscale("log")
            ax.tick_params(labelsize=6)
            if i == 0:
                ax.set_title(_short(row), fontsize=7)
            if j == 0:
                ax.set_ylabel(r.name, fontsize=7)
            if i == n_r - 1:
                ax.set_xlabel(f"{r.name} ({measured.CANDIDATES[r.name].unit})", fontsize=6)
    fig.suptitle(f"{d['dataset']}: each candidate's design runs and surrogate against each measurement "
                 "(red: measured +- uncertainty; orange: fitted value and 95 % interval)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
