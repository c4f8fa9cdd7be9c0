"""Atomic writes: a file appears under its final name only when complete.

A failed or killed step never leaves a result that looks finished (Snakemake also removes the
outputs of failed jobs; a kill can happen between its checks).
"""

from __future__ import annotations

import json
import math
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


def _strict(value):
    """NaN and infinities as null: strict JSON, which other tools than Python read."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    return value


def write_json(data: dict, path: str | Path) -> None:
    """Write ``data`` as indented, strict JSON (NaN as null) to ``path`` through a temporary file and a rename."""
    path = Path(path)
    tmp = _tmp(path)
    tmp.write_text(json.dumps(_strict(data), indent=2, allow_nan=False))
    os.replace(tmp, path)
