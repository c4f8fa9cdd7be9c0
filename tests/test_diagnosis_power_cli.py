"""The diagnosis's command-line guards: the power command refuses a design that could never name what it
plants, before any run; a proposed measurement that separates nothing is not recommended."""

from post import diagnosis_study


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


def test_a_proposal_below_one_noise_unit_decides_nothing():
    assert diagnosis_study.proposal_verdict(1.0, False) == (True, None)
    resolves, why = diagnosis_study.proposal_verdict(0.3, False)
    assert not resolves and "one unit of noise" in why and "heap_proposals is off" in why
    resolves, why = diagnosis_study.proposal_verdict(0.3, True)
    assert not resolves and "heap_proposals" not in why
