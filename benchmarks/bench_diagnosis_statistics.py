"""Benchmark of the diagnosis's statistics (no DEM): one dataset of the paper's layout against seven
candidates, as `post.diagnosis_study.diagnose` computes it once the runs exist (prints figures, no
pass/fail; the target is under 10 s for a diagnosis).

Usage (from the project root)::

    .venv/bin/python benchmarks/bench_diagnosis_statistics.py [--candidates 7] [--repeat 3]

The runs are drawn as in tests/test_diagnosis_calibration.py (the default scale's design: a
baseline of 3 seeds, 4 spaced points, 2 heaps per spaced point); timed: the surrogates, the pooled
correlation, every candidate's fit, evidence and leave-one-condition-out prediction, and the decision.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from post import diagnosis as dg  # noqa: E402
from tests import test_diagnosis_calibration as world  # noqa: E402


def one_diagnosis(rng, n_candidates: int, thresholds) -> float:
    effects = [rng.normal(0.0, 1.0, 5) * np.array([0.5, 0.5, 3.0, 0.05, 0.05]) for _ in range(n_candidates)]
    y = world.MEASURED + rng.normal(0.0, world.U)
    baseline_runs = world.draw_seeds(rng, world.BASELINE, world.BASE_SEEDS)
    cands = [world.Candidate(f"c{k}", eff) for k, eff in enumerate(effects)]
    runs = [world.design_runs(rng, c, baseline_runs) for c in cands]
    start = time.perf_counter()
    results = []
    for c, r in zip(cands, runs):
        sur = [dg.fit_surrogate(c.design.points, r[i]) for i in range(5)]
        rho = dg.pooled_correlation(c.design.points, r, sur, world.LABELS).matrix
        results.append(dg.assess_candidate(c.name, sur, y, world.U, world.LABELS, c.design, thresholds, correlation=rho))
    base = dg.residuals(y, world.U, [baseline_runs[:, i] for i in range(5)], flag_z=thresholds.flag_z)
    dg.name_cause(base, results, thresholds)
    return time.perf_counter() - start


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--candidates", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    thresholds = dg.load_thresholds(Path(__file__).resolve().parent.parent / "decks" / "diagnosis.yaml")
    rng = np.random.default_rng(1)
    times = [one_diagnosis(rng, args.candidates, thresholds) for _ in range(args.repeat)]
    print(f"statistics of one diagnosis, {args.candidates} candidates, 5 measurements at 4 conditions: "
          f"median {statistics.median(times):.2f} s, min {min(times):.2f} s over {args.repeat} repeats "
          f"(target: under 10 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
