"""The diagnosis's command-line guards: the power command refuses a design that could never name what it
plants, before any run; a proposed measurement that separates nothing is not recommended."""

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
