"""Shared fixtures: the project root, and skips for what a machine lacks."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


#: What a copy of the workflow needs (the package itself is installed from the project).
PROJECT_PARTS = ["Snakefile", "rules", "decks", "templates", "profiles"]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def copy_project(dest: Path, restitution_from: Path | None = None) -> Path:
    """Copy the workflow's files into ``dest`` (created if missing; for tests that edit tables or run Snakemake).

    ``restitution_from``: a copy whose smoke restitution study has run (``smoke_restitution``); its
    results and Snakemake's records of them are copied too, so that the heaps and drops that read
    the calibrated restitution start from it instead of calibrating again.
    """
    dest.mkdir(parents=True, exist_ok=True)
    for part in PROJECT_PARTS:
        source = ROOT / part
        (shutil.copytree if source.is_dir() else shutil.copy)(source, dest / part)
    if restitution_from is not None:
        shutil.copytree(restitution_from / "results" / "smoke" / "restitution", dest / "results" / "smoke" / "restitution")
        metadata = restitution_from / ".snakemake" / "metadata"
        if metadata.is_dir():
            shutil.copytree(metadata, dest / ".snakemake" / "metadata")
    return dest


#: The smoke restitution study's outputs (the tables, the figures and the report's pages).
RESTITUTION_TARGETS = ["results/smoke/restitution/calibration.csv", "results/smoke/restitution/alpha_vs_zeta.csv",
                       "results/smoke/restitution/calibration.html",
                       "results/smoke/restitution/damping_consistency.html"]


@pytest.fixture(scope="session")
def smoke_restitution(tmp_path_factory) -> Path:
    """A copy of the project whose smoke restitution study has run, once for every workflow test
    (real Snakemake and LIGGGHTS drops). Tests read it and copy from it; none writes into it."""
    work = copy_project(tmp_path_factory.mktemp("restitution"))
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", *RESTITUTION_TARGETS,
                           "--config", "scale=smoke"], cwd=work, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return work


def run_snakemake(work: Path, *args: str, timeout: int = 1800) -> subprocess.CompletedProcess:
    """``snakemake --cores 2 ARGS`` in ``work``, its output captured."""
    return subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", *args], cwd=work,
                          capture_output=True, text=True, timeout=timeout)


def simulated_heaps(work: Path) -> list[str]:
    """The diagnosis's heaps that ran in ``work`` (a LIGGGHTS log beside them) rather than coming
    from the bank, by run directory name."""
    heaps = work / "results" / "diagnosis" / "runs" / "heaps"
    return sorted(p.parent.name for p in heaps.rglob("log.txt")) if heaps.exists() else []


def reran_restitution(proc: subprocess.CompletedProcess) -> bool:
    """Whether a Snakemake run started from ``smoke_restitution``'s results ran a drop again."""
    return "restitution_calibrate" in proc.stdout + proc.stderr or "restitution_sweep" in proc.stdout + proc.stderr


def report_entries(work: Path, targets: list[str], scale: str = "smoke") -> dict:
    """Build ``snakemake --report`` of ``targets`` in ``work``; its entries, path -> {"caption": html, ...}."""
    report = work / "report-check.html"
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--report", str(report), *targets,
                           "--config", f"scale={scale}"], cwd=work, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return report_results(report)


def report_results(report: Path) -> dict:
    """The entries of a built report: path -> {"caption": html, ...}."""
    html = report.read_text(errors="replace")
    # the report embeds its entries as a JS object literal: results = {"<path>": {..., "caption": ...}}
    start = html.find("results = {")
    assert start >= 0, "no results in the report"
    results, _ = json.JSONDecoder().raw_decode(html, start + len("results = "))
    return results


def report_gaps(work: Path, targets: list[str], studies: list[str], scale: str = "smoke") -> tuple[list[str], list[str]]:
    """Build ``snakemake --report`` of ``targets`` in ``work``; return (items, gaps): every figure
    (png, gif) and summary-table page (html) the run wrote under ``results/<scale>/<study>`` outside
    per-heap ``runs`` directories, and those the report lacks, holds without a caption, or holds
    without this run's numbers where the rule wrote a caption beside the figure (``*.caption.rst``)."""
    results = report_entries(work, targets, scale)
    items = sorted(p.relative_to(work).as_posix() for study in studies
                   for p in (work / "results" / scale / study).rglob("*")
                   if p.suffix in (".png", ".gif", ".html") and "runs" not in p.relative_to(work).parts)
    gaps = []
    for item in items:
        caption = str((results.get(item) or {}).get("caption") or "")
        if item not in results:
            gaps.append(f"{item}: not in the report")
        elif not caption.strip():
            gaps.append(f"{item}: no caption")
        elif "System Message" in caption:
            gaps.append(f"{item}: the caption is not valid reStructuredText (a docutils error in the page)")
        elif (item.endswith((".png", ".gif")) and (work / item).with_suffix(".caption.rst").exists()
              and "This run" not in caption):
            gaps.append(f"{item}: the caption lacks this run's numbers")
    return items, gaps


def pytest_collection_modifyitems(config, items):
    if shutil.which("liggghts") is None:
        skip = pytest.mark.skip(reason="liggghts not installed (bash setup.sh install)")
        for item in items:
            if "liggghts" in item.keywords:
                item.add_marker(skip)
