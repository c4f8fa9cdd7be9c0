"""Shared fixtures: the project root, and skips for what a machine lacks."""

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def pytest_collection_modifyitems(config, items):
    if shutil.which("liggghts") is None:
        skip = pytest.mark.skip(reason="liggghts not installed (bash setup.sh install)")
        for item in items:
            if "liggghts" in item.keywords:
                item.add_marker(skip)
