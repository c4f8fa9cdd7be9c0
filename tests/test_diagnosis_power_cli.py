"""The diagnosis's command-line guards: the power command refuses a design that could never name what it
plants, before any run; a proposed measurement that separates nothing is not recommended."""

import pytest

from post import diagnosis, diagnosis_study


def test_a_planted_candidate_outside_the_diagnosed_ones_is_refused(root, tmp_path, capsys):
    out = tmp_path / "power"
    code = diagnosis_study.main(["power", "--root", str(root), "--scale", "smoke", "--restitution", "unused.csv",
                                 "--runs", str(tmp_path / "runs"), "--out", str(out),
                                 "--planted", "cohesion=5000", "--candidates", "polydispersity",
                                 "--rubber-fractions", "0.5", "1.0"])
    assert code == 2
    err = capsys.readouterr().err
    assert "cohesion" in err and "polydispersity" in err and "never be named" in err
    assert not out.exists() and not (tmp_path / "runs").exists()


def test_a_proposal_below_the_noise_threshold_decides_nothing(root):
    threshold = diagnosis.load_thresholds(root / "decks" / "diagnosis.yaml").min_noise_units
    assert diagnosis_study.proposal_verdict(threshold, False, threshold) == (True, None)
    resolves, why = diagnosis_study.proposal_verdict(0.3 * threshold, False, threshold)
    assert not resolves and "unit(s) of noise" in why and "heap_proposals is off" in why
    resolves, why = diagnosis_study.proposal_verdict(0.3 * threshold, True, threshold)
    assert not resolves and "heap_proposals" not in why
    # the threshold is the table's: a stricter one refuses what the default accepts
    assert not diagnosis_study.proposal_verdict(threshold, False, 2 * threshold)[0]


def test_the_power_table_counts_what_a_planted_test_asks(tmp_path, capsys):
    import pandas as pd

    # five datasets at one magnitude: all three conditions met, gain too small, truth outside the
    # interval, a wrong cause, no fit; and two null datasets, one false alarm. Written as `power` writes them.
    row = dict(candidate="size_ratio", value=1.3, named_cause="size_ratio", reason=diagnosis.NAMED, right=True,
               wrong=False, in_interval=True, gain=2.5)
    rows = [row, {**row, "gain": 1.7}, {**row, "in_interval": False},
            {**row, "named_cause": "rubber_density", "right": False, "wrong": True, "gain": 3.0},
            # no fit at all: a missing entry counts as not met, not as true
            {**row, "named_cause": None, "reason": diagnosis.SIZE_ARTEFACT, "right": False, "in_interval": None,
             "gain": None},
            dict(candidate="none", value=None, named_cause=None, reason=diagnosis.NOT_SEPARATED, right=None,
                 wrong=False, in_interval=None, gain=None),
            dict(candidate="none", value=None, named_cause="cohesion", reason=diagnosis.NAMED, right=None, wrong=True,
                 in_interval=None, gain=1.6)]
    pd.DataFrame(rows).to_csv(tmp_path / "power_runs.csv", index=False)
    assert diagnosis_study.main(["power-table", "--out", str(tmp_path)]) == 0
    table = pd.read_csv(tmp_path / "power.csv").set_index("candidate")
    planted, null = table.loc["size_ratio"], table.loc["none"]
    assert planted["datasets"] == 5 and planted["right_cause"] == 0.6 and planted["wrong_cause"] == 0.2
    assert planted["interval_coverage"] == 0.6
    assert planted["all_three"] == 0.2          # only the first meets every condition
    assert planted["median_gain"] == 2.5 and planted["min_gain"] == 1.7
    assert null["datasets"] == 2 and null["false_alarm"] == 0.5
    # why nothing was named, where the reason says something about the design
    assert planted["finite_size"] == 0.2 and planted["not_separated"] == 0.0
    assert null["not_separated"] == 0.5 and null["finite_size"] == 0.0
    assert (tmp_path / "power.png").stat().st_size > 10_000


def test_the_power_table_needs_a_power_run(tmp_path, capsys):
    assert diagnosis_study.main(["power-table", "--out", str(tmp_path)]) == 2
    assert "power_runs.csv" in capsys.readouterr().err


def _summary(rows):
    import pandas as pd

    return pd.DataFrame(rows, columns=["candidate", "value", "datasets", "right_cause", "false_alarm"])


def test_dem_rates_far_from_the_emulators_differ_and_close_ones_are_consistent():
    from post.diagnosis_power import compare_power

    emulated = _summary([["pp_restitution", 0.5, 1000, 0.947, None], ["none", None, 1000, None, 0.0]])
    # 1 of 10 DEM datasets named where the emulator names 947 of 1000: Fisher p about 1e-9
    far = compare_power(emulated, _summary([["pp_restitution", 0.5, 10, 0.1, None], ["none", None, 10, None, 0.0]]))
    right = far[far["share"] == "right_cause"].iloc[0]
    assert right["verdict"] == "differ" and right["fisher_p"] < 1e-6
    assert far[far["share"] == "false_alarm"].iloc[0]["verdict"] == "consistent"
    # 5 of 5: consistent, and the DEM interval's half-width says how much that resolves
    close = compare_power(emulated, _summary([["pp_restitution", 0.5, 5, 1.0, None]]))
    row = close.iloc[0]
    assert row["verdict"] == "consistent" and row["dem_low"] < 0.5 and 0.2 < row["resolution"] < 0.3


def test_a_dem_magnitude_the_emulator_did_not_draw_is_refused():
    from post.diagnosis_power import compare_power

    emulated = _summary([["pp_restitution", 0.5, 1000, 0.947, None]])
    with pytest.raises(ValueError, match="pp_restitution at 0.6 has no emulated row"):
        compare_power(emulated, _summary([["pp_restitution", 0.6, 5, 0.8, None]]))
