"""Funnel geometry of the heap experiment (paper Figure 6) as a surface mesh.

The funnel is a stack of truncated cones (frusta) around the vertical axis
x = y = 0.  The bottom opening (outlet) sits ``outlet_height`` above the glass
base at z = 0; each cone stands on the top rim of the previous one.  All
lengths are SI metres.  A geometry is a mapping as loaded from YAML, either the
``funnel`` section itself or a mapping holding it under the key ``funnel``::

    funnel:
      outlet_diameter: 0.015     # m
      outlet_height: 0.060       # m, outlet above the base
      cones:                     # bottom to top
        - {top_diameter: 0.030, height: 0.020}
        - {top_diameter: 0.070, height: 0.040}
      bands_per_cone: 4          # mesh bands along each cone's slant
      segments: 48               # mesh segments around the axis

The mesh is an open surface (no caps): particles are poured in at the top and
leave through the outlet.  LIGGGHTS reads it with
``fix mesh/surface file funnel.stl type 3``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

__all__ = [
    "validate_funnel",
    "funnel_profile",
    "funnel_mesh",
    "write_funnel_stl",
    "funnel_radius_at",
    "funnel_top_height",
    "funnel_volume",
    "insertion_cones",
    "extended_to_hold",
]


def _section(geometry: Mapping) -> Mapping:
    if not isinstance(geometry, Mapping):
        raise ValueError(f"funnel: expected a mapping, got {type(geometry).__name__}")
    funnel = geometry.get("funnel", geometry)
    if not isinstance(funnel, Mapping):
        raise ValueError(f"funnel: expected a mapping, got {type(funnel).__name__}")
    return funnel


def _number(mapping: Mapping, key: str, field: str) -> float:
    if key not in mapping:
        raise ValueError(f"{field}: missing")
    value = mapping[key]
    # bool is an int subclass; a YAML `yes` must not pass as a size
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{field}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{field}: must be finite, got {value!r}")
    return value


def _count(mapping: Mapping, key: str, field: str, minimum: int) -> int:
    if key not in mapping:
        raise ValueError(f"{field}: missing")
    value = mapping[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{field}: expected an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{field}: must be at least {minimum}, got {value}")
    return value


def validate_funnel(geometry: Mapping) -> None:
    """Check a funnel geometry; raise ``ValueError`` naming the offending field.

    Rejected: missing or non-numeric fields, zero or negative sizes, an outlet
    at or below the base (``outlet_height <= 0``), an empty ``cones`` list, and
    a cone whose top diameter is smaller than its bottom diameter (for the first
    cone, an outlet wider than its top).  Cylindrical pieces (equal diameters)
    are allowed.  Field names in messages look like ``funnel.cones[1].top_diameter``.
    """
    funnel = _section(geometry)
    outlet_diameter = _number(funnel, "outlet_diameter", "funnel.outlet_diameter")
    if outlet_diameter <= 0:
        raise ValueError(f"funnel.outlet_diameter: must be positive, got {outlet_diameter}")
    outlet_height = _number(funnel, "outlet_height", "funnel.outlet_height")
    if outlet_height <= 0:
        raise ValueError(
            f"funnel.outlet_height: the outlet must lie above the base (z > 0), got {outlet_height}"
        )
    cones = funnel.get("cones")
    if not isinstance(cones, (list, tuple)) or len(cones) == 0:
        raise ValueError("funnel.cones: at least one cone is required")
    bottom_diameter, bottom_name = outlet_diameter, "funnel.outlet_diameter"
    for i, cone in enumerate(cones):
        name = f"funnel.cones[{i}]"
        if not isinstance(cone, Mapping):
            raise ValueError(f"{name}: expected a mapping with top_diameter and height")
        top = _number(cone, "top_diameter", f"{name}.top_diameter")
        height = _number(cone, "height", f"{name}.height")
        if top <= 0:
            raise ValueError(f"{name}.top_diameter: must be positive, got {top}")
        if height <= 0:
            raise ValueError(f"{name}.height: must be positive, got {height}")
        if top < bottom_diameter:
            raise ValueError(
                f"{name}.top_diameter: {top} is narrower than the cone's bottom "
                f"({bottom_name} = {bottom_diameter}); a funnel widens upwards"
            )
        bottom_diameter, bottom_name = top, f"{name}.top_diameter"
    _count(funnel, "bands_per_cone", "funnel.bands_per_cone", 1)
    _count(funnel, "segments", "funnel.segments", 3)


def _rims(geometry: Mapping) -> tuple[np.ndarray, np.ndarray]:
    """Heights (m) and radii (m) of the outlet and of every cone's top rim, shape (n_cones + 1,)."""
    validate_funnel(geometry)
    funnel = _section(geometry)
    z = [float(funnel["outlet_height"])]
    r = [0.5 * float(funnel["outlet_diameter"])]
    for cone in funnel["cones"]:
        z.append(z[-1] + float(cone["height"]))
        r.append(0.5 * float(cone["top_diameter"]))
    return np.asarray(z), np.asarray(r)


def funnel_profile(geometry: Mapping) -> np.ndarray:
    """Meridian profile of the mesh, bottom to top: (n, 2) array of (radius, z) in metres.

    Each cone contributes ``bands_per_cone`` equal bands along its slant, so
    n = n_cones * bands_per_cone + 1.  These are the mesh's rings of vertices.
    """
    z_rim, r_rim = _rims(geometry)
    bands = int(_section(geometry)["bands_per_cone"])
    t = np.linspace(0.0, 1.0, bands + 1)
    pieces = [np.column_stack([r_rim[0:1], z_rim[0:1]])]
    for i in range(len(z_rim) - 1):
        r = r_rim[i] + t[1:] * (r_rim[i + 1] - r_rim[i])
        z = z_rim[i] + t[1:] * (z_rim[i + 1] - z_rim[i])
        pieces.append(np.column_stack([r, z]))
    return np.vstack(pieces)


def funnel_mesh(geometry: Mapping):
    """Open triangulated funnel surface, a ``pyvista.PolyData`` in metres (float64 points).

    The meridian profile (:func:`funnel_profile`) swept through ``segments``
    equal steps around the z axis forms a ``pyvista.StructuredGrid`` of quads
    (one ring of vertices per profile point, no caps); its surface is
    triangulated, the duplicated seam at 0 / 360 degrees merged, and the cell
    normals made consistent and pointing towards the axis (into the funnel,
    where the particles are).  Vertices lie exactly on the cone surfaces, so the
    mesh has ``n_profile * segments`` points and ``2 * segments *
    (n_profile - 1)`` triangles.
    """
    import pyvista as pv

    profile = funnel_profile(geometry)
    segments = int(_section(geometry)["segments"])
    # VTK's rotational extrusion would do the sweep too, but it returns float32
    # points, which puts the vertices ~1e-9 m off the cones.
    theta = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    radius, angle = np.meshgrid(profile[:, 0], theta, indexing="ij")
    height = np.repeat(profile[:, 1:2], theta.size, axis=1)
    grid = pv.StructuredGrid(radius * np.cos(angle), radius * np.sin(angle), height)
    surface = grid.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface")
    # The seam copies differ from the first meridian by rounding of cos/sin(2*pi);
    # merge them with an absolute tolerance far below any mesh edge.
    surface = surface.triangulate().clean(tolerance=1e-9 * float(profile[:, 0].min()), absolute=True)
    with_normals = surface.compute_normals(
        cell_normals=True, point_normals=False, consistent_normals=True, split_vertices=False
    )
    centres = with_normals.cell_centers().points
    outward = np.einsum("ij,ij->i", with_normals.cell_data["Normals"][:, :2], centres[:, :2])
    if np.sum(outward) > 0:
        with_normals = surface.compute_normals(
            cell_normals=True,
            point_normals=False,
            consistent_normals=True,
            split_vertices=False,
            flip_normals=True,
        )
    return with_normals


def write_funnel_stl(geometry: Mapping, path) -> Path:
    """Write the funnel mesh as an ASCII STL file in metres; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    funnel_mesh(geometry).save(str(path), binary=False)
    return path


def funnel_radius_at(geometry: Mapping, z):
    """Radius (m) of the funnel wall at height ``z`` (m above the base).

    ``z`` may be a scalar (returns a float) or an array (returns an array of
    the same shape).  NaN below the outlet or above the top rim.
    """
    z_rim, r_rim = _rims(geometry)
    z_arr = np.asarray(z, dtype=float)
    radius = np.interp(z_arr, z_rim, r_rim)
    radius = np.where((z_arr < z_rim[0]) | (z_arr > z_rim[-1]), np.nan, radius)
    return float(radius) if radius.ndim == 0 else radius


def funnel_top_height(geometry: Mapping) -> float:
    """Height (m above the base) of the funnel's top rim."""
    z_rim, _ = _rims(geometry)
    return float(z_rim[-1])


def funnel_volume(geometry: Mapping) -> float:
    """Inner volume (m^3) of the funnel: the sum of its frusta, pi*h/3*(R1^2 + R1*R2 + R2^2)."""
    z_rim, r_rim = _rims(geometry)
    h = np.diff(z_rim)
    r1, r2 = r_rim[:-1], r_rim[1:]
    return float(np.sum(np.pi * h / 3.0 * (r1 * r1 + r1 * r2 + r2 * r2)))


def insertion_cones(geometry: Mapping, clearance: float) -> list[tuple[float, float, float, float]]:
    """Cone pieces inside the funnel for LIGGGHTS ``region cone`` insertion.

    Returns one ``(z_bottom, z_top, r_bottom, r_top)`` tuple (m) per funnel
    cone, bottom to top.  Each wall is moved inwards by ``clearance`` (m)
    measured perpendicular to the wall, i.e. the radii shrink by
    ``clearance / cos(alpha)`` with alpha the wall's angle from the vertical;
    heights are unchanged.  Raises ``ValueError`` if the clearance is negative
    or closes a piece.
    """
    clearance = float(clearance)
    if not math.isfinite(clearance) or clearance < 0:
        raise ValueError(f"clearance: must be a non-negative length, got {clearance}")
    z_rim, r_rim = _rims(geometry)
    pieces = []
    for i in range(len(z_rim) - 1):
        height = z_rim[i + 1] - z_rim[i]
        shrink = clearance * math.hypot(height, r_rim[i + 1] - r_rim[i]) / height
        r_bottom, r_top = r_rim[i] - shrink, r_rim[i + 1] - shrink
        if r_bottom <= 0:
            raise ValueError(
                f"clearance: {clearance} m closes funnel.cones[{i}] "
                f"(bottom radius {r_rim[i]} m, radial shrink {shrink:.6g} m)"
            )
        pieces.append((float(z_rim[i]), float(z_rim[i + 1]), float(r_bottom), float(r_top)))
    return pieces


def extended_to_hold(geometry: Mapping, volume_factor: float) -> dict:
    """The funnel with its top cone extended along its own slope until the inner volume is
    ``volume_factor`` (>= 1) times the original's; the outlet and every lower cone are unchanged.

    A heap larger than the funnel was sized for (decks/repose.yaml ``funnel_capacity_particles``)
    needs a larger load: the outlet, which sets the discharge (Beverloo: the flow rate does not
    depend on the fill height), and the fall from it to the base stay as they are. Returns a new
    ``funnel`` mapping (lengths in m); ``volume_factor`` 1 returns an equal copy.
    """
    volume_factor = float(volume_factor)
    if not math.isfinite(volume_factor) or volume_factor < 1.0:
        raise ValueError(f"volume_factor: must be at least 1, got {volume_factor}")
    base = dict(_section(geometry))
    base["cones"] = [dict(c) for c in base["cones"]]
    target = volume_factor * funnel_volume(base)
    if volume_factor == 1.0:
        return base
    z_rim, r_rim = _rims(base)
    top = base["cones"][-1]
    r0, h0 = float(r_rim[-2]), float(top["height"])
    slope = (float(r_rim[-1]) - r0) / h0

    def with_height(h: float) -> dict:
        out = {**base, "cones": [dict(c) for c in base["cones"]]}
        out["cones"][-1] = {"top_diameter": 2.0 * (r0 + slope * h), "height": h}
        return out

    low, high = h0, h0
    while funnel_volume(with_height(high)) < target:
        high *= 2.0
    for _ in range(100):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if funnel_volume(with_height(mid)) < target else (low, mid)
    return with_height(high)
