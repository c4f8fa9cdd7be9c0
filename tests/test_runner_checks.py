"""The runner's own refusals and the heap cache, with real LIGGGHTS runs of tiny decks.

``post.liggghts.run_liggghts`` fails on NaN in the thermo output and on lost particles;
``post.heap.run_heap`` reuses a finished heap only when its deck is identical, and a heap killed
mid-run leaves nothing that looks finished.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from post import config, heap, liggghts

pytestmark = pytest.mark.liggghts

RESTITUTION = {"sand": 0.70, "rubber": 0.29}

TINY = """\
atom_style granular
atom_modify map array sort 0 0
boundary f f f
newton off
communicate single vel yes
units si
region box block -0.01 0.01 -0.01 0.01 -0.01 0.01 units box
create_box 1 box
create_atoms 1 single 0 0 0 units box
create_atoms 1 single 0.005 0 0 units box
set group all density 2500 diameter 0.002
fix integrate all nve/sphere
timestep 1e-6
{extra}
thermo_style custom step atoms {columns}
thermo 5
run 20
{after}
"""


def _deck(tmp_path, extra="", columns="", after=""):
    deck = tmp_path / "tiny.in"
    deck.write_text(TINY.format(extra=extra, columns=columns, after=after))
    return deck


def test_a_clean_tiny_deck_passes(tmp_path):
    run = liggghts.run_liggghts(_deck(tmp_path), expected_atoms=2, progress_every_s=0)
    assert run.last("Atoms") == 2


def test_nan_in_thermo_fails(tmp_path):
    # pow of a negative base: LIGGGHTS's variable parser returns NaN without an error
    deck = _deck(tmp_path, extra="variable bad equal (-1.0)^0.5", columns="v_bad")
    with pytest.raises(liggghts.LiggghtsError, match="NaN or inf in thermo column 'bad'"):
        liggghts.run_liggghts(deck, progress_every_s=0)


def test_lost_particles_fail(tmp_path):
    deck = _deck(tmp_path, after="region gone sphere 0.005 0 0 0.0015 units box\ndelete_atoms region gone\nrun 5")
    with pytest.raises(liggghts.LiggghtsError, match="1 atoms at the end, 2 expected"):
        liggghts.run_liggghts(deck, expected_atoms=2, progress_every_s=0)


@pytest.fixture(scope="module")
def small(root):
    tables = config.load_tables(root, "smoke")
    rep, mats = tables["repose"], tables["materials"]
    case = next(c for c in rep["cases"] if c["id"] == "rubber")

    def context(seed):
        return heap.heap_context(case, rep["heap"], rep["funnel"], mats, RESTITUTION, 300, seed=seed, ranks=1)

    return rep, context


def test_a_finished_heap_is_reused_only_for_the_same_deck(tmp_path, small):
    rep, context = small
    first = heap.run_heap(tmp_path, context(0), rep["funnel"], rep["heap"]["min_insert_fraction"])
    screen = tmp_path / "screen.txt"
    stamp = screen.stat().st_mtime_ns
    again = heap.run_heap(tmp_path, context(0), rep["funnel"], rep["heap"]["min_insert_fraction"])
    assert again == first and screen.stat().st_mtime_ns == stamp  # not run again
    other = heap.run_heap(tmp_path, context(1), rep["funnel"], rep["heap"]["min_insert_fraction"])
    assert other["deck_sha256"] != first["deck_sha256"]
    assert screen.stat().st_mtime_ns != stamp  # another deck: run again in place
    assert json.loads((tmp_path / "heap.json").read_text()) == other


def test_a_killed_heap_leaves_no_result(tmp_path, small, root):
    rep, context = small
    script = textwrap.dedent(f"""
        import json, sys
        from pathlib import Path
        from post import config, heap
        tables = config.load_tables({str(root)!r}, "smoke")
        rep, mats = tables["repose"], tables["materials"]
        case = next(c for c in rep["cases"] if c["id"] == "rubber")
        ctx = heap.heap_context(case, rep["heap"], rep["funnel"], mats, {RESTITUTION!r}, 300, seed=0, ranks=1)
        heap.run_heap(Path({str(tmp_path)!r}), ctx, rep["funnel"], 0.97)
    """)
    # a stale result from an earlier, different deck must not survive the restart either
    (tmp_path / "heap.json").write_text(json.dumps({"deck_sha256": "stale"}))
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=root, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    screen = tmp_path / "screen.txt"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (screen.exists() and screen.read_text(errors="replace").count("\n") > 60):
        time.sleep(0.2)
    assert proc.poll() is None, "the heap finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)  # the job and its LIGGGHTS process, as a scheduler would
    proc.wait()
    time.sleep(0.5)
    assert not (tmp_path / "heap.json").exists()
    # and a restart in the same directory runs it to completion
    done = heap.run_heap(tmp_path, context(0), rep["funnel"], 0.97)
    assert json.loads((tmp_path / "heap.json").read_text()) == done and (tmp_path / "final.vtk").exists()


def test_a_running_heap_reports_its_stage_in_words(tmp_path, small, capfd):
    rep, context = small
    ctx = context(2)
    heap.run_heap(tmp_path, ctx, rep["funnel"], rep["heap"]["min_insert_fraction"], progress_every_s=1e-6)
    lines = [line for line in capfd.readouterr().err.splitlines() if "settling threshold" in line]
    stages = [line.split("] ")[1].split(":")[0] for line in lines]
    # the fill comes first, then the discharge, never back
    assert stages[0] == "fill" and stages[-1] == "discharge"
    assert stages == sorted(stages, key=["fill", "discharge"].index)
    # before the insertion the row counts nothing; once inserted, every particle is in the funnel
    first, last = next(line for line in lines if " 0 particles" not in line), lines[-1]
    assert f"{ctx['n_particles']} particles, {ctx['n_particles']} in the funnel" in first
    assert " 0 in the funnel" in last
    # the run stops when the energy falls below the threshold: the last report is near or below it
    ratio = float(last.split("kinetic energy ")[1].split(" x")[0])
    assert ratio < 10


@pytest.mark.parametrize("environ, expected", [
    ({}, "mpirun"),                                                     # a workstation
    ({"SLURM_JOB_ID": "7", "SLURM_NTASKS": "2"}, "srun"),               # an MPI job of 2 tasks
    ({"SLURM_JOB_ID": "7"}, "srun"),                                    # the job step hides SLURM_NTASKS
    ({"SLURM_JOB_ID": "7", "SLURM_STEP_ID": "0"}, "mpirun"),           # inside a step: no nested srun
    ({"SLURM_JOB_ID": "7", "SLURM_NTASKS": "2", "DEM_SRUN_MPI": "pmix"}, "srun"),
    ({"SLURM_JOB_ID": "7", "DEM_MPI_LAUNCHER": "mpirun"}, "mpirun"),    # a site's override
    ({"DEM_MPI_LAUNCHER": "srun"}, "srun"),
])
def test_the_launcher_is_srun_only_in_a_slurm_batch_script(monkeypatch, environ, expected):
    # whether srun is installed is the machine's; the choice is the runner's (tests/test_slurm.py runs it for real)
    monkeypatch.setattr(liggghts.shutil, "which", lambda name: f"/usr/bin/{name}")
    command = liggghts.mpi_launcher(2, environ)
    assert command[0] == expected
    if expected == "srun":
        assert "--ntasks=2" in command and ("--mpi=pmix" in command) == ("DEM_SRUN_MPI" in environ)
    else:
        assert command[1:3] == ["-np", "2"]
    assert liggghts.mpi_launcher(1, environ) == []                       # one rank: no launcher


def test_an_unknown_launcher_is_refused():
    with pytest.raises(liggghts.LiggghtsError, match="DEM_MPI_LAUNCHER"):
        liggghts.mpi_launcher(2, {"DEM_MPI_LAUNCHER": "mpiexec.hydra"})
