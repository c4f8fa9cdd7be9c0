"""An idle candidate under the paper's misfit: its log10 Bayes factor under the previous decision rule
(chi-square divided by u**2 + se**2 without the Gaussian normalisation, no model discrepancy,
independent observables) and under the current one (`post.diagnosis.evidence`), on the same draws
of tests/test_diagnosis_calibration.py's layout. Prints figures (no pass/fail).

Usage (from the project root)::

    .venv/bin/python benchmarks/idle_candidate_rules.py
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import numpy as np, math
from scipy.special import logsumexp
from post import diagnosis as dg
from tests import test_diagnosis_calibration as W
th=dg.load_thresholds('decks/diagnosis.yaml')
rng=np.random.default_rng(2812)
old=[]; new=[]
for _ in range(300):
    y = W.MEASURED + rng.normal(0.0, W.U)
    base_runs = W.draw_seeds(rng, W.BASELINE, W.BASE_SEEDS)
    runs = W.design_runs(rng, W.IDLE, base_runs)
    sur = [dg.fit_surrogate(W.IDLE.design.points, runs[i]) for i in range(5)]
    grid = W.IDLE.design.grid(2001)
    m, v = dg._grid_predictions(sur, grid)
    dev = (((m - y)**2)/(v + W.U**2)).sum(1)
    m0, v0 = dg._grid_predictions(sur, [W.IDLE.design.baseline])
    dev0 = float((((m0 - y)**2)/(v0 + W.U**2)).sum(1)[0])
    w = dg._prior_weights(W.IDLE.design, grid)
    old.append((logsumexp(-dev/2 + np.log(w)) + dev0/2)/math.log(10))
    rho = dg.pooled_correlation(W.IDLE.design.points, runs, sur, W.LABELS).matrix
    new.append(dg.evidence(sur, y, W.U, np.ones(5,bool), W.IDLE.design, correlation=rho).log10_bayes)
old=np.array(old); new=np.array(new)
print(f"old rule: median {np.median(old):.2f}, decisive {np.sum(old>=2)}/300, max {old.max():.2f}")
print(f"new rule: median {np.median(new):.2f}, decisive {np.sum(new>=2)}/300, max {new.max():.2f}")
