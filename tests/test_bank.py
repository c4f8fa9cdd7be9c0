"""post.bank: the committed run bank, its keys, staleness, the measurement's reference states, and
the verification that re-runs randomly drawn banked runs with the real LIGGGHTS binary."""

import json
import os
import shutil
from pathlib import Path

import pytest

from post import bank, diagnosis_study as ds

BANK = bank.DEFAULT_BANK


def _entries(kind=None):
    out = [(p, e) for p, e in bank.entries(BANK) if kind is None or e["kind"] == kind]
    assert out, f"the bank has no {kind or ''} entry"
    return out


def test_the_reference_states_are_read_as_the_bank_read_them():
    """The measurement code still reads the reference heaps (final particles of banked runs) as they
    were read when banked: a change of behaviour without a new MEASUREMENT_VERSION fails here. A
    mixture heap is among them (its segregation observables are measured too)."""
    refs = sorted((BANK / "reference").glob("*.json"))
    assert any(len(json.loads(p.read_text())["payload"]["composition"]) > 1 for p in refs)
    assert bank.check_references(BANK) == []


def test_a_banked_run_is_not_run_again(tmp_path):
    """A job whose key is banked returns the banked observables and runs nothing: its run directory
    is not even created."""
    for _, entry in (_entries("heap")[0], _entries("drop")[0]):
        job = bank.job_of(entry, tmp_path)
        obs, ran = ds.execute(job)
        assert not ran and obs == entry["observables"]
        assert not Path(job.workdir).exists()


def test_the_key_holds_what_determines_the_observables():
    _, entry = _entries("heap")[0]
    job = bank.job_of(entry, Path("."))
    build = entry["liggghts"]
    key = bank.bank_key(job, build)
    assert key == entry["bank_key"]            # the entry's key is its parts' hash
    changed = [ds.Job(job.kind, job.key, job.workdir, {**job.payload, "cut_fraction": 0.4}),
               ds.Job(job.kind, job.key, job.workdir, {**job.payload, "disagreement_deg": 3.0}),
               ds.Job(job.kind, job.key, job.workdir, {**job.payload, "context": {**job.payload["context"], "ranks": 2}}),
               ds.Job(job.kind, "0" * 64, job.workdir, job.payload)]
    keys = {bank.bank_key(j, build) for j in changed}
    assert key not in keys and len(keys) == len(changed)
    assert bank.bank_key(job, "LIGGGHTS (another build)") != key


@pytest.mark.parametrize("change", ["build", "measurement version"])
def test_a_stale_entry_is_listed_and_never_used(tmp_path, monkeypatch, change):
    """Another LIGGGHTS build or a new measurement version: every entry is stale (listed by
    ``status``, with the reason) and none is used (its key is no longer the job's)."""
    path, entry = _entries("heap")[0]
    job = bank.job_of(entry, tmp_path)
    assert bank.lookup(job) == entry["observables"]
    if change == "build":
        monkeypatch.setattr(bank, "liggghts_build", lambda: "LIGGGHTS (another build)")
    else:
        monkeypatch.setattr(bank, "MEASUREMENT_VERSION", bank.MEASUREMENT_VERSION + 1)
    assert bank.lookup(job) is None
    status = bank.status(BANK)
    assert len(status["stale"]) == status["entries"]
    assert all(change in why or (change == "build" and "LIGGGHTS build" in why) for _, why in status["stale"])
    assert not Path(job.workdir).exists()


def test_the_bank_is_text_and_small():
    status = bank.status(BANK)
    assert status["entries"] == len(list((BANK / "runs").glob("*/*/*.json")))
    assert status["bytes"] < 5 * 2**20
    assert not status["stale"], status["stale"]


@pytest.mark.liggghts
def test_randomly_drawn_banked_runs_run_again_to_the_same_observables(tmp_path, capsys):
    """Verified, not trusted: a banked drop and a banked heap (a smoke-scale heap, at most 1500
    particles: a default heap costs 4-5 minutes of the suite, a 24,000-particle one two hours),
    drawn by this run's own seed ($BANK_VERIFY_SEED to repeat a draw), run again with the bank off;
    the runs here are bit-reproducible, so the observables must be identical."""
    seed = int(os.environ.get("BANK_VERIFY_SEED", int.from_bytes(os.urandom(4), "little")))
    print(f"\nbank verification seed {seed} (BANK_VERIFY_SEED={seed} repeats this draw)")
    chosen = bank.choose(BANK, 2, seed, ("drop", "heap"), 1500)
    assert {e["kind"] for _, e in chosen} == {"drop", "heap"}
    assert bank.verify(BANK, 2, seed, ("drop", "heap"), 1500, tmp_path) == 0
    out = capsys.readouterr().out
    assert out.count("same observables") == 2 and "DIFFERENT" not in out


def _verify_seed() -> int:
    return int(os.environ.get("BANK_VERIFY_SEED", int.from_bytes(os.urandom(4), "little")))


def test_every_banked_heap_keeps_the_start_of_its_trajectory():
    heaps = _entries("heap")
    assert all(e.get("trajectory") for _, e in heaps), [p.name for p, e in heaps if not e.get("trajectory")]
    for _, e in heaps:
        steps = [int(row.split()[0]) for row in e["trajectory"]]
        assert steps == sorted(steps) and steps[-1] >= bank.TRAJECTORY_STEPS > steps[-2]


@pytest.mark.liggghts
def test_a_changed_trajectory_is_found_where_it_changes(tmp_path, capsys):
    """A copy of the bank with one smoke heap whose last fingerprint row is altered: the start of
    the run matches row by row up to there, and the altered row is reported."""
    path, entry = next((p, e) for p, e in _entries("heap") if e["particles"] <= 1500)
    copy = tmp_path / "bank"
    target = bank.entry_path(copy, "heap", entry["bank_key"])
    target.parent.mkdir(parents=True)
    altered = dict(entry, trajectory=entry["trajectory"][:-1] + [entry["trajectory"][-1].replace(" ", " 9", 1)])
    target.write_text(json.dumps(altered, indent=1))
    assert bank.verify_prefix(copy, 1, 0, 0, tmp_path / "work") == 1
    out = capsys.readouterr().out
    assert f"DIFFERENT trajectory at row {len(entry['trajectory']) - 1}" in out


@pytest.mark.liggghts
def test_a_large_banked_heap_of_a_planted_dataset_starts_on_its_banked_trajectory(tmp_path, capsys):
    """One heap larger than CI can run whole (above the smoke scale's 1500 particles), of a planted
    dataset (a truth's replicate: tests/truths/), drawn by this run's seed: its deck, rendered from
    the entry's payload, run to step bank.TRAJECTORY_STEPS, prints the banked thermo rows exactly."""
    seed = _verify_seed()
    print(f"\nbank verification seed {seed} (BANK_VERIFY_SEED={seed} repeats this draw)")
    (_, entry), = bank.choose_prefix(BANK, 1, seed, 1500)
    assert entry["seed"] >= ds.SYNTHETIC_SEED_BASE and entry["particles"] > 1500
    assert bank.verify_prefix(BANK, 1, seed, 1500, tmp_path) == 0
    assert "same trajectory to step" in capsys.readouterr().out
