"""Finite heap size, the DEM side: the baseline's heaps of a dataset at several particle counts.

    python -m post.size_series run --scale S --measured FILE --restitution CSV... --runs DIR --out CSV
                                   [--particles 6000 12000 24000] [--seeds 3] [--workers 2]

Every heap setting of the measured-data file (one composition a setting, `post.diagnosis_study`) is
simulated with the baseline model at each count of the scale's ``diagnosis.size_series`` (or
``--particles``) and the diagnosis's seeds (`post.diagnosis_study.series_seeds`: the baseline's at its
own size, ``diagnosis.size_series_seeds`` above it; ``--seeds N``: 0 .. N-1 at every count), through the diagnosis's run cache (``--runs``:
a run done for the diagnosis or its size check is the same run here, and the reverse). A heap
larger than the funnel holds gets the extended funnel (`post.diagnosis_runs.funnel_for`).

The table (one row a heap: setting, particles, seed, every observable in base units, its cost) is
rewritten after every finished heap, so a long series shows its progress and a killed one keeps
what finished. The statistics of the series are `post.finite_size`.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from post import bank, cli, config, diagnosis_runs as dr, diagnosis_study as ds, finite_size, measured
from post.io import write_csv
from post.plotting import pyplot

__all__ = ["series_jobs", "run_series", "fit_table", "SeriesEmulator", "emulator_from_table", "size_power", "main"]


def series_jobs(tables: dict, restitution_e: dict, settings: list, particles: list[int], seeds: dict[int, list[int]],
                runs: Path) -> list[tuple[dict, dr.Job]]:
    """(row stub, job) per heap: setting by setting in order (the pure sand heap first), each at every
    count and its seeds (``seeds``: count -> seeds), the largest counts first (the longest runs start
    first, so two workers finish together)."""
    out = []
    for s in settings:
        for n in sorted(particles, reverse=True):
            at = dr._at_particles(tables, n)
            for k in seeds[n]:
                out.append(({"setting": s.label, "rubber_fraction": s.rubber_fraction, "particles": n, "seed": k},
                            dr.prepare(at, restitution_e, s, k, runs)))
    return out


def _cost(job: dr.Job) -> dict:
    """The heap's cost: from its run directory, else from its bank entry (a banked heap ran elsewhere)."""
    if (Path(job.workdir) / "heap.json").exists():
        return dr._heap_cost(Path(job.workdir))
    root = bank.enabled(None)
    path = bank.entry_path(root, job.kind, bank.bank_key(job)) if root else None
    return json.loads(path.read_text()).get("cost", {}) if path and path.exists() else {}


def run_series(root: Path, scale: str, measured_path: Path, restitution_csvs: list[str], runs: Path, out: Path,
               particles: list[int] | None = None, n_seeds: int | None = None, workers: int = 1,
               only: list[int] | None = None) -> pd.DataFrame:
    """Run (or take from the cache) every heap of the series; write and return the table.
    ``only``: run the heaps of these counts alone; the others enter the table where cached."""
    data = measured.load_measured(measured_path, root)
    tables, _, e = ds._setup(root, scale, restitution_csvs)
    dscale = tables["scale"]["diagnosis"]
    particles = list(particles or dscale.get("size_series") or [])
    if len(particles) < 3:
        raise config.TableError(f"{root}/decks/scales/{scale}.yaml: field 'diagnosis.size_series': at least three "
                                f"particle counts are needed to extrapolate in heap size (got {particles})")
    # --seeds: that many at every count; else the diagnosis's (`series_seeds`: fewer above its own size)
    seeds = {n: list(range(n_seeds)) if n_seeds is not None else ds.series_seeds(dscale, n) for n in particles}
    settings = sorted({s for s in ds.measured_arrays(data).settings if s.kind == "heap"})
    if not settings:
        raise config.TableError(f"{measured_path}: no repose or segregation measurement: no heap to size")
    jobs = series_jobs(tables, e, settings, particles, seeds, runs)
    rows: list[dict] = []

    def record(stub: dict, job: dr.Job, obs: dict) -> None:
        rows.append({**stub, "key": job.key, **obs, **_cost(job)})
        table = pd.DataFrame(rows).sort_values(["rubber_fraction", "particles", "seed"])
        write_csv(table, out)
        print(f"[size series] {len(rows)}/{len(jobs)}: {stub['setting']}, {stub['particles']} particles, seed "
              f"{stub['seed']}", file=sys.stderr, flush=True)

    todo = []
    for stub, job in jobs:
        if dr.is_cached(job):
            record(stub, job, dr.execute(job)[0])
        elif only is None or stub["particles"] in only:
            todo.append((stub, job))
    alone_keys = {j.key for j in dr.split_by_ranks([job for _, job in todo], workers)[0]}
    for stub, job in [t for t in todo if t[1].key in alone_keys]:   # several ranks each: one at a time
        record(stub, job, dr.execute(job)[0])
    todo = [t for t in todo if t[1].key not in alone_keys]
    if workers > 1 and len(todo) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
            futures = {pool.submit(dr.execute, job): (stub, job) for stub, job in todo}
            for f in as_completed(futures):
                stub, job = futures[f]
                record(stub, job, f.result()[0])
    else:
        for stub, job in todo:
            record(stub, job, dr.execute(job)[0])
    return pd.DataFrame(rows).sort_values(["rubber_fraction", "particles", "seed"])


#: The observables a series is fitted for (a heap's; the segregation ones where the heap is a mixture).
FITTED = ("angle_lab", "angle_slicing", "angle_conefit", "heap_height", "base_radius", "sand_fraction_inner",
          "sand_fraction_outer", "Cs")


def fit_table(table: pd.DataFrame, target=None) -> pd.DataFrame:
    """Per setting and observable of a series table (`run_series`), the extrapolation
    (`post.finite_size.extrapolate`): the value at ``target`` particles (None: the large-heap limit)
    and the shifts from each simulated size to it, with standard errors and the lack-of-fit p."""
    rows = []
    for setting, group in table.groupby("setting", sort=False):
        for name in FITTED:
            if name not in group or group[name].isna().all():
                continue
            fit = finite_size.extrapolate(group["particles"].to_numpy(), group[name].to_numpy())
            value, se = fit.value(target)
            row = {"setting": setting, "observable": name, "heaps": int(len(group)),
                   "sizes": " ".join(str(int(n)) for n in fit.sizes),
                   "means": " ".join(f"{m:.6g}" for m in fit.means), "target_particles": target or "limit",
                   "at_target": value, "at_target_se": se, "slope_per_inverse_cube_root": fit.slope,
                   "residual_sd": fit.residual_sd, "dof": fit.dof, "lack_of_fit_p": fit.lack_of_fit_p}
            for n in fit.sizes:
                shift, shift_se = fit.shift(int(n), target)
                row[f"shift_from_{int(n)}"], row[f"shift_from_{int(n)}_se"] = shift, shift_se
            rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class SeriesEmulator:
    """A size series as an emulator of the baseline's heaps: per observable the fitted line
    m(N) = intercept + slope N^(-1/3) (`post.finite_size.extrapolate`), and the (K, K) covariance
    ``seed_cov`` of the heaps' residuals about their lines (pooled over every heap: a heap's
    observables scatter together), K = len(``observables``)."""

    observables: tuple
    intercept: np.ndarray
    slope: np.ndarray
    seed_cov: np.ndarray

    def mean(self, particles: int) -> np.ndarray:
        """(K,) expected observables of a heap of ``particles``."""
        return self.intercept + self.slope * float(finite_size.size_variable([particles])[0])

    def heaps(self, rng, particles: list[int]) -> np.ndarray:
        """(len(particles), K) one seed draw per heap."""
        noise = rng.multivariate_normal(np.zeros(len(self.observables)), self.seed_cov, size=len(particles))
        return np.array([self.mean(n) for n in particles]) + noise


def emulator_from_table(table: pd.DataFrame, observables: list[str], setting: str | None = None) -> SeriesEmulator:
    """`SeriesEmulator` of one setting's rows of a series table (`run_series`; default: its first setting)."""
    setting = setting or table["setting"].iloc[0]
    g = table[table["setting"] == setting]
    missing = [o for o in observables if o not in g or g[o].isna().any()]
    if missing:
        raise ValueError(f"setting {setting!r}: no value of {', '.join(missing)} for every heap")
    fits = [finite_size.extrapolate(g["particles"].to_numpy(), g[o].to_numpy()) for o in observables]
    t = finite_size.size_variable(g["particles"].to_numpy())
    resid = np.column_stack([g[o].to_numpy() - (f.intercept + f.slope * t) for o, f in zip(observables, fits)])
    return SeriesEmulator(tuple(observables), np.array([f.intercept for f in fits]), np.array([f.slope for f in fits]),
                          resid.T @ resid / (len(g) - 2))


def size_power(emulator: SeriesEmulator, layout: list[int], diagnosis_particles: int, truth_particles: int,
               stated: bool, noise: np.ndarray, replicates: int, thresholds, datasets: int, rng) -> dict:
    """How often a diagnosis names finite heap size (`post.finite_size.size_correction`) in datasets
    drawn as `post.diagnosis_study.synthesize` draws them from the baseline's heaps of
    ``truth_particles``: the mean of ``replicates`` seed draws plus the instrument's ``noise`` (K,),
    with the uncertainty of a measured mean. Each dataset's own series is drawn at ``layout`` (one
    count per heap; the heaps at ``diagnosis_particles`` are its baseline). ``stated``: the dataset
    states its heaps' size (else the large-heap limit is the target). Returns the counts and rates
    of a discrepant baseline, of finite heap size named, and of size not separated, with
    Clopper-Pearson 95 % intervals."""
    from post import diagnosis
    from post.stats import clopper_pearson

    at_diag = [i for i, n in enumerate(layout) if n == diagnosis_particles]
    counts = {"discrepant": 0, "named": 0, "not_separated": 0}
    for _ in range(datasets):
        heaps = emulator.heaps(rng, layout)
        truth = emulator.heaps(rng, [truth_particles] * replicates)
        y = truth.mean(axis=0) + rng.normal(0.0, noise)
        u = np.sqrt(noise**2 + truth.var(axis=0, ddof=1) / replicates)
        base_values = [heaps[at_diag, k] for k in range(len(emulator.observables))]
        base = diagnosis.residuals(y, u, base_values, flag_z=thresholds.flag_z)
        c = finite_size.size_correction(
            y, u, base.sim_mean, [(layout, heaps[:, k]) for k in range(len(emulator.observables))],
            diagnosis_particles, truth_particles if stated else None, base.p_value,
            lambda yc, uc: diagnosis.residuals(yc, uc, base_values, flag_z=thresholds.flag_z).p_value,
            thresholds.discrepancy_p, thresholds.max_extrapolation_spans)
        counts["discrepant"] += base.p_value < thresholds.discrepancy_p
        counts["named"] += c.verdict.artefact
        counts["not_separated"] += c.verdict.unseparated
    row = {"truth_particles": truth_particles, "stated": stated, "datasets": datasets}
    for k, v in counts.items():
        lo, hi = clopper_pearson(v, datasets)
        row.update({k: v / datasets, f"{k}_lo": lo, f"{k}_hi": hi})
    return row


def plot_series(table: pd.DataFrame, fits: pd.DataFrame, path: Path, observables=("angle_lab", "angle_slicing")) -> None:
    """Each heap's value against N^(-1/3) (dots), the fitted line down to the limit (0) and the
    extrapolated value with its 95 % band; one panel per setting and observable."""
    plt = pyplot()
    import numpy as np
    from scipy import stats

    panels = [(s, o) for s in table["setting"].unique() for o in observables if o in table and table[o].notna().any()]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), squeeze=False)
    for ax, (setting, name) in zip(axes.flat, panels):
        g = table[table["setting"] == setting]
        t = finite_size.size_variable(g["particles"].to_numpy())
        ax.plot(t, g[name], "o", ms=4, label="heaps")
        f = fits[(fits["setting"] == setting) & (fits["observable"] == name)].iloc[0]
        fit = finite_size.extrapolate(g["particles"].to_numpy(), g[name].to_numpy())
        grid = np.linspace(0.0, t.max() * 1.05, 50)
        ax.plot(grid, fit.intercept + fit.slope * grid, "-", lw=1, label="m_inf + b N^-1/3")
        q = stats.t.ppf(0.975, fit.dof)
        x0 = float(finite_size.size_variable([None if f["target_particles"] == "limit" else f["target_particles"]])[0])
        ax.errorbar([x0], [f["at_target"]], yerr=[q * f["at_target_se"]], fmt="s", color="C3", capsize=3,
                    label=f"at {f['target_particles']}: {f['at_target']:.3g} +- {q * f['at_target_se']:.2g} (95 %)")
        for n_size in np.unique(g["particles"]):
            ax.annotate(f"{int(n_size)}", (float(n_size) ** (-1.0 / 3.0), float(g[g["particles"] == n_size][name].min())),
                        textcoords="offset points", xytext=(0, -12), ha="center", fontsize=7)
        ax.set_xlabel("N^(-1/3) (particles written below each size)", fontsize=8)
        ax.set_ylabel(name, fontsize=8)
        ax.set_title(setting, fontsize=9)
        ax.legend(fontsize=7)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m post.size_series", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the series' heaps and write their table")
    r.add_argument("--root", type=Path, default=Path("."))
    r.add_argument("--scale", default="default")
    r.add_argument("--measured", type=Path, required=True)
    r.add_argument("--restitution", nargs="+", required=True)
    r.add_argument("--runs", type=Path, required=True)
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--particles", type=int, nargs="+")
    r.add_argument("--seeds", type=int)
    r.add_argument("--workers", type=int, default=1)
    r.add_argument("--only", type=int, nargs="+", help="run only these counts now (the others are taken if cached)")
    f = sub.add_parser("fit", help="extrapolate a series table (one row a heap) and draw it")
    f.add_argument("--table", type=Path, required=True)
    f.add_argument("--out", type=Path, required=True, help="CSV of the extrapolations")
    f.add_argument("--figure", type=Path)
    f.add_argument("--target", type=int, help="particles of the measured heaps (default: the large-heap limit)")
    pw = sub.add_parser("power", help="how often a diagnosis names finite heap size, from a series table as emulator")
    pw.add_argument("--root", type=Path, default=Path("."))
    pw.add_argument("--scale", default="default", help="its diagnosis block gives the layout of a dataset's series")
    pw.add_argument("--table", type=Path, required=True)
    pw.add_argument("--observables", nargs="+", default=["angle_lab", "angle_slicing"])
    pw.add_argument("--truth-particles", type=int, nargs="+", required=True)
    pw.add_argument("--datasets", type=int, default=2000)
    pw.add_argument("--seed", type=int, default=0)
    pw.add_argument("--out", type=Path, required=True, help="CSV of the rates")
    args = ap.parse_args(argv)
    if args.command == "power":
        from post import diagnosis
        try:
            tables = config.load_tables(args.root, args.scale)
            dscale = tables["scale"]["diagnosis"]
            thresholds = diagnosis.load_thresholds(args.root / "decks" / "diagnosis.yaml")
            emulator = emulator_from_table(pd.read_csv(args.table), args.observables)
        except (config.TableError, ValueError) as err:
            return cli.fail(f"{args.table}: {err}")
        from post.tables import load_table
        noise = np.array([float(load_table(args.root / "decks" / "diagnosis.yaml", "diagnosis")["measurement_noise"][o])
                          for o in args.observables])
        sizes = sorted(set(dscale["size_series"]) | {dscale["particles"]})
        layout = [n for n in sizes for _ in ds.series_seeds(dscale, n)]
        rng = np.random.default_rng(args.seed)
        rows = [size_power(emulator, layout, dscale["particles"], n, stated, noise, dscale["replicates"], thresholds,
                           args.datasets, rng)
                for n in args.truth_particles for stated in (True, False)]
        out = pd.DataFrame(rows)
        write_csv(out, args.out)
        print(f"layout of a dataset's series: {layout}; seed sd {np.sqrt(np.diag(emulator.seed_cov)).round(3).tolist()}")
        print(out.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        return 0
    if args.command == "fit":
        table = pd.read_csv(args.table)
        try:
            fits = fit_table(table, args.target)
        except ValueError as err:
            return cli.fail(f"{args.table}: {err}")
        write_csv(fits, args.out)
        if args.figure:
            plot_series(table, fits, args.figure)
        with pd.option_context("display.width", 200, "display.max_columns", 12):
            print(fits[["setting", "observable", "heaps", "sizes", "means", "at_target", "at_target_se",
                        "lack_of_fit_p"]].to_string(index=False))
        return 0
    try:
        run_series(args.root.resolve(), args.scale, args.measured, args.restitution, args.runs, args.out,
                   args.particles, args.seeds, args.workers, args.only)
    except (config.TableError, measured.MeasuredDataError) as err:
        return cli.fail(str(err))
    return 0


if __name__ == "__main__":
    sys.exit(main())
