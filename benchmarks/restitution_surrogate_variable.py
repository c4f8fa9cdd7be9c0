"""The restitution's sand-heap surrogate in two design variables, judged by the DEM truths at a
planted value: the quadratic in the candidate's factor x (what the diagnosis fits) and in
u = -log(1 - e), e = x * e_sand the sand's particle-particle restitution (a variable in which the
heap's collapse towards e = 1 is stretched out). Per diagnosis.json (any of a power run's: they
share the design): the prediction at the planted value against the truths' mean, the lack-of-fit
p, the pooled sd and the design hold-out z. Prints figures (no pass/fail). Comparing variants
against the same truths is exploratory: a variable chosen this way has to be checked against
truths it was not chosen by.

Usage (from the project root)::

    .venv/bin/python benchmarks/restitution_surrogate_variable.py DIAGNOSIS.json [DIAGNOSIS.json ...]
        --truth-runs docs/data/truth_runs_three_heaps_pp_restitution_0.5.csv --planted 0.5
        --sand-calibration results/restitution/calibration/sand-calibrated.csv
"""
import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import numpy as np
import pandas as pd

from post import diagnosis as dg
from post import power_emulator as pe


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("diagnoses", type=Path, nargs="+")
    ap.add_argument("--truth-runs", type=Path, required=True)
    ap.add_argument("--planted", type=float, required=True)
    ap.add_argument("--sand-calibration", type=Path, required=True)
    ap.add_argument("--measurement", type=int, default=0, help="index in the diagnosis's measurements (0: the sand heap)")
    a = ap.parse_args(argv)
    e_sand = float(pd.read_csv(a.sand_calibration)["e_input"].iloc[0])
    truths = pd.read_csv(a.truth_runs)
    for path in a.diagnoses:
        d = json.loads(path.read_text())
        ev = d["evidence"]["pp_restitution"]
        row = d["baseline"]["measurements"][a.measurement]
        truth = truths[(truths["observable"] == row["observable"])
                       & (truths["conditions"] == json.dumps(row["conditions"]))].iloc[0]
        truth_se = truth["seed_sd"] / math.sqrt(truth["runs"])
        emulated = pe.emulator_from_diagnosis(d)["pp_restitution"]
        x = np.array(ev["design_points"])
        if (x * e_sand >= 1).any():
            raise ValueError(f"{path}: a design point puts the sand's e at or above 1 (e_sand {e_sand:.3f})")
        samples = [pe.samples_with_moments(m, s, k) for m, s, k in
                   zip(ev["design_means"][a.measurement], ev["design_sds"][a.measurement],
                       emulated.point_counts[a.measurement])]
        print(f"design {np.round(x, 4).tolist()} ({path}); truths at {a.planted}: {truth['mean']:.2f} "
              f"(se {truth_se:.2f}, {int(truth['runs'])} heaps)")
        for name, variable in (("x", lambda v: np.asarray(v, float)),
                               ("-log(1 - e)", lambda v: -np.log(1 - e_sand * np.asarray(v, float)))):
            u = variable(x)
            sur = dg.fit_surrogate(u, samples)
            mean, se = sur.predict([float(variable(a.planted))])
            held = dg.design_holdout(u, samples)
            z = (truth["mean"] - mean[0]) / math.hypot(se[0], truth_se)
            print(f"  in {name}: {mean[0]:.2f} (se {se[0]:.2f}) at {a.planted}, truths' z {z:+.1f}; lack-of-fit p "
                  f"{sur.lack_of_fit_p:.3f}; pooled sd {sur.pooled_sd:.2f}; hold-out z {np.round(held.z, 2).tolist()}, "
                  f"p over points {held.p_bonferroni:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
