"""Power of the measured-data diagnosis on planted data: synthetic datasets synthesized and diagnosed
as any dataset, and designs compared on the same datasets (``python -m post.diagnosis_study power``,
``power-table`` and ``compare-designs``).

A dataset is one truth (a candidate at a planted magnitude and a truth seed, or the null: nothing
planted), synthesized by `post.diagnosis_study.synthesize` and diagnosed by
`post.diagnosis_study.diagnose`, through the same run cache. The results are shares of datasets
(fractions, 0 to 1), each with its Clopper-Pearson 95 % interval: the right cause named, a wrong one,
the planted value inside the reported 95 % interval, and for the null the false alarms. The power
over the emulator, without DEM runs, is `post.power_emulator`.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import numpy as np
import yaml

from post import config, diagnosis, extensions
from post import stats as stats_module
from post.plotting import pyplot

__all__ = ["power", "TEST_GAIN", "compare_designs", "power_summary", "plot_power",
           "plot_design_comparison"]


def power(root: Path, scale: str, restitution_csvs: list[str], runs: Path, outdir: Path, planted: dict[str, list[float]],
          seeds: list[int], null_seeds: list[int], observables: list[str], conditions: dict, workers: int = 1,
          candidates: list[str] | None = None, cached_only: bool = False, design_heap_seeds: int | None = None):
    """How often the diagnosis names the planted cause, a wrong one, or one where none was planted.

    ``planted``: candidate -> magnitudes; each (candidate, magnitude, truth seed) and each null seed
    is one synthetic dataset (truth files written to ``outdir/truths``), synthesized and diagnosed as
    any dataset. Returns (per-dataset rows, summary rows) as DataFrames and writes them as
    ``power_runs.csv`` and ``power.csv``: per candidate and magnitude the share of right causes,
    wrong causes, and of truths inside the reported 95 % interval (of the planted candidate's fit,
    named or not); for the null the false-alarm share; with the datasets' count. ``candidates``: the
    candidates each dataset is diagnosed against (default all of decks/extensions.yaml); a planted
    candidate must be among them.
    """
    import pandas as pd

    # each dataset is synthesized and diagnosed as any (post.diagnosis_study imports this module)
    from post.diagnosis_study import diagnose, synthesize
    from post.io import write_csv

    if candidates is not None and set(planted) - set(candidates):
        raise config.TableError(f"planted candidates {sorted(set(planted) - set(candidates))} are not among the "
                                f"candidates diagnosed ({', '.join(candidates)}): they could never be named")
    outdir.mkdir(parents=True, exist_ok=True)
    jobs = [(c, v, k) for c, values in planted.items() for v in values for k in seeds] + [(None, None, k) for k in null_seeds]
    rows = []
    for number, (cand, value, k) in enumerate(jobs):
        # a blind name: the synthetic file (its dataset and source) says nothing of what was planted
        name = f"power-{number:03d}"
        truth = {"dataset": name, "extension": cand or "none", "value": value, "seed": k, "observables": observables}
        if conditions:
            truth["conditions"] = conditions
        tpath = outdir / "truths" / f"{name}.yaml"
        tpath.parent.mkdir(parents=True, exist_ok=True)
        tpath.write_text(yaml.safe_dump(truth, sort_keys=False))
        mpath = outdir / "synthetic" / f"{name}.yaml"
        synthesize(root, scale, tpath, restitution_csvs, runs, mpath, workers, cached_only)
        d = diagnose(root, scale, mpath, restitution_csvs, runs, outdir / "diagnoses" / name, workers, figures=False,
                     candidates=candidates, cached_only=cached_only, design_heap_seeds=design_heap_seeds)
        ev = d["evidence"].get(cand) if cand else None
        rows.append({"dataset": name, "candidate": cand or "none", "value": value, "truth_seed": k,
                     "named_cause": d["named_cause"],
                     "reason": d["reason"], "right": d["named_cause"] == cand if cand else None,
                     "wrong": (d["named_cause"] is not None and d["named_cause"] != cand),
                     "fitted": ev["value"] if ev else None, "ci_low": ev["ci95"][0] if ev else None,
                     "ci_high": ev["ci95"][1] if ev else None,
                     "in_interval": (ev["ci95"][0] <= value <= ev["ci95"][1]) if ev else None,
                     "gain": d["gain"]["ratio"] if d["gain"] else None, "baseline_p": d["baseline"]["p_value"],
                     "n_dem_runs": d["n_dem_runs"]})
        print(f"[power] {name}: named {d['named_cause']} ({d['reason']})", file=sys.stderr, flush=True)
    runs_df = pd.DataFrame(rows)
    summary_df = power_summary(runs_df)
    write_csv(runs_df, outdir / "power_runs.csv")
    write_csv(summary_df, outdir / "power.csv")
    plot_power(summary_df, outdir / "power.png", _baselines(root, scale))
    return runs_df, summary_df


def _baselines(root: Path, scale: str) -> dict[str, float]:
    """Each candidate's baseline value at ``scale`` (decks/extensions.yaml against the tables)."""
    return {n: x.baseline for n, x in extensions.load_extensions(config.load_tables(root, scale), root).items()}


#: The held-out gain a planted-effect test asks for (tests/test_workflow_diagnosis*.py).
TEST_GAIN = 2.0


def compare_designs(runs_by_design: dict, reference: str, margin: float, alpha: float = 0.05):
    """Designs compared on the same synthetic datasets, paired by dataset (`power` rows recomputed
    from cached runs with another design, e.g. ``--design-heap-seeds``).

    ``runs_by_design``: design label -> `power` rows (DataFrame: ``set``, ``dataset``, ``candidate``,
    ``named_cause``, ``right``, ``wrong``, ``in_interval``), every design over the same datasets.
    Per design other than ``reference`` and per share (right cause, wrong cause and truth in the
    interval over the planted datasets; the false alarm over the null ones): the paired
    differences design - reference (1 or -1 where the two disagree), their (1 - 2 alpha) interval
    and the paired TOST's verdict at ``margin`` (a share, e.g. 0.10: the targets' own step), with
    how many datasets moved up and down; and the share of datasets given the same verdict (the same
    named cause or none). Raises on designs over different datasets.
    """
    import pandas as pd

    from post import stats as pstats

    key = ["set", "dataset"]
    ref = runs_by_design[reference].set_index(key).sort_index()
    rows = []
    for label, runs in runs_by_design.items():
        if label == reference:
            continue
        other = runs.set_index(key).sort_index()
        if not other.index.equals(ref.index):
            missing = sorted(set(ref.index) ^ set(other.index))[:3]
            raise ValueError(f"design {label!r} and the reference {reference!r} are not over the same datasets "
                             f"(e.g. {missing}): a paired comparison needs the same synthetic data")
        planted = ref["candidate"] != "none"
        same = (ref["named_cause"].fillna("-") == other["named_cause"].fillna("-"))
        shares = [("right_cause", "right", planted), ("wrong_cause", "wrong", planted),
                  ("interval_coverage", "in_interval", planted), ("false_alarm", "wrong", ~planted)]
        for share, col, mask in shares:
            if mask.sum() < 2:
                continue
            a = ref.loc[mask, col].astype(float).to_numpy()
            b = other.loc[mask, col].astype(float).to_numpy()
            eq = pstats.tost_paired(a, b, margin, alpha)
            rows.append({"design": label, "reference": reference, "share": share, "datasets": int(mask.sum()),
                         "reference_share": float(a.mean()), "design_share": float(b.mean()),
                         "up": int((b > a).sum()), "down": int((b < a).sum()), "difference": eq.mean_difference,
                         "ci_low": eq.ci_low, "ci_high": eq.ci_high, "margin": margin, "p_tost": eq.p_tost,
                         "verdict": eq.verdict, "resolved_below": eq.resolved_below,
                         "same_verdict": float(same[mask].mean())})
    return pd.DataFrame(rows)


def power_summary(runs):
    """Per planted candidate and magnitude (and the null, candidate ``none``), from the per-dataset
    rows of `power`: the datasets' count; the shares naming the right cause, a wrong one, and (null)
    any cause; the share whose planted value lies inside the reported 95 % interval; the held-out
    gain's median and minimum; ``all_three``, the share meeting what a planted-effect test asks
    (right cause, truth in the interval, gain >= `TEST_GAIN`), from which a test's magnitude is chosen;
    and why nothing was named where that is a reason to read (``not_separated``: two candidates
    within the decisive margin; ``finite_size``: refused by the size check), as shares."""
    import pandas as pd

    summary = []
    for (cand, value), g in runs.groupby(["candidate", "value"], dropna=False, sort=False):
        planted_row = cand != "none"
        gains = g["gain"].astype(float)
        # eq(True): a missing entry (no fit, no gain) counts as not met, never as True
        right, wrong, inside = g["right"].eq(True), g["wrong"].eq(True), g["in_interval"].eq(True)
        met = (right & inside & (gains >= TEST_GAIN)) if planted_row else None
        row = {"candidate": cand, "value": value, "datasets": len(g),
               "right_cause": float(right.mean()) if planted_row else None,
               "wrong_cause": float(wrong.mean()),
               "false_alarm": None if planted_row else float(g["named_cause"].notna().mean()),
               "interval_coverage": float(inside.mean()) if planted_row else None,
               "median_gain": float(gains.median()) if planted_row else None,
               "min_gain": float(gains.min()) if planted_row else None,
               "all_three": float(met.mean()) if planted_row else None,
               "not_separated": float(g["reason"].eq(diagnosis.NOT_SEPARATED).mean()),
               "finite_size": float(g["reason"].isin([diagnosis.SIZE_ARTEFACT, diagnosis.HEAP_TOO_SMALL]).mean()),
               "misspecified": float(g["reason"].eq(diagnosis.MISSPECIFIED).mean()),
               "not_testable": float(g["reason"].eq(diagnosis.NOT_TESTABLE).mean())}
        # each rate with its Clopper-Pearson 95 % interval (one dataset, one trial)
        for share in ("right_cause", "wrong_cause", "false_alarm", "interval_coverage", "all_three"):
            if row[share] is not None:
                row[f"{share}_low"], row[f"{share}_high"] = stats_module.clopper_pearson(
                    int(round(row[share] * len(g))), len(g))
        summary.append(row)
    return pd.DataFrame(summary)


#: The rates a DEM power table and an emulated one are compared on.
COMPARED_SHARES = ("right_cause", "wrong_cause", "false_alarm", "interval_coverage", "all_three")


def compare_power(emulated, dem, alpha: float = 0.05):
    """The DEM power table's rates against the emulator's, per candidate, magnitude and share.

    ``emulated``, ``dem``: power summaries (`power_summary` rows, or ``power_emulator``'s CSV: per
    ``candidate`` and ``value`` the ``datasets`` and each share of `COMPARED_SHARES`). Matched on
    (candidate, value); a DEM row without an emulated one is refused. Per share: both counts, rates
    and Clopper-Pearson 95 % intervals, the two-sided Fisher exact test of equal rates, and the
    verdict ``differ`` (p < ``alpha``) or ``consistent``. A consistent pair is not shown equal: with
    5-10 DEM datasets the DEM interval is wide, and ``resolution`` (its half-width) says how large a
    difference could hide in it (a DataFrame, one row per share).
    """
    import pandas as pd
    from scipy import stats as sps

    def key(frame):
        return {(str(r["candidate"]), None if r["candidate"] == "none" else round(float(r["value"]), 9)): r
                for _, r in frame.iterrows()}

    emu = key(emulated)
    rows = []
    for k, d in key(dem).items():
        if k not in emu:
            raise ValueError(f"the DEM table's {k[0]} at {k[1]} has no emulated row (emulate that magnitude)")
        e = emu[k]
        for share in COMPARED_SHARES:
            if share not in d or pd.isna(d[share]) or share not in e or pd.isna(e[share]):
                continue
            nd, ne = int(d["datasets"]), int(e["datasets"])
            kd, ke = int(round(float(d[share]) * nd)), int(round(float(e[share]) * ne))
            p = float(sps.fisher_exact([[kd, nd - kd], [ke, ne - ke]])[1])
            lo, hi = stats_module.clopper_pearson(kd, nd)
            elo, ehi = stats_module.clopper_pearson(ke, ne)
            rows.append({"candidate": k[0], "value": k[1], "share": share,
                         "dem": kd / nd, "dem_low": lo, "dem_high": hi, "dem_datasets": nd,
                         "emulated": ke / ne, "emulated_low": elo, "emulated_high": ehi, "emulated_datasets": ne,
                         "fisher_p": p, "verdict": "differ" if p < alpha else "consistent",
                         "resolution": (hi - lo) / 2})
    return pd.DataFrame(rows)


def plot_power(summary, path: Path, baselines: dict[str, float] | None = None) -> None:
    """The power table as curves: per planted candidate, against the planted magnitude, the share
    naming the right cause, the share with the truth in the interval, and the share meeting all
    three test conditions, each with its Clopper-Pearson 95 % band where the table has it; the null's false-alarm share in the title; ``baselines`` (candidate ->
    value) drawn as a vertical line, the magnitude at which nothing is planted."""
    plt = pyplot()

    planted = summary[summary["candidate"] != "none"]
    names = list(dict.fromkeys(planted["candidate"]))
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=(4.2 * max(1, len(names)), 3.4), squeeze=False)
    for ax, name in zip(axes[0], names):
        g = planted[planted["candidate"] == name].sort_values("value")
        for column, label, style in (("right_cause", "right cause named", "o-"),
                                     ("interval_coverage", "truth in the 95 % interval", "s--"),
                                     ("all_three", f"named, in interval, gain >= {TEST_GAIN:g}", "^-"),
                                     ("wrong_cause", "wrong cause named", "x:"),
                                     ("baseline_rejected", "baseline rejected", "d:")):
            if column not in g:   # the baseline's rejection: in the emulator's table only
                continue
            line, = ax.plot(g["value"], g[column], style, label=label, ms=5)
            if f"{column}_low" in g and column != "wrong_cause":   # the Clopper-Pearson 95 % band
                ax.fill_between(g["value"], g[f"{column}_low"], g[f"{column}_high"], color=line.get_color(),
                                alpha=0.12, lw=0)
        ax.axhline(0.9, color="0.6", lw=0.8, ls="--")
        ax.axhline(0.8, color="0.8", lw=0.8, ls=":")
        if baselines and name in baselines:
            ax.axvline(baselines[name], color="k", lw=0.8, ls="-.", label="baseline (nothing planted)")
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel(f"planted {name}")
        ax.set_ylabel(f"share of datasets ({int(g['datasets'].min())} per magnitude)")
        ax.set_title(name, fontsize=9)
    axes[0][0].legend(fontsize=7, loc="center right")
    null = summary[summary["candidate"] == "none"]
    if len(null):
        hi = f", at most {null['false_alarm_high'].iloc[0]:.1%} (95 %)" if "false_alarm_high" in null else ""
        title = (f"null: a cause named in {null['false_alarm'].iloc[0]:.1%} of {int(null['datasets'].iloc[0])} "
                 f"datasets (false alarms{hi})")
        fig.suptitle(textwrap.fill(title, 60 * len(names)), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_design_comparison(runs_by_design: dict, path: Path) -> None:
    """Each planted dataset's 95 % interval of its planted candidate under each design, side by side,
    against the planted value (one panel per candidate; datasets sorted by the planted value); a
    filled marker where the design named the planted cause."""
    plt = pyplot()

    labels = list(runs_by_design)
    first = runs_by_design[labels[0]]
    names = [c for c in dict.fromkeys(first["candidate"]) if c != "none"]
    fig, axes = plt.subplots(len(names), 1, figsize=(10, 2.6 * len(names)), squeeze=False)
    width = 0.8 / len(labels)
    for ax, name in zip(axes[:, 0], names):
        order = first[first["candidate"] == name].sort_values(["value", "set", "dataset"])[["set", "dataset", "value"]]
        for j, label in enumerate(labels):
            runs = runs_by_design[label].set_index(["set", "dataset"])
            rows = runs.loc[list(zip(order["set"], order["dataset"]))]
            x = np.arange(len(order)) + (j - (len(labels) - 1) / 2) * width
            color = f"C{j}"
            ax.vlines(x, rows["ci_low"], rows["ci_high"], color=color, lw=2, label=f"{label}")
            named = rows["right"].astype(bool).to_numpy()
            ax.plot(x[named], rows["fitted"].to_numpy()[named], "o", color=color, ms=4)
            ax.plot(x[~named], rows["fitted"].to_numpy()[~named], "o", mfc="white", color=color, ms=4)
        ax.plot(np.arange(len(order)), order["value"], "k_", ms=12, mew=2, label="planted value")
        ax.set_xticks([])
        ax.set_ylabel(name)
        ax.set_xlabel("planted datasets (sorted by planted value); filled: the planted cause named")
    axes[0, 0].legend(fontsize=7, ncol=len(labels) + 1, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
