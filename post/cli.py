"""The command lines' way of refusing: one line on stderr and exit status 2.

A refused input (a bad table, a measured-data file, a dump, a missing file, an unknown case) ends
like a bad command line, with argparse's own usage-error status 2, so a caller tells "nothing was
computed: fix the input" (2) from a result a command reports as failed (1, e.g. ``post.bank
verify`` finding different observables). The message is the error's own text, with no traceback.
"""

from __future__ import annotations

import sys

__all__ = ["USAGE_ERROR", "fail", "refuse"]

# argparse exits with 2 on a bad command line; a bad input file is the same kind of mistake
USAGE_ERROR = 2


def refuse(line: str) -> int:
    """Print ``line`` as it is on stderr and return :data:`USAGE_ERROR` (2), for ``main`` to return.

    For messages that lead with what they refuse (a file's path, the command's name)."""
    print(line, file=sys.stderr)
    return USAGE_ERROR


def fail(message: str, prog: str | None = None) -> int:
    """Print ``error: message`` on stderr (``prog: error: message`` with ``prog``, e.g. the command
    and its step) and return :data:`USAGE_ERROR` (2), for ``main`` to return."""
    return refuse(f"{prog}: error: {message}" if prog else f"error: {message}")
