"""The figures' matplotlib, on one backend for every study.

Figures are written to files by batch jobs (a cluster node has no display), so the backend is the
non-interactive Agg, set before pyplot is first imported. matplotlib is imported on the first
figure, not with the module: a step that draws nothing does not pay for it.
"""

from __future__ import annotations

__all__ = ["pyplot"]


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (figures are written to files, never shown)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
