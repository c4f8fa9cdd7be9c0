"""Power of the diagnosis over the emulator: many synthetic datasets, no DEM run.

    python -m post.power_emulator --diagnosis results/.../diagnosis.json --planted CAND=V1,V2 [--null]
                                  [--datasets 1000] [--replicates 3] [--seed 0] --out DIR

A diagnosis's designs (each candidate's surrogates, fitted to its banked or cached runs, and the
seed correlation of a heap's observables) are an emulator of the simulation: a candidate's
surrogate at a planted value is the expected measurement, and its pooled seed covariance is how
the runs scatter. Each synthetic dataset is drawn as `post.diagnosis_study.synthesize` makes one
from DEM runs: the mean of ``replicates`` correlated seed draws plus the instrument's noise
(decks/diagnosis.yaml ``measurement_noise``), recorded with the uncertainty of a measured mean,
sqrt(noise**2 + s**2 / n). The dataset is then diagnosed against the same designs with the same
rule (`post.diagnosis.assess_candidate`, `name_cause`), as the DEM power table diagnoses its
datasets against the cached designs. Per planted magnitude (and the null): right cause, wrong
cause, false alarm, interval coverage, the baseline's rejection (its chi-square gate), and ``all_three`` (what a planted-effect test asks: the right
cause, the truth inside its interval, held-out gain at least `TEST_GAIN`), each with its
Clopper-Pearson 95 % interval
(`post.stats.clopper_pearson`).

What the emulator leaves out, and the DEM power table includes: the surrogate's own error as a
model of the DEM response at the planted value (the emulator's truth is the surrogate), and heap
outcomes the surrogate cannot produce (a heap without a slope). Where the two tables disagree
beyond their intervals, that is the reason to look for.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from post import cli
from post import diagnosis as dg
from post.diagnosis_power import TEST_GAIN, plot_power
from post.stats import clopper_pearson
from post.tables import load_table

__all__ = ["Emulated", "samples_with_moments", "emulator_from_diagnosis", "draw_dataset", "seed_sd_from_datasets",
           "SeedNoiseModel", "fit_seed_noise", "point_seed_sd", "surrogate_against_truths", "plot_surrogate_check",
           "power", "main"]


@dataclass(frozen=True)
class Emulated:
    """One candidate's design as an emulator: its surrogates (one per measurement), its design, and
    the correlation (N, N) of its runs' seed noise."""

    name: str
    surrogates: list
    design: dg.Design
    correlation: np.ndarray
    #: per measurement, per design point: the runs' sd (None below two runs) and count, for a noise
    #: model that follows the design point (`SeedNoiseModel`); empty: only the pooled noise is known
    point_sds: tuple = ()
    point_counts: tuple = ()


def samples_with_moments(mean: float, sd: float | None, n: int) -> np.ndarray:
    """``n`` values with exactly this mean and (ddof 1) sd: a least-squares fit and its pooled
    variance depend on a point's values only through their count, mean and spread, so a design
    stored as means and sds (diagnosis.json) rebuilds the very same surrogate."""
    if n == 1 or not sd:
        return np.full(n, float(mean))
    z = np.arange(n) - (n - 1) / 2.0
    z = z / z.std(ddof=1)
    return float(mean) + float(sd) * z


def emulator_from_diagnosis(d: dict, counts: dict[str, list[list[int]]] | None = None) -> dict[str, Emulated]:
    """Each candidate of a diagnosis.json as an `Emulated`: surrogates refitted to its design
    means and sds (`samples_with_moments`; ``counts`` per candidate, per measurement, per point:
    the runs' counts, by default the diagnosis's baseline seeds at the baseline and its
    design_heap_seeds for a heap elsewhere), a measurement the candidate leaves ``unchanged`` the
    baseline point's constant (`post.diagnosis.constant_surrogate`, as the diagnosis fits it), and
    its stored seed correlation. Refuses a diagnosis without ``unchanged`` (older than that rule)."""
    seeds = len(d["seeds"])
    heap_seeds = d["design_heap_seeds"]
    out = {}
    rows = d["baseline"]["measurements"]
    for name, ev in d["evidence"].items():
        points = np.array(ev["design_points"])
        design = dg.Design(points=points, low=float(points.min()), high=float(points.max()),
                           baseline=float(ev["baseline_value"]), log=bool(ev["design_log"]))
        if "unchanged" not in ev:
            raise ValueError(f"candidate {name}: no 'unchanged' measurements recorded (a diagnosis older than "
                             "the constant surrogates): diagnose again")
        unchanged = set(ev["unchanged"])
        j0 = design.baseline_index
        sur, point_sds, point_counts = [], [], []
        for i, (means, sds) in enumerate(zip(ev["design_means"], ev["design_sds"])):
            heap = rows[i]["study"] != "restitution"
            n = (counts[name][i] if counts else
                 [seeds if abs(x - design.baseline) < 1e-12 or not heap else heap_seeds for x in points])
            if i in unchanged:
                sur.append(dg.constant_surrogate(points, samples_with_moments(means[j0], sds[j0], n[j0]),
                                                 log_x=design.log))
                # one deck at every point: its noise is the baseline's, wherever the candidate is
                point_sds.append((sds[j0],))
                point_counts.append((n[j0],))
            else:
                sur.append(dg.fit_surrogate(points, [samples_with_moments(m, s, k) for m, s, k in zip(means, sds, n)],
                                            log_x=design.log))
                point_sds.append(tuple(sds))
                point_counts.append(tuple(n))
        out[name] = Emulated(name, sur, design, np.array(ev["correlation_matrix"]), tuple(point_sds),
                             tuple(point_counts))
    return out


def draw_dataset(rng, expected: np.ndarray, seed_cov: np.ndarray, noise: np.ndarray, replicates: int):
    """A synthetic dataset: (values, recorded uncertainties), as `synthesize` draws one from runs."""
    runs = rng.multivariate_normal(expected, seed_cov, size=replicates)
    s2 = runs.var(axis=0, ddof=1) if replicates > 1 else np.zeros(len(expected))
    return runs.mean(axis=0) + rng.normal(0.0, noise), np.sqrt(noise**2 + s2 / replicates)


@dataclass(frozen=True)
class SeedNoiseModel:
    """A seed sd that follows the design point: ``log sd(x) = a + b t``, t the design's coordinate
    scaled to [-1, 1] (log x for a log design), fitted to the design points' sample variances by
    their likelihood (each ``s**2`` with ``n - 1`` degrees of freedom is ``sd(x)**2 chi2 / dof``:
    a gamma regression with a log link), so points of one run carry nothing and the baseline's three
    heaps count twice as much as a spaced point's two. ``slope_p``: the likelihood-ratio test of
    b = 0 (one sd everywhere); ``dof`` the variances' total degrees of freedom. A single point of
    two or more runs (a measurement the candidate leaves unchanged) gives b = 0."""

    a: float
    b: float
    center: float
    scale: float
    log_x: bool
    dof: int
    slope_p: float

    def sd(self, x) -> np.ndarray:
        u = np.log(np.asarray(x, dtype=float)) if self.log_x else np.asarray(x, dtype=float)
        return np.exp(self.a + self.b * (u - self.center) / self.scale)


def fit_seed_noise(points: Sequence[float], sds: Sequence[float | None], counts: Sequence[int],
                   log_x: bool = False) -> SeedNoiseModel:
    """`SeedNoiseModel` of one measurement from its design: ``points`` (J,), the runs' ``sds`` (J,;
    None below two runs) and ``counts`` (J,). Refused: no point with two runs and a nonzero sd."""
    from scipy import optimize, stats as sps

    x = np.asarray(points, dtype=float)
    u = np.log(x) if log_x else x
    center, scale = (u.max() + u.min()) / 2, max((u.max() - u.min()) / 2, 1e-300)
    keep = [j for j, (sd, n) in enumerate(zip(sds, counts)) if sd is not None and n >= 2 and sd > 0]
    if not keep:
        raise ValueError("a seed noise model needs a design point of two or more runs with a spread")
    t = (u[keep] - center) / scale
    nu = np.array([counts[j] - 1 for j in keep], dtype=float)
    s2 = np.array([float(sds[j]) ** 2 for j in keep])
    a0 = float(np.log(np.sum(nu * s2) / nu.sum()) / 2)   # the pooled sd: the b = 0 optimum

    def nll(theta):
        log_var = 2 * (theta[0] + theta[1] * t)
        return float(np.sum(nu / 2 * (log_var + s2 * np.exp(-log_var))))

    if len(set(np.round(t, 12))) < 2:
        return SeedNoiseModel(a0, 0.0, float(center), float(scale), log_x, int(nu.sum()), float("nan"))
    fit = optimize.minimize(nll, x0=[a0, 0.0], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12})
    lr = max(0.0, 2 * (nll([a0, 0.0]) - fit.fun))
    return SeedNoiseModel(float(fit.x[0]), float(fit.x[1]), float(center), float(scale), log_x, int(nu.sum()),
                          float(sps.chi2.sf(lr, 1)))


def point_seed_sd(e: Emulated, value: float) -> np.ndarray:
    """The seed sd per measurement of ``e`` at ``value`` from `fit_seed_noise` over its design
    points (a measurement the candidate leaves unchanged: its baseline's sd). Refuses an
    `Emulated` without its design's per-point sds."""
    if not e.point_sds:
        raise ValueError(f"{e.name}: no per-point sds (an emulator built without its design's points)")
    out = []
    for sds, counts in zip(e.point_sds, e.point_counts):
        pts = e.design.points if len(sds) == len(e.design.points) else [e.design.baseline]
        out.append(float(fit_seed_noise(pts, sds, counts, e.design.log).sd([value])[0]))
    return np.array(out)


def _seed_cov(e: Emulated, sd: np.ndarray | None = None) -> np.ndarray:
    sd = np.array([s.pooled_sd for s in e.surrogates]) if sd is None else np.asarray(sd, dtype=float)
    return e.correlation * np.outer(sd, sd)


def seed_sd_from_datasets(measured: Sequence[dict], rows: Sequence[dict], noise: Sequence[float],
                          replicates: int) -> tuple[np.ndarray, int]:
    """The seed sd (one per measurement of ``rows``) that synthetic datasets of one truth show,
    pooled over them: each records ``uncertainty = sqrt(noise**2 + s**2 / replicates)``
    (`draw_dataset`, `synthesize`), so ``s**2 = replicates * (uncertainty**2 - noise**2)``, and the
    pooled variance is their mean (equal replicates). Returns (sds, degrees of freedom).

    Refused: fewer than two datasets, or a dataset missing one of ``rows``' measurements."""
    if len(measured) < 2:
        raise ValueError(f"seed sd from datasets: {len(measured)} given, at least 2 needed")
    keys = [(r["observable"], json.dumps(r["conditions"], sort_keys=True)) for r in rows]
    var = np.zeros(len(keys))
    for data in measured:
        got = {(m["observable"], json.dumps(m["conditions"], sort_keys=True)): float(m["uncertainty"])
               for m in data["measurements"]}
        missing = [k for k in keys if k not in got]
        if missing:
            raise ValueError(f"seed sd from datasets: {data.get('dataset')} has no {missing[0][0]} at {missing[0][1]}")
        u = np.array([got[k] for k in keys])
        var += replicates * np.clip(u**2 - np.asarray(noise, dtype=float) ** 2, 0.0, None)
    return np.sqrt(var / len(measured)), len(measured) * (replicates - 1)


def surrogate_against_truths(emulated: Emulated, value: float, means: Sequence[float], seed_sds: Sequence[float],
                             runs: Sequence[int]) -> list[dict]:
    """The emulator's truth (the surrogate at ``value``) against the DEM's: per measurement of
    ``emulated`` the truths' run mean (``means``, seed sd ``seed_sds`` over ``runs`` heaps each:
    `post.diagnosis_study.truth_runs`) minus the surrogate's prediction, and the difference in
    standard errors of both, ``z = (mean - predicted) / sqrt(se_predicted**2 + seed_sd**2 / runs)``,
    with its two-sided normal p. A planted value's power over the emulator assumes ``z`` near 0;
    a large ``|z|`` says the surrogate misses the simulation there (its shape, or the level of the
    design's few shared seeds), and the emulated rates do not describe DEM datasets at that value.
    Returns one dict per measurement (``predicted``, ``predicted_se``, ``truth_mean``,
    ``truth_se``, ``difference``, ``z``, ``p``). Refuses lengths that do not match the surrogates
    and a truth without a seed spread."""
    from scipy import stats as sps

    k = len(emulated.surrogates)
    if not (len(means) == len(seed_sds) == len(runs) == k):
        raise ValueError(f"{emulated.name}: {k} measurements but {len(means)} means, {len(seed_sds)} sds, "
                         f"{len(runs)} run counts")
    out = []
    for s, m, sd, n in zip(emulated.surrogates, means, seed_sds, runs):
        if sd is None or not np.isfinite(sd) or n < 2:
            raise ValueError(f"{emulated.name}: a truth mean needs at least two runs and their seed sd")
        pred, se = s.predict([value])
        truth_se = float(sd) / np.sqrt(n)
        diff = float(m) - float(pred[0])
        z = diff / float(np.hypot(se[0], truth_se))
        out.append({"predicted": float(pred[0]), "predicted_se": float(se[0]), "truth_mean": float(m),
                    "truth_se": truth_se, "difference": diff, "z": z, "p": float(2 * sps.norm.sf(abs(z)))})
    return out


def plot_surrogate_check(emulated: Emulated, value: float, check: Sequence[dict], labels: Sequence[str],
                         path: Path, extra: dict[int, tuple[list[float], str]] | None = None) -> None:
    """The emulator's truth against the DEM's, one panel per measurement: the design's point means
    (+- their runs' sd), the surrogate with its 95 % band over the design's range, and at the
    planted ``value`` the DEM truths' mean +- 1.96 standard errors (``check``:
    `surrogate_against_truths`' rows) with its z in the title. ``extra``: per measurement index,
    further runs at ``value`` and their label, drawn as points."""
    from post.plotting import pyplot

    plt = pyplot()
    k = len(emulated.surrogates)
    cols = min(4, k)
    rows = -(-k // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.0 * cols, 2.5 * rows), squeeze=False)
    grid = emulated.design.grid(200)
    for i, (ax, s, c) in enumerate(zip(axes.flat, emulated.surrogates, check)):
        mean, se = s.predict(grid)
        ax.fill_between(grid, mean - 1.96 * se, mean + 1.96 * se, color="C0", alpha=0.2, lw=0)
        ax.plot(grid, mean, color="C0", lw=1.0, label="surrogate (95 % band)")
        sds = emulated.point_sds[i] if emulated.point_sds else ()
        pts = emulated.design.points if len(s.point_means) == len(emulated.design.points) else [emulated.design.baseline]
        ax.errorbar(pts, s.point_means, yerr=[x or 0.0 for x in sds] if len(sds) == len(pts) else None,
                    fmt="k.", ms=3, lw=0.8, capsize=2, label="design runs (mean +- sd)")
        ax.errorbar([value], [c["truth_mean"]], yerr=[1.96 * c["truth_se"]], fmt="rs", ms=4, lw=1.0, capsize=3,
                    label="DEM truths (mean, 95 %)")
        if extra and i in extra:
            ys, what = extra[i]
            ax.plot([value] * len(ys), ys, "v", color="C2", ms=4, label=what)
        ax.set_title(f"{labels[i]}: z {c['z']:+.1f}", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_xlabel(emulated.name, fontsize=7)
    for ax in list(axes.flat)[k:]:
        ax.axis("off")
    handles, names = axes.flat[0].get_legend_handles_labels()
    for ax in list(axes.flat)[1:k]:
        for h, n in zip(*ax.get_legend_handles_labels()):
            if n not in names:
                handles.append(h)
                names.append(n)
    (list(axes.flat)[k] if k < rows * cols else axes.flat[0]).legend(handles, names, fontsize=6, loc="center")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def power(emulators: dict[str, Emulated], baseline_samples: Sequence[np.ndarray], labels, noise, thresholds,
          planted: dict[str, Sequence[float]], null: bool, datasets: int, replicates: int, seed: int = 0,
          planted_seed_sd: np.ndarray | None = None, planted_expected: np.ndarray | None = None,
          noise_model: str = "pooled") -> list[dict]:
    """Rates of the diagnosis on emulated datasets: per (candidate, magnitude) and the null, the
    counts and shares with Clopper-Pearson 95 % intervals. ``baseline_samples``: the baseline's
    per-seed values per measurement (its residuals are computed from them, as the workflow does).
    ``planted_seed_sd``: the planted datasets' seed sd per measurement in place of the surrogates'
    pooled one (`seed_sd_from_datasets`; the correlation kept): a counterfactual for noise that
    differs at the planted value from the design's pooled noise. ``planted_expected``: the planted
    datasets' expected values per measurement in place of the surrogates' prediction (the DEM
    truths' run means, `post.diagnosis_study.truth_runs`): a counterfactual for a surrogate that
    misses the simulation at the planted value. Both apply to every planted magnitude; the means
    are of one value, so the command refuses ``--planted-mean-from`` with more than one.
    ``noise_model``: "pooled" (the surrogates' pooled sd, everywhere) or "per-point" (each
    dataset's seed sd at its own value, planted or the null's baseline, from `point_seed_sd`;
    ``planted_seed_sd`` still replaces it for planted datasets when given)."""
    if noise_model not in ("pooled", "per-point"):
        raise ValueError(f"noise model {noise_model!r}: 'pooled' or 'per-point'")
    rng = np.random.default_rng(seed)
    noise = np.asarray(noise, dtype=float)
    rows = []
    jobs = [(c, float(v)) for c, values in planted.items() for v in values] + ([(None, None)] if null else [])
    for cand, value in jobs:
        ref = emulators[cand] if cand else next(iter(emulators.values()))
        expected = (np.array([s.predict([value])[0][0] for s in ref.surrogates]) if cand else
                    np.array([s.predict([ref.design.baseline])[0][0] for s in ref.surrogates]))
        if cand and planted_expected is not None:
            expected = np.asarray(planted_expected, dtype=float)
        sd = planted_seed_sd if cand else None
        if sd is None and noise_model == "per-point":
            sd = point_seed_sd(ref, value if cand else ref.design.baseline)
        cov = _seed_cov(ref, sd)
        right = wrong = named = covered = passed = passed_moved = rejected = 0
        reasons: dict[str, int] = {}
        for _ in range(datasets):
            y, u = draw_dataset(rng, expected, cov, noise, replicates)
            base = dg.residuals(y, u, baseline_samples, flag_z=thresholds.flag_z)
            results = [dg.assess_candidate(e.name, e.surrogates, y, u, labels, e.design, thresholds,
                                           correlation=e.correlation) for e in emulators.values()]
            decision = dg.name_cause(base, results, thresholds)
            named += decision.named_cause is not None
            rejected += bool(base.p_value < thresholds.discrepancy_p)
            reasons[decision.reason] = reasons.get(decision.reason, 0) + 1
            if cand:
                right += decision.named_cause == cand
                wrong += decision.named_cause not in (None, cand)
                r = next(r for r in results if r.name == cand)
                inside = r.fit.low <= value <= r.fit.high
                covered += inside
                # what a planted-effect test asks: named, the truth inside, held-out gain >= TEST_GAIN
                passed += bool(decision.named_cause == cand and inside and r.heldout.gain >= TEST_GAIN)
                # the same with the gain over the measurements the candidate moves (reported only)
                passed_moved += bool(decision.named_cause == cand and inside and r.heldout.gain_moved >= TEST_GAIN)
        # why nothing (or something) was named: each decision's reason, most frequent first
        row = {"candidate": cand or "none", "value": value, "datasets": datasets,
               "reasons": "; ".join(f"{k}: {v}" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1]))}
        shares = ({"baseline_rejected": rejected, "right_cause": right, "wrong_cause": wrong,
                   "interval_coverage": covered, "all_three": passed, "all_three_moved": passed_moved} if cand
                  else {"baseline_rejected": rejected, "false_alarm": named})
        for k, count in shares.items():
            lo, hi = clopper_pearson(count, datasets)
            row.update({k: count / datasets, f"{k}_low": lo, f"{k}_high": hi})
        rows.append(row)
        # long runs show progress: a line per magnitude as it finishes
        print(f"[emulator] {len(rows)}/{len(jobs)}: {cand or 'none'}" + (f" = {value:g}" if cand else "")
              + (f": right cause {right}/{datasets}, all three {passed}" if cand else f": false alarms {named}/{datasets}"),
              file=sys.stderr, flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    import pandas as pd

    from post.io import write_csv

    ap = argparse.ArgumentParser(prog="python -m post.power_emulator", description=__doc__.split("\n\n")[0])
    ap.add_argument("--diagnosis", type=Path, required=True, help="a diagnosis.json whose designs are the emulator")
    ap.add_argument("--root", type=Path, default=Path("."))
    ap.add_argument("--planted", nargs="*", default=[], help="CANDIDATE=V1,V2,...")
    ap.add_argument("--null", action="store_true")
    ap.add_argument("--datasets", type=int, default=1000)
    ap.add_argument("--replicates", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seed-sd-from", type=Path, nargs="*", default=[], metavar="MEASURED",
                    help="synthetic datasets of one planted truth: their pooled seed sd replaces the "
                         "design's for the planted datasets (seed_sd_from_datasets)")
    ap.add_argument("--seed-sd-replicates", type=int, default=None, metavar="N",
                    help="the replicates of the --seed-sd-from datasets (default: --replicates), so that "
                         "their seed sd can be read at one replicate count and emulated at another")
    ap.add_argument("--planted-mean-from", type=Path, default=None, metavar="CSV",
                    help="a truth-runs CSV (python -m post.diagnosis_study truth-runs): its means are the "
                         "planted datasets' expected values instead of the surrogate's")
    ap.add_argument("--design-runs-at", type=Path, default=None, metavar="CSV",
                    help="with --planted-mean-from: a design-runs CSV (python -m post.diagnosis_study "
                         "design-runs) at the planted value, drawn in the surrogate check's figure")
    ap.add_argument("--noise-model", choices=["pooled", "per-point"], default="pooled",
                    help="the seed noise datasets are drawn with: the design's pooled sd, or one that follows "
                         "the design point (fit_seed_noise: log sd linear in the candidate's value)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    d = json.loads(args.diagnosis.read_text())
    try:
        planted = {k: [float(v) for v in vals.split(",")] for k, vals in (p.split("=", 1) for p in args.planted)}
    except ValueError:
        return cli.fail(f"--planted {args.planted}: expected CANDIDATE=V1,V2,...")
    unknown = set(planted) - set(d["evidence"])
    if unknown:
        return cli.fail(f"{args.diagnosis}: planted {sorted(unknown)} not among its candidates ({', '.join(d['evidence'])})")
    if "correlation_matrix" not in next(iter(d["evidence"].values()), {"correlation_matrix": 0}):
        return cli.fail(f"{args.diagnosis}: no correlation_matrix per candidate (a diagnosis older than the emulator)")
    table = dg.load_thresholds(args.root / "decks" / "diagnosis.yaml")
    noise_table = load_table(args.root / "decks" / "diagnosis.yaml", "diagnosis")["measurement_noise"]
    rows_m = d["baseline"]["measurements"]
    noise = [noise_table[r["observable"]] for r in rows_m]
    labels = [json.dumps(r["conditions"], sort_keys=True) for r in rows_m]
    n = len(d["seeds"])
    baseline = [samples_with_moments(r["simulated"], r["simulated_sd"], n) for r in rows_m]
    try:
        emulators = emulator_from_diagnosis(d)
    except ValueError as exc:
        return cli.fail(f"{args.diagnosis}: {exc}")
    planted_sd = None
    if args.seed_sd_from:
        import yaml
        try:
            planted_sd, dof = seed_sd_from_datasets([yaml.safe_load(f.read_text()) for f in args.seed_sd_from],
                                                    rows_m, noise, args.seed_sd_replicates or args.replicates)
        except ValueError as exc:
            return cli.fail(str(exc))
        pooled = np.array([s.pooled_sd for s in next(iter(emulators.values())).surrogates])
        for r, a, b in zip(rows_m, planted_sd, pooled):
            print(f"[emulator] seed sd of {r['observable']} {r['conditions']}: {a:.4g} from the datasets "
                  f"({dof} dof), the design's pooled {b:.4g}", file=sys.stderr)
    planted_mean = None
    if args.planted_mean_from:
        if sum(len(v) for v in planted.values()) != 1:
            return cli.fail("--planted-mean-from: plant exactly one magnitude (the truths' runs are of one value)")
        runs_table = pd.read_csv(args.planted_mean_from)
        means = {(r.observable, json.dumps(json.loads(r.conditions), sort_keys=True)): float(r.mean)
                 for r in runs_table.itertuples()}
        keys = [(r["observable"], json.dumps(r["conditions"], sort_keys=True)) for r in rows_m]
        missing = [k for k in keys if k not in means]
        if missing:
            return cli.fail(f"{args.planted_mean_from}: no mean of {missing[0][0]} at {missing[0][1]}")
        planted_mean = np.array([means[k] for k in keys])
        # how far the emulator's truth (the surrogate) lies from the DEM's, before it is replaced
        (cand, (value,)), = planted.items()
        if not {"seed_sd", "runs"} <= set(runs_table.columns):
            return cli.fail(f"{args.planted_mean_from}: no seed_sd and runs columns (a truth-runs CSV has them): "
                            "the surrogate cannot be checked against the truths")
        sds = {(r.observable, json.dumps(json.loads(r.conditions), sort_keys=True)): (float(r.seed_sd), int(r.runs))
               for r in runs_table.itertuples()}
        try:
            check = surrogate_against_truths(emulators[cand], value, planted_mean, [sds[k][0] for k in keys],
                                             [sds[k][1] for k in keys])
        except ValueError as exc:
            return cli.fail(f"{args.planted_mean_from}: {exc}")
        args.out.mkdir(parents=True, exist_ok=True)
        # and the noise: the truths' seed sd against the two noise models' at the same value
        per_point = point_seed_sd(emulators[cand], value)
        frame = pd.DataFrame([{"observable": r["observable"], "conditions": json.dumps(r["conditions"], sort_keys=True),
                               **c, "truth_seed_sd": sds[k][0], "pooled_sd": sur.pooled_sd, "per_point_sd": pp}
                              for r, c, k, sur, pp in zip(rows_m, check, keys, emulators[cand].surrogates, per_point)])
        write_csv(frame, args.out / "surrogate_check.csv")
        short = {"angle_lab": "2H/D", "sand_fraction_inner": "circle", "sand_fraction_outer": "ring"}
        extra = {}
        if args.design_runs_at:
            at = pd.read_csv(args.design_runs_at)
            at = at[(at["candidate"] == cand) & np.isclose(at["value"], value)]
            if at.empty:
                return cli.fail(f"{args.design_runs_at}: no runs of {cand} at {value:g}")
            for i, r in enumerate(rows_m):
                f = r["conditions"].get("rubber_fraction")
                got = at[np.isclose(at["rubber_fraction"], f)] if f is not None and r["observable"] in at else at.iloc[:0]
                if len(got):
                    extra[i] = (got[r["observable"]].tolist(), "design seeds at this value")
        plot_surrogate_check(emulators[cand], value, check,
                             [f"{short.get(r['observable'], r['observable'])} "
                              + ", ".join(f"{k} {v:g}" if isinstance(v, (int, float)) else f"{k} {v}"
                                          for k, v in r["conditions"].items()) for r in rows_m],
                             args.out / "surrogate_check.png", extra)
        for r, c in zip(rows_m, check):
            print(f"[emulator] {cand} = {value:g}, {r['observable']} {r['conditions']}: the DEM truths' "
                  f"{c['truth_mean']:.4g} against the surrogate's {c['predicted']:.4g} (z {c['z']:+.1f})",
                  file=sys.stderr)
        for model in ("pooled_sd", "per_point_sd"):
            err = np.sqrt(np.mean(np.log(frame[model] / frame["truth_seed_sd"]) ** 2))
            print(f"[emulator] {cand} = {value:g}: the {model.replace('_', ' ')} against the truths' seed sd, "
                  f"RMS log ratio {err:.2f}", file=sys.stderr)
        worst = min(1.0, len(check) * min(c["p"] for c in check))
        print(f"[emulator] {cand} = {value:g}: smallest p times {len(check)} measurements (Bonferroni) {worst:.2g}: "
              + ("the surrogate misses the DEM truths there, the emulated rates at this value do not describe them"
                 if worst < table.discrepancy_p else
                 f"the surrogate is not rejected by the DEM truths (at the baseline's gate, {table.discrepancy_p:g})"),
              file=sys.stderr)
    if args.noise_model == "per-point":
        for cand, values in planted.items():
            for v in values:
                for r, a, b in zip(rows_m, point_seed_sd(emulators[cand], v),
                                   [s.pooled_sd for s in emulators[cand].surrogates]):
                    print(f"[emulator] {cand} = {v:g}, seed sd of {r['observable']} {r['conditions']}: {a:.4g} "
                          f"(per point), the design's pooled {b:.4g}", file=sys.stderr)
    rows = power(emulators, baseline, labels, noise, table, planted, args.null, args.datasets, args.replicates,
                 args.seed, planted_seed_sd=planted_sd, planted_expected=planted_mean, noise_model=args.noise_model)
    args.out.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(rows)
    write_csv(table, args.out / "power_emulator.csv")
    # the same curves as the DEM power table's (`post.diagnosis_power.plot_power`), to compare them
    plot_power(table, args.out / "power_emulator.png",
               {name: float(ev["baseline_value"]) for name, ev in d["evidence"].items()})
    for r in rows:
        print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
