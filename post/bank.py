"""The run bank: finished simulations kept in the repository, so that no heap is computed twice.

    python -m post.bank status [--bank DIR]                 entries, stale ones, size
    python -m post.bank add --runs DIR [--bank DIR]         bank every finished run under a run cache
    python -m post.bank verify --count N --seed S [--kinds drop heap] [--max-particles N] [--prefix M]
                                                            run N banked runs again, compare (and the
                                                            start of M larger heaps, by fingerprint)

An entry (``bank/runs/<kind>/<key[:2]>/<key>.json``, text) holds one finished run's observables and
its cost, never its dumps. Its key is the SHA-256 of everything that determines the observables:
the run's deck key (`post.diagnosis_runs.Job.key`: the template context, the funnel and the
templates' text), the measurement's parameters that turn a dump into observables (the cut fraction
and the operators' disagreement threshold), the measurement code's version
(`MEASUREMENT_VERSION`), the LIGGGHTS build (the banner of the ``liggghts`` binary) and the rank
count (in the deck's context). A run whose key is in the bank is not run again
(`post.diagnosis_runs.execute`); an entry whose recorded parts no longer match (another build,
another measurement version) is stale: never used, and listed by ``status``.

The measurement code's version is a number, raised whenever a change alters what the code reads
off a dump; `tests/test_bank.py` re-measures the bank's reference states (``bank/reference``: the
final particles of banked runs, float32) with the current code and requires the banked
observables, so a change of behaviour without a new version fails the suite.

Verified, not trusted: ``verify`` runs banked runs again, chosen by a seed, and requires the same
observables (LIGGGHTS runs here are bit-reproducible: the same deck gives the same dump, measured).
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import os
import random
import subprocess
import sys
from datetime import date
from pathlib import Path

__all__ = ["MEASUREMENT_VERSION", "liggghts_build", "bank_key", "entry_path", "entry_of_job", "lookup", "entry_of", "status",
           "add_from_runs", "verify", "choose_prefix", "verify_prefix", "trajectory_of", "TRAJECTORY_STEPS",
           "DEFAULT_BANK", "main"]

#: Raised whenever the code that turns a dump into observables changes what it reads (see module doc).
MEASUREMENT_VERSION = 1
DEFAULT_BANK = Path(__file__).resolve().parent.parent / "bank"
#: A heap's entry keeps its thermo rows up to this step (`post.liggghts.thermo_rows`): its trajectory's
#: fingerprint, which `verify_prefix` compares with a run of the same deck stopped there (a heap too
#: large to run again whole in CI: the fill of a 6000-particle default heap is about 20,600 steps).
TRAJECTORY_STEPS = 20000
#: The payload fields of a job that choose how its dump is measured (the rest is in its deck key).
MEASUREMENT_FIELDS = ("cut_fraction", "disagreement_deg")


@functools.lru_cache(maxsize=1)
def liggghts_build() -> str:
    """The first line the ``liggghts`` binary prints (its version and compile stamp); '' if absent."""
    try:
        out = subprocess.run(["liggghts", "-log", "none", "-nocite"], input="", capture_output=True, text=True,
                             timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return ""
    return next((line.strip() for line in out.splitlines() if line.startswith("LIGGGHTS")), "")


def measurement_of(job) -> dict:
    """What turns the job's dump into observables: its measurement parameters and the code's version."""
    return {"version": MEASUREMENT_VERSION, **{k: job.payload.get(k) for k in MEASUREMENT_FIELDS if k in job.payload}}


def bank_key(job, build: str | None = None) -> str:
    """SHA-256 of the job's deck key, its measurement, the LIGGGHTS build and its rank count."""
    ranks = job.payload.get("context", {}).get("ranks", 1) if job.kind == "heap" else 1
    content = {"job": job.key, "kind": job.kind, "measurement": measurement_of(job),
               "liggghts": liggghts_build() if build is None else build, "ranks": ranks}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


def entry_path(bank: Path, kind: str, key: str) -> Path:
    return Path(bank) / "runs" / f"{kind}s" / key[:2] / f"{key}.json"


def enabled(bank: Path | None) -> Path | None:
    """The bank to use: ``bank`` if given, else $DEM_BANK, else the repository's ``bank/`` (if it
    exists); none when $DEM_BANK is set to 'off'."""
    env = os.environ.get("DEM_BANK")
    if env == "off":
        return None
    path = Path(bank) if bank else Path(env) if env else DEFAULT_BANK
    return path if path.is_dir() else None


def entry_of_job(job, bank: Path | None = None) -> dict | None:
    """The whole bank entry of ``job`` (observables, cost, payload), or None when it is not banked."""
    root = enabled(bank)
    if root is None:
        return None
    key = bank_key(job)
    path = entry_path(root, job.kind, key)
    if not path.exists():
        return None
    entry = json.loads(path.read_text())
    return entry if entry.get("bank_key") == key else None


def lookup(job, bank: Path | None = None) -> dict | None:
    """The banked observables of ``job`` (base units), or None when it is not banked."""
    entry = entry_of_job(job, bank)
    return None if entry is None else entry["observables"]


def entry_of(job, observables: dict, cost: dict, trajectory: list[str] | None = None) -> dict:
    """The bank entry of a finished run: key, observables, cost, what was measured how, the
    job's payload (to run it again: ``verify``) and, for a heap, its ``trajectory`` fingerprint
    (thermo rows up to `TRAJECTORY_STEPS`)."""
    p = job.payload
    describe = {"label": p.get("label"), "seed": p.get("seed"),
                **({"particles": p["context"]["n_particles"]} if job.kind == "heap" else {})}
    return {"bank_key": bank_key(job), "job_key": job.key, "kind": job.kind, **describe,
            "observables": observables, "cost": cost, "measurement": measurement_of(job),
            "liggghts": liggghts_build(), "ranks": p.get("context", {}).get("ranks", 1),
            "recorded": date.today().isoformat(), "payload": p,
            **({"trajectory": trajectory} if trajectory else {})}


def trajectory_of(workdir: Path) -> list[str] | None:
    """A finished heap's fingerprint from its screen (None without one)."""
    from post import liggghts

    screen = Path(workdir) / "screen.txt"
    return liggghts.thermo_rows(screen.read_text(errors="replace"), TRAJECTORY_STEPS) if screen.exists() else None


def entries(bank: Path) -> list[tuple[Path, dict]]:
    return [(p, json.loads(p.read_text())) for p in sorted((Path(bank) / "runs").glob("*/*/*.json"))]


def is_stale(entry: dict, build: str | None = None) -> str | None:
    """Why an entry can no longer be used (another build, another measurement version, a deck that
    no longer renders to its key), or None."""
    build = liggghts_build() if build is None else build
    if entry.get("measurement", {}).get("version") != MEASUREMENT_VERSION:
        return f"measurement version {entry.get('measurement', {}).get('version')} (now {MEASUREMENT_VERSION})"
    if entry.get("liggghts") != build:
        return f"LIGGGHTS build {entry.get('liggghts')!r} (this machine: {build!r})"
    try:
        job_of(entry, Path("."))
    except StaleEntry as err:
        return str(err)
    return None


def status(bank: Path) -> dict:
    """Entries by kind, the stale ones with their reason, and the bank's size in bytes."""
    rows = entries(bank)
    build = liggghts_build()
    stale = [(p, why) for p, e in rows if (why := is_stale(e, build))]
    kinds: dict[str, int] = {}
    for _, e in rows:
        kinds[e["kind"]] = kinds.get(e["kind"], 0) + 1
    size = sum(p.stat().st_size for p in Path(bank).rglob("*") if p.is_file())
    return {"entries": len(rows), "by_kind": kinds, "stale": [(str(p), why) for p, why in stale], "bytes": size,
            "core_s": sum(e.get("cost", {}).get("core_s") or 0.0 for _, e in rows)}


def add_from_runs(runs: Path, bank: Path) -> int:
    """Bank every finished run under a run cache (``observables.json`` with its ``bank`` record,
    written by `post.diagnosis_runs.execute`); returns how many entries were written."""
    n = 0
    for done in sorted(Path(runs).glob("*/*/observables.json")):
        rec = json.loads(done.read_text())
        entry = rec.get("bank")
        if not entry:
            continue
        if entry["kind"] == "heap" and "trajectory" not in entry:   # a run banked before fingerprints
            trajectory = trajectory_of(done.parent)
            if trajectory:
                entry["trajectory"] = trajectory
        path = entry_path(bank, entry["kind"], entry["bank_key"])
        path.parent.mkdir(parents=True, exist_ok=True)
        # key order kept: a template iterates the context's mappings (the deck's text depends on it)
        path.write_text(json.dumps(entry, indent=1) + "\n")
        n += 1
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m post.bank", description=__doc__.split("\n\n")[0])
    ap.add_argument("--bank", type=Path, default=DEFAULT_BANK)
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("status", help="entries, stale ones, size")
    a = sub.add_parser("add", help="bank every finished run under a run cache")
    a.add_argument("--runs", type=Path, required=True)
    v = sub.add_parser("verify", help="run banked runs again and compare their observables")
    v.add_argument("--count", type=int, default=2)
    v.add_argument("--seed", type=int, required=True)
    v.add_argument("--kinds", nargs="+", default=["drop", "heap"])
    v.add_argument("--max-particles", type=int, default=6000)
    v.add_argument("--workdir", type=Path, required=True)
    v.add_argument("--prefix", type=int, default=0, metavar="N",
                   help="also N heaps above --max-particles, of planted datasets first, by their trajectory's start")
    r = sub.add_parser("reference", help="keep a banked heap's final particles as a reference state")
    r.add_argument("--run", type=Path, required=True, help="the heap's run directory (final.vtk, observables.json)")
    r.add_argument("--name", required=True)
    args = ap.parse_args(argv)
    if args.command == "reference":
        print(save_reference(args.bank, args.name, args.run))
        return 0
    if args.command == "status":
        s = status(args.bank)
        print(f"{args.bank}: {s['entries']} entries ({', '.join(f'{k} {v}' for k, v in sorted(s['by_kind'].items())) or 'none'}), "
              f"{len(s['stale'])} stale, {s['bytes'] / 1024:.1f} kB, {s['core_s'] / 3600:.2f} core-hours of runs")
        for p, why in s["stale"]:
            print(f"  stale: {p}: {why}")
        return 0
    if args.command == "add":
        print(f"{add_from_runs(args.runs, args.bank)} runs banked from {args.runs}")
        return 0
    code = verify(args.bank, args.count, args.seed, args.kinds, args.max_particles, args.workdir)
    if args.prefix:
        code = max(code, verify_prefix(args.bank, args.prefix, args.seed, args.max_particles, args.workdir))
    return code


def job_of(entry: dict, workdir: Path):
    """The job an entry records (its payload), to run again in ``workdir``; raises `StaleEntry`
    when the payload no longer renders the entry's deck key (a template changed)."""
    # here, not at the top: post.diagnosis_runs imports this module (a run is looked up in the bank)
    from post import diagnosis_runs as dr

    payload = entry["payload"]
    if entry["kind"] == "heap":
        key = dr._key("heap", {"context": payload["context"], "funnel": payload["funnel"]}, ("heap.in.j2", "_contact.j2"))
    else:
        from post import restitution

        context = restitution.drop_context(payload["bead"], payload["base"], payload["e"], payload["drop"],
                                           payload["contact"])
        key = dr._key("drop", context, ("drop.in.j2", "_contact.j2"))
    if key != entry["job_key"]:
        raise StaleEntry(f"{entry['bank_key']}: its deck no longer renders to the banked key (a template changed)")
    return dr.Job(entry["kind"], key, str(Path(workdir) / entry["kind"] / entry["bank_key"][:16]), payload)


class StaleEntry(ValueError):
    """A banked entry that can no longer be used."""


def choose(bank: Path, count: int, seed: int, kinds, max_particles: int) -> list[tuple[Path, dict]]:
    """``count`` entries drawn by ``seed``, at least one of each kind in ``kinds`` where the bank has
    one (heaps of at most ``max_particles``), so the choice is the seed's, not the reader's."""
    rng = random.Random(seed)
    pool = [(p, e) for p, e in entries(bank) if e["kind"] in kinds and not is_stale(e)
            and (e["kind"] != "heap" or e.get("particles", 0) <= max_particles)]
    chosen = []
    for kind in kinds:
        of_kind = [pe for pe in pool if pe[1]["kind"] == kind]
        if of_kind:
            chosen.append(rng.choice(of_kind))
    rest = [pe for pe in pool if pe not in chosen]
    rng.shuffle(rest)
    return chosen + rest[:max(0, count - len(chosen))]


def verify(bank: Path, count: int, seed: int, kinds, max_particles: int, workdir: Path) -> int:
    """Run ``count`` banked runs again (`choose`) with the bank off and require the same observables
    (exactly: the runs are bit-reproducible). Exit code 1 on any difference, 0 otherwise."""
    from post import diagnosis_runs as dr

    chosen = choose(bank, count, seed, kinds, max_particles)
    if not chosen:
        print(f"bank verify: no usable entry of kinds {list(kinds)} in {bank}", file=sys.stderr)
        return 1
    failures = 0
    previous = os.environ.get("DEM_BANK")
    os.environ["DEM_BANK"] = "off"
    try:
        for path, entry in chosen:
            job = job_of(entry, workdir)
            obs, _ = dr.execute(job)
            diff = {k: (entry["observables"][k], obs.get(k)) for k in entry["observables"]
                    if obs.get(k) != entry["observables"][k]}
            print(f"bank verify: {entry['kind']} {entry.get('label', '')} seed {entry.get('seed')}: "
                  + ("same observables" if not diff else f"DIFFERENT {diff}"), flush=True)
            failures += bool(diff)
    finally:
        if previous is None:
            os.environ.pop("DEM_BANK", None)
        else:
            os.environ["DEM_BANK"] = previous
    return 1 if failures else 0



def choose_prefix(bank: Path, count: int, seed: int, min_particles: int) -> list[tuple[Path, dict]]:
    """``count`` heaps with a fingerprint and more than ``min_particles``, drawn by ``seed``: heaps of
    synthetic (planted) datasets first (seed at or above `post.diagnosis_runs.SYNTHETIC_SEED_BASE`),
    then the rest."""
    from post.diagnosis_runs import SYNTHETIC_SEED_BASE

    rng = random.Random(seed)
    pool = [(p, e) for p, e in entries(bank) if e["kind"] == "heap" and e.get("trajectory") and not is_stale(e)
            and e.get("particles", 0) > min_particles]
    planted = [pe for pe in pool if (pe[1].get("seed") or 0) >= SYNTHETIC_SEED_BASE]
    rest = [pe for pe in pool if pe not in planted]
    rng.shuffle(planted)
    rng.shuffle(rest)
    return (planted + rest)[:count]


def verify_prefix(bank: Path, count: int, seed: int, min_particles: int, workdir: Path) -> int:
    """Run the start of ``count`` large banked heaps again (`choose_prefix`; up to
    `TRAJECTORY_STEPS`) and require their fingerprints exactly. What it verifies: that the payload
    renders the banked deck (the key), and that this LIGGGHTS build follows the same trajectory
    from it; the measurement of a final state is verified by the reference states, and whole runs
    by `verify`. Exit code 1 on any difference or when no heap has a fingerprint."""
    from post import heap

    chosen = choose_prefix(bank, count, seed, min_particles)
    if not chosen:
        print(f"bank verify: no heap above {min_particles} particles with a fingerprint in {bank}", file=sys.stderr)
        return 1
    failures = 0
    for _, entry in chosen:
        job = job_of(entry, workdir)
        p = job.payload
        rows = heap.trajectory_prefix(Path(job.workdir), p["context"], p["funnel"], TRAJECTORY_STEPS)
        banked = entry["trajectory"]
        first = next((i for i, (a, b) in enumerate(zip(banked, rows)) if a != b), None)
        same = first is None and len(rows) == len(banked)
        print(f"bank verify: heap {entry.get('label', '')} of {entry.get('particles')} particles seed "
              f"{entry.get('seed')}: " + (f"same trajectory to step {rows[-1].split()[0]} ({len(rows)} thermo rows)"
                                           if same else f"DIFFERENT trajectory at row {first}: banked "
                                           f"{banked[first] if first is not None else len(banked)!r}, now "
                                           f"{rows[first] if first is not None else len(rows)!r}"), flush=True)
        failures += not same
    return 1 if failures else 0


# --------------------------------------------------------------------------- reference states


def reference_dir(bank: Path) -> Path:
    return Path(bank) / "reference"


def save_reference(bank: Path, name: str, run_dir: Path) -> Path:
    """Keep a banked heap's final particles (``final.vtk`` of ``run_dir``, read as the measurement
    reads it) and its observables as a reference state of the measurement code (`check_references`)."""
    import numpy as np

    from post import diagnosis_runs as dr
    from post.dumps import read_dump

    rec = json.loads((Path(run_dir) / "observables.json").read_text())
    entry = rec["bank"]
    positions, radii, types = read_dump(Path(run_dir) / "final.vtk")
    out = reference_dir(bank)
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / f"{name}.npz", positions=positions, radii=radii, types=types)
    payload = {**{k: entry["payload"][k] for k in ("composition", "sand", "cut_fraction", "disagreement_deg", "label", "seed")},
               "context": {"types": entry["payload"]["context"]["types"]}}
    observables = dr.measure_heap_state(positions, radii, types, entry["payload"], name)
    (out / f"{name}.json").write_text(json.dumps({"bank_key": entry["bank_key"], "measurement_version": MEASUREMENT_VERSION,
                                                  "payload": payload, "observables": observables}, indent=1) + "\n")
    return out / f"{name}.npz"


def check_references(bank: Path) -> list[str]:
    """Re-measure every reference state with the current code; the differences from the recorded
    observables, one line each (none: the measurement still reads dumps as the bank's entries were
    read). A reference of another measurement version is skipped (its entries are stale anyway)."""
    import numpy as np

    from post import diagnosis_runs as dr

    problems = []
    for meta in sorted(reference_dir(bank).glob("*.json")):
        ref = json.loads(meta.read_text())
        if ref["measurement_version"] != MEASUREMENT_VERSION:
            continue
        state = np.load(meta.with_suffix(".npz"))
        now = dr.measure_heap_state(state["positions"], state["radii"], state["types"], ref["payload"], meta.stem)
        for k, v in ref["observables"].items():
            if now.get(k) is None or abs(now[k] - v) > 1e-12 * max(1.0, abs(v)):
                problems.append(f"{meta.stem}: {k} {v!r} banked, {now.get(k)!r} now")
    return problems


if __name__ == "__main__":
    sys.exit(main())
