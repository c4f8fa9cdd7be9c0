"""Atomic writes: a file appears under its final name only when complete.

A failed or killed step never leaves a result that looks finished (Snakemake also removes the
outputs of failed jobs; a kill can happen between its checks).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

__all__ = ["write_csv", "write_json"]


def _tmp(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    return path.with_name(f".{path.name}.tmp{os.getpid()}")


def write_csv(frame: pd.DataFrame, path: str | Path) -> None:
    """Write ``frame`` to ``path`` (no index) through a temporary file and a rename."""
    path = Path(path)
    tmp = _tmp(path)
    frame.to_csv(tmp, index=False)
    os.replace(tmp, path)


def write_json(data: dict, path: str | Path) -> None:
    """Write ``data`` as indented JSON to ``path`` through a temporary file and a rename."""
    path = Path(path)
    tmp = _tmp(path)
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)
