"""Power of `post.diagnosis.design_holdout` on a banked design's response: designs drawn with the
design's own point means as the truth (the response the runs measured, whatever its shape) and
Gaussian seed noise at the measurement's surrogate pooled sd, refitted and held out point by
point. Prints, per seeds-per-point, the rate of p < 0.05 and p < 0.01 (Bonferroni over the points)
and of p < 0.01 after a further Bonferroni over all the diagnosis's measurements, with
Clopper-Pearson 95 % intervals (no pass/fail).

Usage (from the project root; the diagnosis.json of any diagnosis or power dataset)::

    .venv/bin/python benchmarks/design_holdout_power.py DIAGNOSIS.json [--candidate pp_restitution]
        [--measurement 0] [--seeds-per-point 2 3 4] [--designs 2000] [--rng 2512]

Seeds per point 2 is the design as run (the baseline keeps the diagnosis's own baseline count
where it is larger).
"""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import numpy as np

from post import diagnosis as dg
from post import power_emulator as pe
from post.stats import clopper_pearson


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("diagnosis", type=Path)
    ap.add_argument("--candidate", default="pp_restitution")
    ap.add_argument("--measurement", type=int, default=0, help="index in the diagnosis's measurements (0: the first heap)")
    ap.add_argument("--seeds-per-point", type=int, nargs="+", default=[2, 3, 4])
    ap.add_argument("--designs", type=int, default=2000)
    ap.add_argument("--rng", type=int, default=2512)
    a = ap.parse_args(argv)
    d = json.loads(a.diagnosis.read_text())
    ev = d["evidence"][a.candidate]
    emulated = pe.emulator_from_diagnosis(d)[a.candidate]
    points = np.array(ev["design_points"])
    means = np.array(ev["design_means"][a.measurement])
    sd = emulated.surrogates[a.measurement].pooled_sd
    n_measurements = len(ev["design_means"])
    baseline_n = len(d["seeds"])
    j0 = emulated.design.baseline_index
    label = d["baseline"]["measurements"][a.measurement]
    print(f"{a.candidate}, measurement {a.measurement} ({label.get('observable')}, {label.get('conditions')}): "
          f"points {np.round(points, 4).tolist()}, means {np.round(means, 2).tolist()}, seed sd {sd:.3f}")
    real = dg.design_holdout(points, [pe.samples_with_moments(m, s, k) for m, s, k in
                                      zip(means, ev["design_sds"][a.measurement], emulated.point_counts[a.measurement])],
                             log_x=emulated.design.log)
    print(f"the design as run: z {np.round(real.z, 2).tolist()}, p over points {real.p_bonferroni:.3f}")
    rng = np.random.default_rng(a.rng)
    print("| seeds per point | p < 0.05 | p < 0.01 | p < 0.01 over all measurements |")
    print("|---|---|---|---|")
    for per_point in a.seeds_per_point:
        counts = [max(per_point, baseline_n) if j == j0 else per_point for j in range(len(points))]
        p = np.array([dg.design_holdout(points, [m + sd * rng.standard_normal(k) for m, k in zip(means, counts)],
                                        log_x=emulated.design.log).p_bonferroni
                      for _ in range(a.designs)])
        cells = []
        for hits in (p < 0.05, p < 0.01, np.minimum(1.0, p * n_measurements) < 0.01):
            k = int(hits.sum())
            lo, hi = clopper_pearson(k, a.designs)
            cells.append(f"{k / a.designs:.3f} [{lo:.3f}, {hi:.3f}]")
        print(f"| {per_point} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
