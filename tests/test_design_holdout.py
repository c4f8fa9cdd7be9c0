"""post.diagnosis.design_holdout: each design point predicted by the surrogate through the others.

Its z is checked against an independent computation (numpy's weighted polyfit on the other points),
its p values against their nominal rate under a correct quadratic, and its refusals."""

import math

import numpy as np
import pytest
from scipy import stats

from post import diagnosis as dg

#: The restitution's design (pp_restitution over [0.4, 1.4], baseline 1.0 with three seeds).
POINTS = np.array([0.4, 0.4 + 1 / 3, 1.0, 0.4 + 2 / 3, 1.4])
COUNTS = (2, 2, 3, 2, 2)


def _samples(means, sd, counts=COUNTS):
    """Values with exactly these means and (ddof 1) sd at every point."""
    out = []
    for m, n in zip(means, counts):
        z = np.arange(n) - (n - 1) / 2.0
        out.append(m + sd * z / z.std(ddof=1) if n > 1 else np.array([float(m)]))
    return out


def test_z_is_the_held_out_points_standardised_miss():
    """A response that collapses at the range's top (the restitution design's sand-heap means, in
    degrees), seed sd 0.8: every z is the held-out mean minus a weighted quadratic through the
    other points, over the standard error of both, computed here with numpy alone."""
    means = np.array([30.3, 28.6, 24.7, 22.8, 8.4])
    sd = 0.8
    samples = _samples(means, sd)
    h = dg.design_holdout(POINTS, samples)
    n = np.array(COUNTS)
    for j in range(5):
        keep = np.arange(5) != j
        x = POINTS[keep]
        t = (x - (x.max() + x.min()) / 2) / ((x.max() - x.min()) / 2)
        tj = (POINTS[j] - (x.max() + x.min()) / 2) / ((x.max() - x.min()) / 2)
        a = np.vander(t, 3, increasing=True)
        w = n[keep].astype(float)
        beta = np.linalg.solve(a.T @ (w[:, None] * a), a.T @ (w * means[keep]))
        dof = int(w.sum()) - 3
        # pooled variance: the seeds' spread plus the point means' scatter about the quadratic
        ss = sd**2 * (w - 1).sum() + float(w @ (means[keep] - a @ beta) ** 2)
        s2 = ss / dof
        phi = np.vander([tj], 3, increasing=True)[0]
        var_pred = s2 * phi @ np.linalg.inv(a.T @ (w[:, None] * a)) @ phi
        z = (means[j] - phi @ beta) / math.sqrt(var_pred + s2 / n[j])
        assert h.z[j] == pytest.approx(z, rel=1e-9)
        assert h.dof[j] == dof
        assert h.p[j] == pytest.approx(2 * stats.t.sf(abs(z), dof), rel=1e-9)
    assert h.p_bonferroni == pytest.approx(min(1.0, 5 * h.p.min()))
    # the collapse is missed from both sides of the top: the end points' z have opposite signs
    assert h.z[0] > 2 and h.z[-1] < -2


def test_p_values_hold_their_nominal_rate_under_a_true_quadratic():
    """3000 designs of a quadratic response with Gaussian seeds: each point's p falls below 0.05 in
    5 % of them (99.9 % binomial band), and the Bonferroni p below 0.05 in at most 5 %."""
    rng = np.random.default_rng(11)
    truth = 25.0 - 4.0 * (POINTS - 1.0) - 6.0 * (POINTS - 1.0) ** 2
    draws = 3000
    p = np.empty((draws, 5))
    bonf = np.empty(draws)
    for k in range(draws):
        h = dg.design_holdout(POINTS, [truth[j] + 0.8 * rng.standard_normal(COUNTS[j]) for j in range(5)])
        p[k], bonf[k] = h.p, h.p_bonferroni
    low, high = stats.binom.ppf([0.0005, 0.9995], draws, 0.05) / draws
    rates = (p < 0.05).mean(axis=0)
    assert ((rates >= low) & (rates <= high)).all(), rates
    assert (bonf < 0.05).mean() <= high


def test_refusals():
    with pytest.raises(ValueError, match="at least 5 design points"):
        dg.design_holdout(POINTS[:4], _samples([1, 2, 3, 4], 0.1, COUNTS[:4]))
    with pytest.raises(ValueError, match="samples for"):
        dg.design_holdout(POINTS, _samples([1, 2, 3, 4], 0.1, COUNTS[:4]))
    # only one replicated point: holding it out leaves no seed spread, so that point is not tested
    single = dg.design_holdout(POINTS, _samples([1, 2, 3, 4, 5.5], 0.1, (1, 1, 3, 1, 1)))
    assert math.isnan(single.p[2]) and single.dof[2] == 0 and np.isfinite(np.delete(single.p, 2)).all()
    assert single.p_bonferroni == pytest.approx(min(1.0, 4 * np.nanmin(single.p)))
    with pytest.raises(ValueError, match="no design point can be held out"):
        dg.design_holdout(POINTS, _samples([1, 2, 3, 4, 5.5], 0.1, (1, 1, 1, 1, 1)))
