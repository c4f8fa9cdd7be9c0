"""post.power_emulator: the diagnosis's power over an emulator of its designs (no DEM), on the
paper-like layout of tests/test_diagnosis_calibration.py: the emulator's rates, with their
Clopper-Pearson intervals, for a planted heap cause and the null; and a design stored as means and
sds (diagnosis.json) rebuilds the very surrogate its runs gave."""

import numpy as np
import pytest

from post import diagnosis as dg, power_emulator as pe
from tests import test_diagnosis_calibration as world


@pytest.fixture(scope="module")
def thresholds(root):
    return dg.load_thresholds(root / "decks" / "diagnosis.yaml")


def _emulator(rng, cand, baseline_runs):
    runs = world.design_runs(rng, cand, baseline_runs)
    sur = [dg.fit_surrogate(cand.design.points, runs[i]) for i in range(5)]
    return pe.Emulated(cand.name, sur, cand.design,
                       dg.pooled_correlation(cand.design.points, runs, sur, world.LABELS).matrix), runs


def test_the_emulators_rates_for_a_planted_cause_and_the_null(thresholds):
    rng = np.random.default_rng(5)
    baseline_runs = world.draw_seeds(rng, world.BASELINE, world.BASE_SEEDS)
    cause, _ = _emulator(rng, world.HEAP_CAUSE, baseline_runs)
    idle, _ = _emulator(rng, world.IDLE, baseline_runs)
    rows = pe.power({"heap_cause": cause, "idle": idle}, [baseline_runs[:, i] for i in range(5)], world.LABELS,
                    world.U, thresholds, {"heap_cause": [1.0]}, True, datasets=100, replicates=3, seed=1)
    planted, null = rows
    print(f"\nemulator, heap cause at 1: right {planted['right_cause']:.3f} "
          f"[{planted['right_cause_low']:.3f}, {planted['right_cause_high']:.3f}], coverage "
          f"{planted['interval_coverage']:.3f}; null false alarms {null['false_alarm']:.3f} "
          f"[{null['false_alarm_low']:.3f}, {null['false_alarm_high']:.3f}]")
    assert planted["right_cause"] >= 0.9 and planted["wrong_cause"] == 0.0
    assert planted["interval_coverage"] >= 0.85
    assert null["false_alarm_high"] <= 0.1
    assert 0.0 <= planted["right_cause_low"] <= planted["right_cause"] <= planted["right_cause_high"] <= 1.0
    # a test's pass (named, inside, gain >= 2) is a subset of the right cause and of the coverage
    assert 0.0 < planted["all_three"] <= min(planted["right_cause"], planted["interval_coverage"])


def test_a_design_of_means_and_sds_rebuilds_its_surrogate():
    rng = np.random.default_rng(6)
    baseline_runs = world.draw_seeds(rng, world.BASELINE, world.BASE_SEEDS)
    emu, runs = _emulator(rng, world.HEAP_CAUSE, baseline_runs)
    for i in (2, 3):
        rebuilt = dg.fit_surrogate(world.HEAP_CAUSE.design.points, [
            pe.samples_with_moments(np.mean(v), np.std(v, ddof=1) if len(v) > 1 else None, len(v)) for v in runs[i]])
        assert rebuilt.coefficients == pytest.approx(emu.surrogates[i].coefficients)
        assert rebuilt.pooled_sd == pytest.approx(emu.surrogates[i].pooled_sd)


def _diagnosis_dict(rng) -> dict:
    """A diagnosis.json of the fields `post.diagnosis_study.diagnose` writes, built from the
    calibration world's designs (the heap cause and the idle candidate)."""
    baseline_runs = world.draw_seeds(rng, world.BASELINE, world.BASE_SEEDS)
    studies = ["restitution", "restitution", "repose", "segregation", "segregation"]
    observables = ["rebound_height", "rebound_height", "angle_lab", "sand_fraction_inner", "sand_fraction_outer"]
    conditions = [{"material": "sand", "drop_height": 340.0}, {"material": "rubber", "drop_height": 340.0},
                  {"rubber_fraction": 0.0}, {"rubber_fraction": 0.5}, {"rubber_fraction": 0.5}]
    evidence = {}
    for cand in (world.HEAP_CAUSE, world.IDLE):
        emu, runs = _emulator(rng, cand, baseline_runs)
        evidence[cand.name] = {
            "design_points": cand.design.points.tolist(), "baseline_value": cand.design.baseline, "design_log": False,
            "design_means": [[float(np.mean(v)) for v in runs[i]] for i in range(5)],
            "design_sds": [[float(np.std(v, ddof=1)) if len(v) > 1 else None for v in runs[i]] for i in range(5)],
            "correlation_matrix": emu.correlation.tolist(), "unchanged": []}
    d = {"seeds": [0, 1, 2], "design_heap_seeds": 2, "evidence": evidence,
         "baseline": {"measurements": [
             {"study": s, "observable": o, "conditions": c, "simulated": float(baseline_runs[:, i].mean()),
              "simulated_sd": float(baseline_runs[:, i].std(ddof=1))}
             for i, (s, o, c) in enumerate(zip(studies, observables, conditions))]}}
    return d


def _world_root(root, tmp_path):
    """A root whose decks/diagnosis.yaml states the noise in the world's units (mm, deg, fractions)."""
    work = tmp_path / "root"
    (work / "decks").mkdir(parents=True)
    text = (root / "decks" / "diagnosis.yaml").read_text().replace("rebound_height: 1.0e-3", "rebound_height: 1.0")
    (work / "decks" / "diagnosis.yaml").write_text(text)
    return work


def test_the_command_reads_a_diagnosis_and_refuses_an_unknown_candidate(root, tmp_path, capsys):
    """The CLI on a diagnosis.json of the fields `post.diagnosis_study.diagnose` writes (built here
    from the calibration world's designs): it writes the table, and refuses a candidate the
    diagnosis did not try, before any draw."""
    import json

    import pandas as pd

    rng = np.random.default_rng(7)
    d = _diagnosis_dict(rng)
    path = tmp_path / "diagnosis.json"
    path.write_text(json.dumps(d))
    # the measurements in the world's units (mm, deg, fractions): the table's noise is in base units (m)
    work = _world_root(root, tmp_path)
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0", "--null",
                    "--datasets", "30", "--out", str(tmp_path / "out")]) == 0
    table = pd.read_csv(tmp_path / "out" / "power_emulator.csv")
    assert list(table["candidate"]) == ["heap_cause", "none"] and table["right_cause"].iloc[0] >= 0.8
    assert (tmp_path / "out" / "power_emulator.png").stat().st_size > 0   # the curves, as the DEM table's
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "moisture=1", "--out",
                    str(tmp_path / "out2")]) == 2
    assert "moisture" in capsys.readouterr().err and not (tmp_path / "out2").exists()
    # --planted-mean-from: the planted datasets drawn about these means, not the surrogate's; the
    # baseline's means remove the planted effect, so the cause is found no more than the null's
    rows_m = d["baseline"]["measurements"]
    means = pd.DataFrame({"observable": [r["observable"] for r in rows_m],
                          "conditions": [json.dumps(r["conditions"]) for r in rows_m],
                          "mean": [r["simulated"] for r in rows_m],
                          "seed_sd": [r["simulated_sd"] for r in rows_m], "runs": 15})
    means.drop(columns=["seed_sd", "runs"]).to_csv(tmp_path / "means.csv", index=False)
    # a means table without the truths' spread is refused: the surrogate could not be checked against it
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0", "--datasets", "30",
                    "--planted-mean-from", str(tmp_path / "means.csv"), "--out", str(tmp_path / "out6")]) == 2
    assert "seed_sd" in capsys.readouterr().err and not (tmp_path / "out6").exists()
    means.to_csv(tmp_path / "means.csv", index=False)
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0", "--datasets", "30",
                    "--planted-mean-from", str(tmp_path / "means.csv"), "--out", str(tmp_path / "out3")]) == 0
    removed = pd.read_csv(tmp_path / "out3" / "power_emulator.csv")
    assert removed["right_cause"].iloc[0] <= 0.2 < table["right_cause"].iloc[0]
    # and the surrogate at the planted value is checked against those means: the baseline's means
    # lie as far from the planted prediction as the planted effect is, in the cause's measurements
    check = pd.read_csv(tmp_path / "out3" / "surrogate_check.csv")
    assert list(check["observable"]) == [r["observable"] for r in rows_m]
    assert (check["z"].abs() > 3).any() and (check["p"] < 0.01).any()
    # beside the truths' seed sd, the two noise models' at the planted value
    emu = pe.emulator_from_diagnosis(d)["heap_cause"]
    assert check["pooled_sd"].tolist() == pytest.approx([s.pooled_sd for s in emu.surrogates])
    assert check["per_point_sd"].tolist() == pytest.approx(pe.point_seed_sd(emu, 1.0).tolist())
    assert check["truth_seed_sd"].tolist() == pytest.approx(means["seed_sd"].tolist())
    assert (tmp_path / "out3" / "surrogate_check.png").stat().st_size > 10_000   # the check as a figure
    # runs at the planted value drawn into it must be at that value: others are refused by name
    pd.DataFrame({"candidate": ["heap_cause"], "value": [2.0], "rubber_fraction": [0.5],
                  "angle_lab": [30.0]}).to_csv(tmp_path / "at.csv", index=False)
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0", "--datasets", "2",
                    "--planted-mean-from", str(tmp_path / "means.csv"), "--design-runs-at", str(tmp_path / "at.csv"),
                    "--out", str(tmp_path / "out7")]) == 2
    assert "no runs of heap_cause at 1" in capsys.readouterr().err
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0,2.0",
                    "--planted-mean-from", str(tmp_path / "means.csv"), "--out", str(tmp_path / "out4")]) == 2
    means.iloc[1:].to_csv(tmp_path / "short.csv", index=False)
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0",
                    "--planted-mean-from", str(tmp_path / "short.csv"), "--out", str(tmp_path / "out5")]) == 2
    assert "no mean of rebound_height" in capsys.readouterr().err
    # the measurements a candidate leaves unchanged are the baseline point's constant, as diagnosed;
    # a diagnosis without that record is refused, not read as "every measurement changes"
    d["evidence"]["heap_cause"]["unchanged"] = [0, 1]
    emulated = pe.emulator_from_diagnosis(d)["heap_cause"]
    assert [s.degree for s in emulated.surrogates] == [0, 0, 2, 2, 2]
    ev = d["evidence"]["heap_cause"]
    at_baseline = int(np.argmin(np.abs(np.array(ev["design_points"]) - ev["baseline_value"])))
    assert emulated.surrogates[0].predict(ev["design_points"])[0] == pytest.approx(ev["design_means"][0][at_baseline])
    del d["evidence"]["heap_cause"]["unchanged"]
    path.write_text(json.dumps(d))
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0", "--datasets", "3",
                    "--out", str(tmp_path / "out6")]) == 2
    assert "older than the constant surrogates" in capsys.readouterr().err


def test_the_datasets_seed_sd_is_recovered_from_their_recorded_uncertainties_and_refused_when_short():
    """Datasets drawn as `draw_dataset` records them: the pooled seed sd comes back from the
    uncertainties alone, within its sampling error; one dataset, or a missing measurement, is refused."""
    rng = np.random.default_rng(3)
    rows = [{"observable": "angle_lab", "conditions": {"rubber_fraction": 0.5}},
            {"observable": "sand_fraction_inner", "conditions": {"rubber_fraction": 0.5}}]
    true_sd, noise, n = np.array([1.3, 0.04]), np.array([1.0, 0.02]), 3
    cov = np.diag(true_sd**2)
    measured = []
    for k in range(400):
        y, u = pe.draw_dataset(rng, np.array([28.0, 0.6]), cov, noise, n)
        measured.append({"dataset": f"d{k}", "measurements": [{**r, "value": v, "uncertainty": w}
                                                              for r, v, w in zip(rows, y, u)]})
    sd, dof = pe.seed_sd_from_datasets(measured, rows, noise, n)
    assert dof == 800
    # the pooled variance over 800 degrees of freedom: relative sd of the sd about 1/sqrt(2*800)
    assert np.allclose(sd, true_sd, rtol=0.08), sd
    with pytest.raises(ValueError, match="at least 2"):
        pe.seed_sd_from_datasets(measured[:1], rows, noise, n)
    short = {"dataset": "short", "measurements": measured[0]["measurements"][:1]}
    with pytest.raises(ValueError, match="short has no sand_fraction_inner"):
        pe.seed_sd_from_datasets([measured[1], short], rows, noise, n)


def test_the_datasets_seed_sd_is_read_at_their_replicates_and_emulated_at_others(root, tmp_path, capsys):
    """``--seed-sd-from`` infers the seed sd from the datasets' recorded uncertainties at
    ``--seed-sd-replicates`` (theirs), whatever ``--replicates`` the emulated datasets have: read at
    the emulated count instead, the sd would come out sqrt(6 / 3) times too large."""
    import json
    import re

    import yaml

    rng = np.random.default_rng(11)
    d = _diagnosis_dict(rng)
    path = tmp_path / "diagnosis.json"
    path.write_text(json.dumps(d))
    work = _world_root(root, tmp_path)
    rows = d["baseline"]["measurements"]
    true_sd = np.array([2.0, 1.0, 1.5, 0.03, 0.02])
    noise_table = yaml.safe_load((work / "decks" / "diagnosis.yaml").read_text())["measurement_noise"]
    noise = np.array([noise_table[r["observable"]] for r in rows])
    files = []
    for k in range(60):
        y, u = pe.draw_dataset(rng, np.array([r["simulated"] for r in rows]), np.diag(true_sd**2), noise, 3)
        f = tmp_path / f"m{k}.yaml"
        f.write_text(yaml.safe_dump({"dataset": f"m{k}", "measurements": [
            {"observable": r["observable"], "conditions": r["conditions"], "value": float(a), "uncertainty": float(b)}
            for r, a, b in zip(rows, y, u)]}))
        files.append(str(f))

    def printed_sds(*extra):
        assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0",
                        "--datasets", "3", "--replicates", "6", "--seed-sd-from", *files, *extra,
                        "--out", str(tmp_path / "out")]) == 0
        lines = [ln for ln in capsys.readouterr().err.splitlines() if "from the datasets" in ln]
        return np.array([float(re.search(r"\}: (\S+) from the datasets", ln).group(1)) for ln in lines])

    at_theirs = printed_sds("--seed-sd-replicates", "3")
    assert at_theirs == pytest.approx(true_sd, rel=0.2)
    assert printed_sds() == pytest.approx(at_theirs * np.sqrt(2), rel=2e-3)   # printed to 4 digits


def test_the_surrogate_is_checked_against_the_dem_truths_at_the_planted_value():
    """`surrogate_against_truths`: truths whose mean lies k standard errors of the difference off
    the surrogate's prediction give z = k (the standard error of both: the surrogate's and the
    truths' seed sd over their runs); too few runs are refused."""
    rng = np.random.default_rng(8)
    baseline_runs = world.draw_seeds(rng, world.BASELINE, world.BASE_SEEDS)
    emu, _ = _emulator(rng, world.HEAP_CAUSE, baseline_runs)
    value, runs = 1.0, [15] * 5
    sds = [s.pooled_sd for s in emu.surrogates]
    shifts = [0.0, 1.0, -2.0, 4.0, 0.5]
    means = []
    for s, sd, k, n in zip(emu.surrogates, sds, shifts, runs):
        pred, se = s.predict([value])
        means.append(pred[0] + k * np.hypot(se[0], sd / np.sqrt(n)))
    check = pe.surrogate_against_truths(emu, value, means, sds, runs)
    assert [c["z"] for c in check] == pytest.approx(shifts)
    assert check[0]["p"] == pytest.approx(1.0) and check[3]["p"] < 1e-4
    with pytest.raises(ValueError, match="at least two runs"):
        pe.surrogate_against_truths(emu, value, means, sds, [1] * 5)
    with pytest.raises(ValueError, match="5 measurements but 4 means"):
        pe.surrogate_against_truths(emu, value, means[:4], sds, runs)


def test_a_seed_noise_that_grows_along_the_design_is_recovered_and_a_constant_one_is_not_sloped():
    """`fit_seed_noise`: sample sds drawn from log sd = a + b t at five points (many runs each)
    give back a and b and a small slope p; drawn from one sd, the slope test rejects at its level
    (about 5 % of 400 designs at 0.05); a point of one run carries nothing; no point of two runs
    is refused; a single replicated point (an unchanged measurement) gives the constant."""
    rng = np.random.default_rng(11)
    points = np.array([0.6, 0.93, 1.0, 1.27, 1.6])
    t = (points - 1.1) / 0.5
    a, b, n = np.log(0.02), 0.5, 40
    sds = [float(np.std(rng.normal(0, np.exp(a + b * ti), n), ddof=1)) for ti in t]
    m = pe.fit_seed_noise(points, sds, [n] * 5)
    assert m.a == pytest.approx(a, abs=0.1) and m.b == pytest.approx(b, abs=0.15) and m.slope_p < 1e-3
    assert m.sd([1.6])[0] == pytest.approx(np.exp(a + b), rel=0.2) and m.dof == 5 * (n - 1)
    # the design's own replication: two runs a point, three at the baseline
    counts = [2, 2, 3, 2, 2]
    rejected = 0
    for _ in range(400):
        sds = [float(np.std(rng.normal(0, 0.02, k), ddof=1)) for k in counts]
        rejected += pe.fit_seed_noise(points, sds, counts).slope_p < 0.05
    assert 0.02 <= rejected / 400 <= 0.09
    # one run at a point: its None sd is skipped, not read as zero
    m1 = pe.fit_seed_noise(points, [0.02, None, 0.02, None, 0.02], [2, 1, 3, 1, 2])
    assert m1.dof == 4 and m1.sd([1.0])[0] == pytest.approx(0.02, rel=1e-3)
    with pytest.raises(ValueError, match="two or more runs"):
        pe.fit_seed_noise(points, [None] * 5, [1] * 5)
    const = pe.fit_seed_noise([1.0], [0.03], [3])
    assert const.b == 0.0 and const.sd([0.6, 1.6]) == pytest.approx([0.03, 0.03])


def test_the_per_point_noise_model_draws_each_dataset_at_its_own_value(root, tmp_path, capsys):
    """`--noise-model per-point`: the emulator prints the per-point sd it draws with and runs;
    an unknown model is refused by the function."""
    import json

    rng = np.random.default_rng(12)
    d = _diagnosis_dict(rng)
    path = tmp_path / "diagnosis.json"
    path.write_text(json.dumps(d))
    work = _world_root(root, tmp_path)
    assert pe.main(["--diagnosis", str(path), "--root", str(work), "--planted", "heap_cause=1.0", "--null",
                    "--datasets", "20", "--noise-model", "per-point", "--out", str(tmp_path / "out")]) == 0
    assert "(per point)" in capsys.readouterr().err
    emu = pe.emulator_from_diagnosis(d)["heap_cause"]
    ev = d["evidence"]["heap_cause"]
    # a drop runs every seed at every point, a heap two away from the baseline (the diagnosis's counts)
    expected = [pe.fit_seed_noise(ev["design_points"], sds, [3 if abs(x - ev["baseline_value"]) < 1e-12 or
                                                             m["study"] == "restitution" else 2
                                                             for x in ev["design_points"]]).sd([1.0])[0]
                for sds, m in zip(ev["design_sds"], d["baseline"]["measurements"])]
    assert pe.point_seed_sd(emu, 1.0) == pytest.approx(expected)
    with pytest.raises(ValueError, match="noise model"):
        pe.power({"heap_cause": emu}, [], [], [], None, {}, False, 1, 3, noise_model="local")
