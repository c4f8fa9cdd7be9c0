"""Particle dumps of LIGGGHTS runs: centres, radii and types of every particle.

The one reader of the VTK files a run leaves (``final.vtk``, the snapshots), shared by the studies,
the bank and the repose command line. Its errors are :class:`DumpError`, a ``ValueError``: the
command lines refuse such a file with one line (post/cli.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["DumpError", "read_dump"]


class DumpError(ValueError):
    """A particle dump that cannot be read or holds no usable heap."""


def read_dump(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a LIGGGHTS particle dump.

    Accepts a legacy VTK file (``.vtk``, e.g. from ``dump custom/vtk``) or a
    VTK XML PolyData / UnstructuredGrid (``.vtp``, ``.vtu``) whose points are
    the particle centres, with a point array ``radius`` and optionally
    ``type``.

    Returns ``positions`` (N, 3) float64 m, ``radii`` (N,) float64 m and
    ``types`` (N,) int (all 0 when the dump has no ``type`` array).  Raises
    ``FileNotFoundError`` for a missing file and :class:`DumpError` for
    anything else that is not a usable dump.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix not in (".vtk", ".vtp", ".vtu"):
        raise DumpError(f"{path}: not a VTK dump (expected .vtk, .vtp or .vtu)")
    with open(path, "rb") as handle:
        head = handle.read(256)
    if suffix == ".vtk" and not head.startswith(b"# vtk DataFile"):
        raise DumpError(f"{path}: not a legacy VTK file (no '# vtk DataFile' header)")
    if suffix != ".vtk" and b"<VTKFile" not in head:
        raise DumpError(f"{path}: not a VTK XML file (no <VTKFile> element)")

    import pyvista as pv
    import vtk

    # VTK reports broken files on stderr itself; keep the CLI to one line.
    vtk.vtkObject.GlobalWarningDisplayOff()
    try:
        mesh = pv.read(str(path))
    except Exception as error:  # VTK readers raise assorted exception types
        raise DumpError(f"{path}: unreadable VTK file ({error})") from None
    finally:
        vtk.vtkObject.GlobalWarningDisplayOn()
    if not hasattr(mesh, "points") or mesh.points is None:
        raise DumpError(f"{path}: no particle positions")
    positions = np.asarray(mesh.points, dtype=np.float64).reshape(-1, 3)
    if len(positions) == 0:
        raise DumpError(f"{path}: no particles")
    if "radius" not in mesh.point_data:
        raise DumpError(f"{path}: no point array 'radius' (arrays: {list(mesh.point_data.keys())})")
    radii = np.asarray(mesh.point_data["radius"], dtype=np.float64).reshape(-1)
    if "type" in mesh.point_data:
        types = np.rint(np.asarray(mesh.point_data["type"], dtype=np.float64).reshape(-1)).astype(int)
    else:
        types = np.zeros(len(positions), dtype=int)
    if len(radii) != len(positions):
        raise DumpError(f"{path}: 'radius' has {len(radii)} values for {len(positions)} points")
    return positions, radii, types
