"""One way to run LIGGGHTS: render a deck from its template, run the real binary, check the run.

A run fails (`LiggghtsError`, with the tail of the screen output in the message) on a non-zero
exit, an ``ERROR`` line, lost atoms, NaN in the thermo output, or a time step that resolves the
contacts too coarsely: above the allowed fraction of the Rayleigh time (``ts[1]``) or of the Hertz
collision time at the fastest particle (``ts[2]``), or a step in which two particles can close
half the neighbour skin (``ts[3]`` of 0.5 or more); the columns of ``fix check/timestep/gran``.
LIGGGHTS loses its error messages on abort unless its screen goes to stdout, so the screen is
captured from stdout (``screen.txt``) and the log is kept beside it (``log.txt``).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import jinja2

__all__ = ["LiggghtsError", "RunResult", "render_deck", "run_liggghts", "parse_thermo", "TEMPLATES"]

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


class LiggghtsError(RuntimeError):
    """A LIGGGHTS run failed or produced an invalid result."""


@dataclass
class RunResult:
    """What a finished run left behind; ``thermo`` holds one dict of columns per ``run``."""

    workdir: Path
    screen: Path
    log: Path
    wall_time_s: float
    thermo: list[dict[str, list[float]]] = field(default_factory=list)
    launcher: str = "none"   # how the ranks were started: none (one rank), mpirun or srun

    def last(self, column: str) -> float:
        """The last value of a thermo column."""
        for block in reversed(self.thermo):
            if block.get(column):
                return block[column][-1]
        raise KeyError(column)


def render_deck(template: str, context: dict, path: str | Path) -> Path:
    """Render ``templates/<template>`` with ``context`` into ``path``; undefined names are errors."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["num"] = lambda x: repr(float(x)) if not float(x).is_integer() or abs(x) >= 1e6 else str(int(x))
    env.filters["nums"] = lambda xs: " ".join(env.filters["num"](x) for x in xs)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(env.get_template(template).render(**context))
    return path


def parse_thermo(text: str) -> list[dict[str, list[float]]]:
    """Thermo blocks of a LIGGGHTS screen/log: one {column: values} per ``run`` command."""
    blocks, columns = [], None
    for line in text.splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            columns = words
            blocks.append({c: [] for c in columns})
        elif columns and line.startswith("Loop time"):
            columns = None
        elif columns and len(words) == len(columns):
            try:
                values = [float(w) for w in words]
            except ValueError:
                continue
            for c, v in zip(columns, values):
                blocks[-1][c].append(v)
    return blocks


def thermo_rows(text: str, until_step: int) -> list[str]:
    """The thermo rows of a LIGGGHTS screen as printed (whitespace-normalised), in order, up to the
    first row at or past ``until_step``: a run's trajectory fingerprint, compared exactly (the runs
    are bit-reproducible, and the rows print 8 significant digits of the kinetic energies)."""
    rows, columns = [], None
    for line in text.splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            columns = words
        elif columns and line.startswith("Loop time"):
            columns = None
        elif columns and len(words) == len(columns) and words[0].isdigit():
            rows.append(" ".join(words))
            if int(words[0]) >= until_step:
                break
    return rows


def _environment(ranks: int) -> dict[str, str]:
    """The environment a LIGGGHTS run of ``ranks`` MPI ranks gets."""
    env = dict(os.environ, OMPI_MCA_rmaps_base_oversubscribe="1")
    if ranks <= 1:
        # one process, no launcher: a plain singleton. Inside a SLURM step Open MPI would otherwise
        # see the step's variables and demand PMI wiring that a single process does not need
        env = {k: v for k, v in env.items() if not k.startswith(("SLURM_", "PMIX_", "PMI_"))}
    return env


def run_until_step(deck: str | Path, until_step: int, ranks: int = 1) -> list[str]:
    """Run ``deck`` in its directory only until its screen prints a thermo row at or past
    ``until_step``, then stop it; returns `thermo_rows` up to there (the screen in screen.txt).
    Raises `LiggghtsError` when the run ends (or errs) before reaching the step."""
    deck = Path(deck).resolve()
    workdir = deck.parent
    screen, log = workdir / "screen.txt", workdir / "log.txt"
    env = _environment(ranks)
    reached = False
    with open(screen, "w") as out:
        proc = subprocess.Popen(_command(deck, log, ranks), cwd=workdir, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, errors="replace", env=env)
        try:
            columns = None
            for line in proc.stdout:
                out.write(line)
                words = line.split()
                if words[:1] == ["Step"]:
                    columns = words
                elif columns and len(words) == len(columns) and words[0].isdigit() and int(words[0]) >= until_step:
                    reached = True
                    break
        finally:
            proc.kill()
            proc.wait()
    text = screen.read_text(errors="replace")
    if not reached:
        raise LiggghtsError(f"LIGGGHTS run {deck} ended before step {until_step}\n--- last lines of {screen} ---\n"
                            f"{_tail(screen)}")
    return thermo_rows(text, until_step)


def mpi_launcher(ranks: int, environ: Mapping[str, str] | None = None) -> list[str]:
    """The command prefix that starts ``ranks`` MPI processes: none for one rank; ``srun`` in a
    SLURM job's batch script (an MPI job: the job's own tasks and the cluster's MPI wiring;
    ``DEM_SRUN_MPI`` sets ``--mpi`` where the site's default does not fit Open MPI); ``mpirun``
    everywhere else, also inside a job step (``SLURM_STEP_ID`` set: a step already holds the job's
    CPUs, and a nested srun would wait for them). ``DEM_MPI_LAUNCHER=mpirun`` or ``srun`` overrides.

    The task count is not read from the environment: Snakemake's SLURM job step removes the
    ``SLURM_*`` variables except the job's identity before it runs an MPI job's command."""
    environ = os.environ if environ is None else environ
    if ranks <= 1:
        return []
    in_batch = bool(environ.get("SLURM_JOB_ID")) and not environ.get("SLURM_STEP_ID")
    choice = environ.get("DEM_MPI_LAUNCHER") or ("srun" if in_batch and shutil.which("srun") else "mpirun")
    if choice not in ("srun", "mpirun"):
        raise LiggghtsError(f"DEM_MPI_LAUNCHER is {choice!r}: srun or mpirun")
    if choice == "srun":
        srun = ["srun", f"--ntasks={ranks}", "--cpus-per-task=1", "--kill-on-bad-exit=1"]
        return srun + ([f"--mpi={environ['DEM_SRUN_MPI']}"] if environ.get("DEM_SRUN_MPI") else [])
    mpirun = ["mpirun", "-np", str(ranks)]
    if os.geteuid() == 0:
        mpirun.append("--allow-run-as-root")
    return mpirun


def _command(deck: Path, log: Path, ranks: int) -> list[str]:
    binary = shutil.which("liggghts")
    if binary is None:
        raise LiggghtsError("liggghts not found on PATH (apt-get install liggghts)")
    cmd = mpi_launcher(ranks) + [binary, "-in", deck.name, "-log", log.name, "-nocite"]
    return ["stdbuf", "-o0", "-e0"] + cmd if shutil.which("stdbuf") else cmd


def _tail(path: Path, lines: int = 25) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return "(no output)"


def run_liggghts(
    deck: str | Path,
    ranks: int = 1,
    rayleigh_limit: float | None = None,
    hertz_limit: float | None = None,
    expected_atoms: int | None = None,
    progress_every_s: float = 30.0,
    label: str = "",
    describe: Callable[[dict, set], str] | None = None,
) -> RunResult:
    """Run ``deck`` with LIGGGHTS in the deck's own directory and check the run.

    ``rayleigh_limit`` is the largest allowed time step as a fraction of the Rayleigh time
    (checked against the ``ts[1]`` thermo column when the deck prints it), ``hertz_limit`` the
    largest allowed fraction of the Hertz time (``ts[2]``: 1 / hertz_limit steps per collision at
    the fastest particle's speed); a ``ts[3]`` column of 0.5 or more always fails; ``expected_atoms``
    is checked against the last ``Atoms`` column. Every ``progress_every_s`` seconds the latest
    thermo line goes to stderr, so a long run shows progress: as ``describe(values, marker)`` words it
    when given (``values`` the thermo columns by their printed names, ``markers`` the set of the
    upper-case words that started a screen line so far, such as ``HEAP_FILLED``), else as the raw line.
    """
    deck = Path(deck).resolve()
    workdir = deck.parent
    screen, log = workdir / "screen.txt", workdir / "log.txt"
    env = _environment(ranks)
    start = last_report = time.monotonic()
    last_line = ""
    with open(screen, "w") as out:
        proc = subprocess.Popen(
            _command(deck, log, ranks), cwd=workdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, errors="replace", env=env,
        )
        try:
            header, markers = [], set()
            for line in proc.stdout:
                out.write(line)
                words = line.split()
                if words and words[0] == "Step":
                    header = words
                elif words and words[0].isdigit() and len(words) > 2:
                    last_line = line.strip()
                elif words and re.fullmatch(r"[A-Z][A-Z_]+", words[0]):
                    markers.add(words[0])
                if progress_every_s and time.monotonic() - last_report > progress_every_s and last_line:
                    text = last_line
                    if describe and header:
                        try:
                            text = describe(dict(zip(header, map(float, last_line.split()))), markers)
                        except (ValueError, KeyError):
                            pass   # a line that is not a thermo row of this header: print it raw
                    print(f"[{label or deck.name} {time.monotonic() - start:.0f} s] {text}", file=sys.stderr, flush=True)
                    last_report = time.monotonic()
            code = proc.wait()
        except BaseException:
            proc.kill()
            proc.wait()
            raise
    wall = time.monotonic() - start
    text = screen.read_text(errors="replace")

    def fail(why: str) -> None:
        raise LiggghtsError(f"LIGGGHTS run {deck} failed: {why}\n--- last lines of {screen} ---\n{_tail(screen)}")

    errors = [line for line in text.splitlines() if line.lstrip().startswith("ERROR")]
    if errors:
        fail(errors[0].strip())
    if code != 0:
        fail(f"exit status {code}")
    thermo = parse_thermo(text)
    for block in thermo:
        for column, values in block.items():
            if any(math.isnan(v) or math.isinf(v) for v in values):
                fail(f"NaN or inf in thermo column {column!r}")
    result = RunResult(workdir, screen, log, wall, thermo, (mpi_launcher(ranks) or ["none"])[0])
    if rayleigh_limit is not None:
        fractions = [v for block in thermo for v in block.get("ts[1]", [])]
        if fractions and max(fractions) > rayleigh_limit:
            fail(f"time step is {max(fractions):.3g} of the Rayleigh time, above the limit {rayleigh_limit}")
    if hertz_limit is not None:
        fractions = [v for block in thermo for v in block.get("ts[2]", [])]
        if fractions and max(fractions) > hertz_limit:
            fail(f"time step is {max(fractions):.3g} of the Hertz collision time at the fastest particle "
                 f"({1 / max(fractions):.1f} steps per collision), above the limit {hertz_limit} "
                 f"(at least {1 / hertz_limit:.0f} steps)")
    # ts[3]: the distance two particles can close in one step (twice the fastest speed times dt)
    # over the skin; LIGGGHTS warns from 0.5 on (the half skin each particle may use up)
    skin = [v for block in thermo for v in block.get("ts[3]", [])]
    if skin and max(skin) >= 0.5:
        fail(f"two particles can close {max(skin):.3g} of the neighbour skin in one step (0.5 or more: "
             f"contacts can be missed); lower the time step or enlarge the skin")
    if expected_atoms is not None:
        try:
            atoms = int(result.last("Atoms"))
        except KeyError:
            atoms = None
        if atoms is not None and atoms != expected_atoms:
            fail(f"{atoms} atoms at the end, {expected_atoms} expected (particles lost)")
    return result
