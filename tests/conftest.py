"""Shared fixtures: the project root, and skips for what a machine lacks."""

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


#: What a copy of the workflow needs (the package itself is installed from the project).
PROJECT_PARTS = ["Snakefile", "rules", "decks", "templates", "profiles"]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def copy_project(dest: Path) -> Path:
    """Copy the workflow's files into ``dest`` (for tests that edit tables or run Snakemake)."""
    for part in PROJECT_PARTS:
        source = ROOT / part
        (shutil.copytree if source.is_dir() else shutil.copy)(source, dest / part)
    return dest


def pytest_collection_modifyitems(config, items):
    if shutil.which("liggghts") is None:
        skip = pytest.mark.skip(reason="liggghts not installed (bash setup.sh install)")
        for item in items:
            if "liggghts" in item.keywords:
                item.add_marker(skip)
