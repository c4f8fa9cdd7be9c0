"""Workflow steps of the restitution study (rules in ``rules/restitution.smk``).

    python -m post.restitution_study sweep     --scale S --series ID   --out CSV --workdir DIR
    python -m post.restitution_study calibrate --scale S --case ID --mapping M --out CSV --workdir DIR
    python -m post.restitution_study summarize --scale S --sweep CSV... --calibration CSV... --outdir DIR
    python -m post.restitution_study wall-reading --out CSV --workdir DIR   (Table 1's k_w read both ways)

Every output is written to a temporary name and renamed when complete, so a failed or killed
step never leaves a file that looks finished.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from post import cli, config, materials, restitution
from post.io import write_csv
from post.liggghts import LiggghtsError
from post.plotting import pyplot


def run_sweep(tables: dict, series_id: str, workdir: Path) -> pd.DataFrame:
    """Simulated alpha (Eq. 2) over the scale's damping ratios for one Figure 5 series."""
    table = tables["restitution"]
    sweep = table["sweep"]
    series = next(s for s in sweep["series"] if s["id"] == series_id)
    material = config.series_material(sweep, series)
    contact = dict(table["drop_test"]["contact"], model=series["contact_model"])
    rows = []
    for i, zeta in enumerate(config.sweep_zetas(tables)):
        e = restitution.alpha_from_zeta(zeta)  # LIGGGHTS's e(beta): the velocity ratio
        result = restitution.simulate_drop(workdir / f"zeta{i:02d}", material, material, e, table["drop_test"], contact)
        rows.append({
            "series": series_id, "contact_model": series["contact_model"], "density": series["density"],
            "youngs_modulus": material["youngs_modulus"], "poisson_ratio": series["poisson_ratio"],
            "zeta": zeta, "e": e, "alpha_sim": result.alpha, "alpha_eq1": e, "e_squared": e * e,
            "rebound_mm": result.rebound_height_m * 1e3, "timestep_s": result.timestep_s,
            "steps": result.steps, "wall_time_s": result.wall_time_s,
        })
        print(f"[{series_id}] zeta {zeta:.3f}  e {e:.4f}  alpha_sim {result.alpha:.4f}  e^2 {e * e:.4f}",
              file=sys.stderr)
    return pd.DataFrame(rows)


def run_calibration(tables: dict, case_id: str, mapping: str, workdir: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Input restitution of one material under one mapping, and the simulated rebound it gives."""
    table = tables["restitution"]
    case = next(c for c in table["calibration"]["cases"] if c["id"] == case_id)
    mats = tables["materials"]["materials"]
    bead, base = mats[case["material"]], mats["wall"]
    drop, contact = table["drop_test"], table["drop_test"]["contact"]
    meas = config.measured_rebound(tables["measured_restitution"], case["measured"])
    runs = iter(range(1000))

    def simulate(e: float) -> restitution.DropResult:
        return restitution.simulate_drop(workdir / f"run{next(runs):02d}", bead, base, e, drop, contact)

    history = []
    if mapping == "paper":
        e_input = restitution.restitution_for_mapping("paper", meas["alpha"])
    else:
        def alpha_of(e: float) -> float:
            alpha = simulate(e).alpha
            history.append({"e_input": e, "alpha_sim": alpha})
            print(f"[{case_id}] e {e:.5f} -> alpha {alpha:.5f} (target {meas['alpha']:.5f})", file=sys.stderr)
            return alpha

        e_fit, _ = restitution.calibrate_restitution(alpha_of, meas["alpha"], xtol=table["calibration"]["xtol"])
        e_input = restitution.restitution_for_mapping("calibrated", meas["alpha"], e_fit)
    final = simulate(e_input)
    measured_mm, simulated_mm = meas["rebound_m"] * 1e3, final.rebound_height_m * 1e3
    row = {
        "case": case_id, "material": case["material"], "mapping": mapping,
        "measured_rebound_mm": measured_mm, "measured_rebound_u_mm": meas["rebound_u_m"] * 1e3,
        "alpha_measured": meas["alpha"], "alpha_measured_u": meas["alpha_u"],
        # the paper's reading: Eq. (1) applied to the height ratio (not a property of the contact)
        "zeta_paper_reading": restitution.zeta_from_alpha(meas["alpha"]),
        "e_input": e_input,
        # the damping ratio of the simulated contact (LIGGGHTS's beta of its input e)
        "zeta_input": restitution.zeta_from_alpha(e_input),
        "simulated_rebound_mm": simulated_mm, "alpha_sim": final.alpha,
        "rel_error": (simulated_mm - measured_mm) / measured_mm,
        "youngs_modulus": bead["youngs_modulus"],
        "base_youngs_modulus": materials.youngs_modulus_of(base, drop["bead_radius"]),
        "wall_stiffness_reading": base.get("stiffness_reading", "youngs_modulus"),
        "n_simulations": len(history) + 1,
    }
    return pd.DataFrame([row]), pd.DataFrame(history)


def run_wall_reading_study(tables: dict, workdir: Path) -> pd.DataFrame:
    """Calibrated e of every calibration case under each reading of Table 1's k_w (drops only).

    The wall's ``stiffness_reading`` is replaced in memory; everything else is the study's own
    calibration. Each calibrated e is checked by an independent drop at half the time step.
    """
    import copy

    rows = []
    for reading in materials.WALL_STIFFNESS_READINGS:
        variant = copy.deepcopy(tables)
        variant["materials"]["materials"]["wall"]["stiffness_reading"] = reading
        for case in tables["restitution"]["calibration"]["cases"]:
            row, _ = run_calibration(variant, case["id"], "calibrated", workdir / reading / case["id"])
            row = reported_damping(row).iloc[0].to_dict()
            drop = dict(variant["restitution"]["drop_test"])
            drop["timestep"] = {k: 0.5 * v for k, v in drop["timestep"].items()}
            mats = variant["materials"]["materials"]
            check = restitution.simulate_drop(workdir / reading / f"{case['id']}-check", mats[case["material"]],
                                              mats["wall"], row["e_input"], drop, drop["contact"])
            row["check_rebound_mm_half_dt"] = check.rebound_height_m * 1e3
            rows.append(row)
            print(f"[{reading}] {case['id']}: wall E {row['base_youngs_modulus']:.4g} Pa, e {row['e_input']:.5f}, "
                  f"zeta {row['zeta_from_rebound']:.4f}", file=sys.stderr)
    return pd.DataFrame(rows)


def reported_damping(calibration: pd.DataFrame) -> pd.DataFrame:
    """The calibration table with the damping ratios it reports, per material.

    ``zeta_from_rebound``: the damping ratio consistent with the measured rebound under the
    correct reading, i.e. LIGGGHTS's damping ratio (Eq. 1 inverted, beta(e)) of the input e that
    the calibrated mapping found by simulating the drop: converted back to e it reproduces the
    measured rebound. NaN for a material without a calibrated row.
    ``zeta_paper_reading``: Eq. (1) inverted at the height ratio alpha, the paper's mapping
    (0.22 sand, 0.63 rubber), kept beside it for comparison.
    Both are recomputed here from ``e_input`` and ``alpha_measured``, so older per-case rows
    (which called the paper's reading ``zeta_from_rebound``) are reported correctly too.
    """
    out = calibration.drop(columns=["zeta_from_rebound", "zeta_paper_reading", "zeta_input"], errors="ignore")
    calibrated = out[out["mapping"] == "calibrated"].set_index("material")["e_input"]
    zeta = {m: restitution.zeta_from_alpha(e) for m, e in calibrated.items()}
    at = list(out.columns).index("alpha_measured_u") + 1
    out.insert(at, "zeta_from_rebound", [zeta.get(m, math.nan) for m in out["material"]])
    out.insert(at + 1, "zeta_paper_reading", restitution.zeta_from_alpha(out["alpha_measured"].to_numpy()))
    out.insert(list(out.columns).index("e_input") + 1, "zeta_input",
               restitution.zeta_from_alpha(out["e_input"].to_numpy()))
    return out


def consistency_rows(tables: dict) -> pd.DataFrame:
    """Stated damping ratios (text and Table 1) against Eq. (1) of the measured rebounds."""
    measured = tables["measured_restitution"]
    alphas, u_zeta, rows = {}, {}, []
    for bead in measured["beads"]:
        meas = config.measured_rebound(measured, bead)
        alphas[bead] = meas["alpha"]
        # first-order propagation of alpha's uncertainty through the inverse of Eq. (1)
        da = 1e-6
        slope = (restitution.zeta_from_alpha(meas["alpha"] + da) - restitution.zeta_from_alpha(meas["alpha"] - da)) / (2 * da)
        u_zeta[bead] = abs(slope) * meas["alpha_u"]
    for source in ("zeta_text", "zeta_table1"):
        stated = {b: v[source]["value"] for b, v in measured["beads"].items() if source in v}
        u = {b: math.hypot(u_zeta[b], measured["beads"][b][source]["uncertainty"]) for b in stated}
        for row in restitution.damping_consistency(stated, alphas, u):
            rows.append({"source": source, **row})
    for bead, v in measured["beads"].items():
        if "alpha_stated" in v:
            a, ua = alphas[bead], math.hypot(config.measured_rebound(measured, bead)["alpha_u"], v["alpha_stated"]["uncertainty"])
            ok = abs(v["alpha_stated"]["value"] - a) <= 3 * ua
            rows.append({"source": "alpha_stated", "material": bead, "stated_zeta": math.nan, "zeta_paper_reading": math.nan,
                         "tolerance": 3 * ua, "consistent": ok,
                         "message": f"{bead}: stated alpha {v['alpha_stated']['value']:.3g} "
                                    f"{'agrees with' if ok else 'differs from'} Eq. (2) of the measured rebound ({a:.4f} +- {ua:.2g})"})
    return pd.DataFrame(rows)


def plot_alpha_vs_zeta(sweep: pd.DataFrame, path: Path) -> None:
    """Figure 5 analogue: simulated alpha against zeta, with Eq. (1) and the correct e(zeta)^2."""
    plt = pyplot()

    zeta = np.linspace(0.0, 0.95, 400)
    e = restitution.alpha_from_zeta(zeta)
    fig, (ax, ax_ratio) = plt.subplots(1, 2, figsize=(12.0, 4.8), constrained_layout=True,
                                       gridspec_kw={"width_ratios": [1.4, 1.0]})
    ax.plot(zeta, e, "k-", lw=2, label="Eq. (1): paper reads e as the height ratio")
    ax.plot(zeta, e**2, "k--", lw=2, label=r"$e(\zeta)^2$: height ratio of LIGGGHTS's input $e$")
    markers = {"hertz": "o", "hooke": "s"}
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, sweep["series"].nunique()))
    for colour, (series, frame) in zip(colours, sweep.groupby("series", sort=True)):
        model = frame["contact_model"].iloc[0]
        label = f"{model}, rho {frame['density'].iloc[0]:.0f}, E {frame['youngs_modulus'].iloc[0]:.2g} Pa"
        ax.plot(frame["zeta"], frame["alpha_sim"], markers[model], ms=5, mfc="none", color=colour, label=label)
        ax_ratio.plot(frame["zeta"], frame["alpha_sim"] / frame["e_squared"], markers[model] + "-", ms=4,
                      mfc="none", color=colour, lw=0.8)
    ax.axvline(0.69, color="0.6", lw=0.8, ls=":")
    ax.text(0.70, 0.25, "e < 0.05:\nrejected by\nLIGGGHTS", fontsize=8, color="0.4")
    ax.set(xlabel=r"damping ratio $\zeta$", ylabel=r"rebound ratio $\alpha = (h-r)/(H-r)$", xlim=(0, 0.95),
           ylim=(0, 1.02), title="Simulated rebound ratio against damping ratio (Figure 5 analogue)")
    ax.legend(fontsize=7, loc="upper right")
    ax_ratio.axhline(1.0, color="k", ls="--", lw=1)
    ax_ratio.set(xlabel=r"damping ratio $\zeta$", ylabel=r"$\alpha_{sim} / e^2$",
                 title="Residual against e^2 (gravity during contact)")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_rebounds(calibration: pd.DataFrame, path: Path) -> None:
    """Figure 4 analogue: measured mean rebound per material beside each mapping's simulated rebound."""
    plt = pyplot()

    materials = list(dict.fromkeys(calibration["material"]))
    mappings = list(dict.fromkeys(calibration["mapping"]))
    width = 0.8 / (1 + len(mappings))
    fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    x = np.arange(len(materials))
    first = calibration.groupby("material").first().loc[materials]
    ax.bar(x, first["measured_rebound_mm"], width, yerr=first["measured_rebound_u_mm"], capsize=4,
           color="0.35", label="measured mean (paper, 12 drops)")
    for k, mapping in enumerate(mappings):
        sub = calibration[calibration["mapping"] == mapping].set_index("material").loc[materials]
        bars = ax.bar(x + (k + 1) * width, sub["simulated_rebound_mm"], width, label=f"simulated, {mapping} mapping")
        for bar, e, err in zip(bars, sub["e_input"], sub["rel_error"]):
            ax.annotate(f"e={e:.3f}\n{err:+.0%}", (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                        ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x + width * len(mappings) / 2, materials)
    ax.set(ylabel="rebound height h of the bead centre (mm)", title="Bead drop rebound (Figure 4 analogue)",
           ylim=(0, 1.3 * calibration[["measured_rebound_mm", "simulated_rebound_mm"]].to_numpy().max()))
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def summarize(tables: dict, sweep_csvs: list[str], calibration_csvs: list[str], outdir: Path) -> None:
    """Collect the study's tables and figures into ``outdir``."""
    sweep = pd.concat([pd.read_csv(p) for p in sweep_csvs], ignore_index=True)
    calibration = reported_damping(pd.concat([pd.read_csv(p) for p in calibration_csvs], ignore_index=True))
    consistency = consistency_rows(tables)
    for message in consistency.loc[~consistency["consistent"], "message"]:
        print(f"WARNING: damping-ratio check: {message}", file=sys.stderr)
    outdir.mkdir(parents=True, exist_ok=True)
    plot_alpha_vs_zeta(sweep, outdir / "alpha_vs_zeta.png")
    plot_rebounds(calibration, outdir / "rebound_heights.png")
    write_csv(consistency, outdir / "damping_consistency.csv")
    write_csv(sweep, outdir / "alpha_vs_zeta.csv")
    write_csv(calibration, outdir / "calibration.csv")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.restitution_study")
    sub = parser.add_subparsers(dest="step", required=True)
    for name in ("sweep", "calibrate", "summarize", "wall-reading"):
        p = sub.add_parser(name)
        p.add_argument("--scale", default="default")
        p.add_argument("--root", default=".")
    sub.choices["sweep"].add_argument("--series", required=True)
    sub.choices["calibrate"].add_argument("--case", required=True)
    sub.choices["calibrate"].add_argument("--mapping", required=True, choices=["paper", "calibrated"])
    for name in ("sweep", "calibrate", "wall-reading"):
        sub.choices[name].add_argument("--out", required=True)
        sub.choices[name].add_argument("--workdir", required=True)
    sub.choices["calibrate"].add_argument("--history", help="CSV of the root-finding evaluations")
    sub.choices["summarize"].add_argument("--sweep", nargs="+", required=True)
    sub.choices["summarize"].add_argument("--calibration", nargs="+", required=True)
    sub.choices["summarize"].add_argument("--outdir", required=True)
    args = parser.parse_args(argv)
    try:
        tables = config.load_tables(args.root, args.scale)
        if args.step == "sweep":
            write_csv(run_sweep(tables, args.series, Path(args.workdir)), args.out)
        elif args.step == "calibrate":
            row, history = run_calibration(tables, args.case, args.mapping, Path(args.workdir))
            if args.history:
                write_csv(history, args.history)
            write_csv(row, args.out)
        elif args.step == "wall-reading":
            write_csv(run_wall_reading_study(tables, Path(args.workdir)), args.out)
        else:
            summarize(tables, args.sweep, args.calibration, Path(args.outdir))
    except (config.TableError, LiggghtsError, ValueError, KeyError, OSError) as err:
        return cli.fail(str(err), f"{parser.prog} {args.step}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
