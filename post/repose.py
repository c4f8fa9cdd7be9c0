"""Angle of repose of a settled heap of spheres, by three methods.

Input everywhere: particle centres ``positions`` (N, 3) and ``radii`` (N,) in
metres of a heap resting on a horizontal base at ``z = base_z``, poured from a
funnel whose axis is the vertical line through ``center = (cx, cy)``.  Angles
are in degrees.  :func:`measure_repose` does everything; the functions it calls
are public so that each step can be checked or reused.

Circle slicing (the paper's method, Wang, Deng & Taheri, Figure 7)
-------------------------------------------------------------------
Two horizontal planes cut the heap, one at its bottom and one at 80 % of its
apex height.  On each plane, circles centred on the funnel axis with equally
increasing radius (circle IDs 1, 2, ..., as in the paper) count

* C1, the particles "sitting on the circular plane": cut by the plane
  (``|z - z_plane| < r``) with their centre inside the circle (distance from
  the axis ``d < rho``);
* C2, the particles cut by the plane whose section circle, of radius
  ``s = sqrt(r**2 - (z - z_plane)**2)``, crosses the circle's periphery
  (``|d - rho| < s``).

The sphere-intersecting frequency is C1/C2 (NaN where C2 = 0).  The circle
picked on each plane gives the heap's radius there, and
``tan(angle) = (z_upper - z_lower) / (R_lower - R_upper)``.

The paper leaves room for interpretation.  The choices made here are keyword
parameters of :func:`slicing_angle` and :func:`measure_repose`:

* Apex height (``apex_radius``, ``apex_rank``): the ``apex_rank``-th (3rd)
  highest particle top (z + r) among the particles whose centre lies within
  ``apex_radius`` (four mean radii) of the axis.  A single particle perched on
  the tip, or a high particle off the axis, does not move it.  The upper plane
  is at ``base_z + upper_fraction * (apex - base_z)`` with
  ``upper_fraction = 0.8``.  The slicing angle depends on the apex only through
  the height of the upper plane, so an apex that is a particle too low costs
  nothing.
* Lower plane "at the pile's bottom" (``lower_offset``): one mean particle
  radius above the base.  There it cuts every particle resting on the base (a
  plane at the base itself cuts no sphere) and hardly any of the layer above.
* Circle spacing (``circle_step``): a quarter of the mean particle radius.
  Rounding R_lower and R_upper to circles then costs < 0.2 degree.
* Picking the circle (``circle_rule``, ``edge_fraction``).  On a plane that
  cuts the heap in a disc of radius R_p, C1 grows like rho**2 up to the edge
  and then levels off.  C2 grows like rho (a ring of sections of width ~2s)
  and falls to zero over the last few section widths.  So C1/C2 rises
  steadily with rho and shoots up at the edge, where C2 -> 0, and C2 peaks
  about a section width inside the edge.  The default ``"edge"`` rule works
  with C2 per unit length of periphery, C2/rho, which is flat inside the heap.
  It takes the outermost circle where C2/rho is still at least
  ``edge_fraction = 0.5`` of its inside value (the median of C2/rho from half
  the radius of the C2 peak out to the peak).  That is the half-height of
  C2/rho's drop, which is where the surface of particle centres crosses the
  plane.  Put in the paper's terms: the circle where the frequency C1/C2 has
  climbed to twice its inside-the-heap trend (which grows like rho).
  Alternatives kept for comparison:

  - ``"max_c2"``: the paper's words, "intersects the maximum number of
    particles".  The C2 peak sits inside the edge, and because the top of the
    C2 curve is broad, counting noise moves the peak around it.
  - ``"half_max_c2"``: the largest C1/C2 among circles with
    C2 >= ``edge_fraction`` * max(C2).  This is the half-height of C2's drop.
    Because of the rho factor that point lies outside the edge, and more so
    on the small upper disc, so the angle comes out too steep.
  - ``"max_frequency"``: a pure argmax of C1/C2.  It picks the last circle
    that still cuts one or two sections, so it follows the outermost stray
    particle.

  Evidence: on 20 synthetic heaps per angle (``tests/test_repose_geometry.py``:
  a base layer plus a jittered random-orientation FCC bulk, volume fraction
  ~0.54, radii 0.77-1.0 mm, surface rough by +-1 radius, 40 mm base radius,
  5.6k-8.7k spheres), the error (mean, sd, worst) is:

  ===============  ======================  ======================  ======================
  rule             25 deg                  30 deg                  35 deg
  ===============  ======================  ======================  ======================
  edge             +0.40, 0.38, +1.07      +0.32, 0.27, +0.80      +0.21, 0.33, +1.01
  half_max_c2      +0.81, 0.40, +1.62      +0.62, 0.37, +1.26      +0.43, 0.44, +1.31
  max_c2           +0.85, 0.82, +2.56      +0.75, 0.64, +1.88      +1.43, 0.82, +3.74
  max_frequency    +0.70, 0.36, +1.61      +0.41, 0.41, +1.14      +0.37, 0.35, +0.92
  (cone fit)       +0.20, 0.23, +0.55      -0.02, 0.13, -0.25      -0.04, 0.16, -0.31
  ===============  ======================  ======================  ======================

  The slicing method is steeper than the truth by about 0.3 degree on these
  heaps.  Part of that comes from the synthetic foot (particles left touching
  nothing are removed there) and part from the small upper disc, where the
  outermost crossing is picked from few counts.  Other ways of locating the
  half-height crossing (first crossing, smoothed C2/rho, fractions 0.4 or 0.6)
  gave the same to within 0.1 degree.  On a packing without a base layer
  (spheres cut out of a lattice by the base plane) the lower plane's band of
  cut particles is truncated by the base, and every rule reads about
  +0.6 degree steep.

Cone fit (an independent check on the same band)
-------------------------------------------------
The top surface of the heap is sampled by the highest particle top (z + r) in
bins of ``bin_width`` (one mean diameter) along the distance from the axis and
of about the same arc length around it.  Every bin then covers about the same
area and draws its highest particle from about as many surface particles at
every radius.  With whole annuli, the outer annuli would sample more
particles and their maximum would sit higher, which flattens the fit.  The
median of these surface heights in each annulus is the profile.  Annuli whose
profile height lies in the band of the slicing planes (from the lower plane to
80 % of the apex; ``fit_range=None``, the default) are kept, so that the two
methods read the same part of the flank and a difference between them says
something about the flank, not about the band.  ``fit_range=(0.2, 0.8)``
(fractions of the apex height) keeps the band of earlier versions, which drops
the toe.  A straight line
``z_top = intercept + slope * d`` is fitted by least squares to their surface
particles, and ``angle = atan(-slope)``.  The residuals are returned; their
rms is about one radius on a heap that is rough by +-1 radius.

On the same band the two methods disagree when the flank inside the band is
not straight (the slicing angle is a chord between two heights, the cone fit a
least-squares slope over all of them) or when one of them is noisy.
``methods_disagree`` is set beyond ``disagreement_threshold_deg`` (1.5
degrees).

The laboratory's reading (the paper's experiment)
-------------------------------------------------
The experiment recorded "the height and diameter at two directions" of each
heap: ``tan(angle) = 2 H / D``.  :func:`ruler_reading` reads a heap the way a
person with a ruler would:

* the height H is the apex (see above) above the base;
* a diameter is the width of the heap's outline along a line through the
  funnel axis (directions 0 and 90 degrees, ``lab_directions_deg``), D their
  mean.  The outline is the silhouette of the connected heap projected on the
  base (scattered particles are not part of it); along each half-line from
  the axis it ends at the first gap between particle silhouettes wider than
  ``lab_gap`` (one mean particle diameter), so that a lone grain beyond the
  toe does not count, as the eye does not count it.

H includes the tip and D the whole toe, while slicing reads a chord between
a plane just above the base and one at 80 % of the apex: a rounded tip
flattens the laboratory angle against slicing, a toe under a sharp tip can
steepen it (the chord from the apex to the foot includes the steep top that
slicing leaves out).  ``tests/test_repose_operators.py`` derives each
operator's reading from a heap's known surface and checks all three.  The
laboratory angle is the operator to compare with a measured value obtained
with a ruler.

A heap without a slope
----------------------
A layer of particles has a height and a base but no flank to measure.  A heap
has no slope (``no_slope``) when it has fewer than ``min_heap_particles``
connected particles at the axis, when its height H is less than
``min_layers`` (3) mean particle diameters, when its laboratory angle is
below ``min_angle_deg`` (5 degrees), or when the slicing planes or the cone
fit find no flank between them (a plateau).  Its angles are NaN (null in JSON) and
``no_slope_reason`` says why; no angle of such a heap may enter a mean.

Scattered particles
-------------------
:func:`split_heap` keeps the connected body of the heap.  Particles in contact
(a surface gap of at most ``contact_gap``, half the mean radius) form a graph,
and the heap is the component holding the particle nearest to the point
(cx, cy, base_z).  Both methods use only these particles.  Particles that
bounced away, or that are still in flight or in the funnel, are scattered;
the workflow reports inserted = heap + scattered.

Command line::

    python -m post.repose DUMP [--center X Y] [--base-z Z] [--json] [--plot OUT.png]

It prints the three angles, or with ``--json`` the scalars of
:meth:`ReposeResult.to_dict` (``angle_slicing_deg``, ``angle_conefit_deg``,
``angle_lab_deg``, ``angle_slicing_c2max_deg`` and the geometry).  A heap
without a slope prints a flagged result (``no_slope: true``, angles null).
Bad input gives a one-line message on stderr and exit status 2 (post/cli.py).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from post import cli
# re-exported: they lived here, and callers (the tests, post/diagnosis_study.py) still use repose.read_dump
from post.dumps import DumpError, read_dump
from post.plotting import pyplot

__all__ = [
    "DumpError",
    "ReposeResult",
    "SlicingMeasurement",
    "ConeFit",
    "read_dump",
    "split_heap",
    "apex_height",
    "slicing_counts",
    "sphere_intersecting_frequency",
    "pick_circle",
    "slicing_angle",
    "cone_fit_angle",
    "LabReading",
    "ruler_reading",
    "measure_repose",
    "plot_slicing",
    "main",
]

CIRCLE_RULES = ("edge", "half_max_c2", "max_c2", "max_frequency")


# --------------------------------------------------------------------------- heap


def _check_particles(positions, radii) -> tuple[np.ndarray, np.ndarray]:
    positions = np.asarray(positions, dtype=np.float64)
    radii = np.asarray(radii, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions: expected shape (N, 3), got {positions.shape}")
    if radii.shape != (len(positions),):
        raise ValueError(f"radii: expected shape ({len(positions)},), got {radii.shape}")
    if len(radii) == 0:
        raise ValueError("no particles")
    if not (np.all(np.isfinite(positions)) and np.all(np.isfinite(radii))):
        raise ValueError("positions and radii must be finite")
    if np.any(radii <= 0):
        raise ValueError("radii must be positive")
    return positions, radii


def _distance_from_axis(positions: np.ndarray, center) -> np.ndarray:
    cx, cy = (float(c) for c in center)
    return np.hypot(positions[:, 0] - cx, positions[:, 1] - cy)


def split_heap(positions, radii, center=(0.0, 0.0), base_z=0.0, contact_gap=None) -> np.ndarray:
    """Boolean mask (N,) of the particles forming the connected heap.

    Two particles are in contact when the gap between their surfaces is at
    most ``contact_gap`` (m; default half the mean radius, generous for a
    settled DEM packing where contacts overlap).  The heap is the connected
    component of this contact graph that holds the particle nearest to the
    point (cx, cy, base_z), the bottom of the funnel axis.  Everything else
    (particles that bounced off the heap, particles in flight or still in
    the funnel) is scattered.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    positions, radii = _check_particles(positions, radii)
    gap = 0.5 * float(np.mean(radii)) if contact_gap is None else float(contact_gap)
    if gap < 0:
        raise ValueError(f"contact_gap: must be non-negative, got {gap}")
    tree = cKDTree(positions)
    pairs = tree.query_pairs(2.0 * float(radii.max()) + gap, output_type="ndarray")
    if len(pairs):
        separation = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
        pairs = pairs[separation <= radii[pairs[:, 0]] + radii[pairs[:, 1]] + gap]
    n = len(positions)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    foot = np.array([center[0], center[1], base_z], dtype=np.float64)
    seed = int(np.argmin(np.linalg.norm(positions - foot, axis=1)))
    return labels == labels[seed]


def apex_height(positions, radii, center=(0.0, 0.0), apex_radius=None, apex_rank=3) -> float:
    """Robust apex height z (m): the ``apex_rank``-th highest particle top (z + r).

    Only particles whose centre lies within ``apex_radius`` (m; default four
    mean radii) of the axis count; if fewer than ``apex_rank`` do, the lowest
    of them is used.
    """
    positions, radii = _check_particles(positions, radii)
    radius = 4.0 * float(np.mean(radii)) if apex_radius is None else float(apex_radius)
    near = _distance_from_axis(positions, center) <= radius
    if not np.any(near):
        raise ValueError(f"no particle within apex_radius = {radius:.4g} m of the axis")
    tops = np.sort(positions[near, 2] + radii[near])[::-1]
    return float(tops[min(int(apex_rank), len(tops)) - 1])


# --------------------------------------------------------------------------- slicing


def slicing_counts(
    positions, radii, z_plane, circle_radii, center=(0.0, 0.0)
) -> tuple[np.ndarray, np.ndarray]:
    """Counts C1 and C2 (each (K,) int) for circles of radii ``circle_radii`` (K,) m.

    On the horizontal plane ``z = z_plane`` (m), C1[k] counts the particles cut
    by the plane whose centre lies within ``circle_radii[k]`` of the axis; C2[k]
    the particles cut by the plane whose section circle crosses that circle.
    """
    positions, radii = _check_particles(positions, radii)
    rho = np.asarray(circle_radii, dtype=np.float64)
    offset = positions[:, 2] - float(z_plane)
    cut = np.abs(offset) < radii
    d = _distance_from_axis(positions[cut], center)
    section = np.sqrt(radii[cut] ** 2 - offset[cut] ** 2)
    c1 = np.searchsorted(np.sort(d), rho, side="left")
    # |d - rho| < s  <=>  d - s < rho < d + s
    entered = np.searchsorted(np.sort(d - section), rho, side="left")
    left = np.searchsorted(np.sort(d + section), rho, side="right")
    return c1.astype(int), (entered - left).astype(int)


def sphere_intersecting_frequency(c1, c2) -> np.ndarray:
    """The paper's frequency C1/C2, (K,) float, NaN where C2 = 0."""
    c1 = np.asarray(c1, dtype=np.float64)
    c2 = np.asarray(c2, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(c2 > 0, c1 / np.where(c2 > 0, c2, 1.0), np.nan)


def pick_circle(c1, c2, circle_radii, circle_rule="edge", edge_fraction=0.5) -> int:
    """Index (0-based) of the circle marking the heap's edge on one plane.

    ``c1``, ``c2``: counts (K,) from :func:`slicing_counts` for circles of
    radii ``circle_radii`` (K,) m.  ``circle_rule``:

    * ``"edge"`` (default): the outermost circle whose periphery is still cut
      by at least ``edge_fraction`` of the particles per unit length that cut
      circles inside the heap; the inside value is the median of C2/rho over
      the circles from half the radius of the C2 maximum out to it.
      Equivalently, the circle where the frequency C1/C2 has climbed to about
      ``1 / edge_fraction`` times its inside-the-heap trend, which grows like rho.
    * ``"half_max_c2"``: the largest C1/C2 among circles with
      C2 >= ``edge_fraction`` * max(C2).
    * ``"max_c2"``: the largest C2 (the paper's words).
    * ``"max_frequency"``: the largest C1/C2.

    See the module docstring for how they compare.
    """
    c2 = np.asarray(c2)
    rho = np.asarray(circle_radii, dtype=np.float64)
    if c2.size == 0 or c2.max() <= 0:
        raise ValueError("no circle cuts any particle")
    busiest = int(np.argmax(c2))
    if circle_rule == "max_c2":
        return busiest
    if circle_rule == "edge":
        per_length = c2 / rho
        inside = float(np.median(per_length[busiest // 2 : busiest + 1]))
        if inside <= 0:  # a plane that barely cuts the heap
            inside = float(per_length[busiest])
        return int(np.nonzero(per_length >= edge_fraction * inside)[0].max())
    frequency = sphere_intersecting_frequency(c1, c2)
    if circle_rule == "max_frequency":
        return int(np.nanargmax(frequency))
    if circle_rule == "half_max_c2":
        eligible = c2 >= edge_fraction * c2.max()
        return int(np.nanargmax(np.where(eligible, frequency, np.nan)))
    raise ValueError(f"circle_rule: expected one of {CIRCLE_RULES}, got {circle_rule!r}")


@dataclass(frozen=True)
class SlicingMeasurement:
    """Result of the circle-slicing method; lengths in m (absolute z), angle in degrees.

    ``circle_radii`` (K,) are the radii of circles 1..K; ``c1_*``, ``c2_*`` (K,)
    the counts on each plane.  ``circle_id_*`` are 1-based like the paper's.
    """

    angle_deg: float
    apex_z: float
    z_lower: float
    z_upper: float
    r_lower: float
    r_upper: float
    circle_id_lower: int
    circle_id_upper: int
    circle_radii: np.ndarray
    c1_lower: np.ndarray
    c2_lower: np.ndarray
    c1_upper: np.ndarray
    c2_upper: np.ndarray
    circle_rule: str

    @property
    def frequency_lower(self) -> np.ndarray:
        return sphere_intersecting_frequency(self.c1_lower, self.c2_lower)

    @property
    def frequency_upper(self) -> np.ndarray:
        return sphere_intersecting_frequency(self.c1_upper, self.c2_upper)


def slicing_angle(
    positions,
    radii,
    center=(0.0, 0.0),
    base_z=0.0,
    *,
    apex_z=None,
    apex_radius=None,
    apex_rank=3,
    upper_fraction=0.8,
    lower_offset=None,
    circle_step=None,
    circle_rule="edge",
    edge_fraction=0.5,
) -> SlicingMeasurement:
    """Angle of repose by the paper's circle slicing (see the module docstring).

    ``positions`` (N, 3) and ``radii`` (N,) in m should be the heap only (see
    :func:`split_heap`).  ``apex_z`` (m) defaults to :func:`apex_height`;
    ``lower_offset`` (m, lower plane above ``base_z``) to the mean radius;
    ``circle_step`` (m) to a quarter of the mean radius.
    """
    if circle_rule not in CIRCLE_RULES:
        raise ValueError(f"circle_rule: expected one of {CIRCLE_RULES}, got {circle_rule!r}")
    positions, radii = _check_particles(positions, radii)
    mean_radius = float(np.mean(radii))
    if apex_z is None:
        apex_z = apex_height(positions, radii, center, apex_radius, apex_rank)
    z_lower = base_z + (mean_radius if lower_offset is None else float(lower_offset))
    z_upper = base_z + float(upper_fraction) * (apex_z - base_z)
    if not z_upper > z_lower:
        raise ValueError(
            f"heap too flat: upper plane z = {z_upper:.4g} m is not above the lower plane z = {z_lower:.4g} m"
        )
    step = 0.25 * mean_radius if circle_step is None else float(circle_step)
    reach = float(np.max(_distance_from_axis(positions, center) + radii))
    circle_radii = step * np.arange(1, int(math.ceil(reach / step)) + 2)
    c1_lower, c2_lower = slicing_counts(positions, radii, z_lower, circle_radii, center)
    c1_upper, c2_upper = slicing_counts(positions, radii, z_upper, circle_radii, center)
    for name, z, c2 in (("lower", z_lower, c2_lower), ("upper", z_upper, c2_upper)):
        if c2.max() == 0:
            raise ValueError(f"the {name} plane z = {z:.4g} m cuts no particle of the heap")
    i_lower = pick_circle(c1_lower, c2_lower, circle_radii, circle_rule, edge_fraction)
    i_upper = pick_circle(c1_upper, c2_upper, circle_radii, circle_rule, edge_fraction)
    r_lower, r_upper = float(circle_radii[i_lower]), float(circle_radii[i_upper])
    angle = math.degrees(math.atan2(z_upper - z_lower, r_lower - r_upper))
    return SlicingMeasurement(
        angle_deg=angle,
        apex_z=float(apex_z),
        z_lower=float(z_lower),
        z_upper=float(z_upper),
        r_lower=r_lower,
        r_upper=r_upper,
        circle_id_lower=i_lower + 1,
        circle_id_upper=i_upper + 1,
        circle_radii=circle_radii,
        c1_lower=c1_lower,
        c2_lower=c2_lower,
        c1_upper=c1_upper,
        c2_upper=c2_upper,
        circle_rule=circle_rule,
    )


# --------------------------------------------------------------------------- cone fit


@dataclass(frozen=True)
class ConeFit:
    """Result of the cone fit; lengths in m (absolute z), angle in degrees.

    The fitted surface line is ``z_top = intercept + slope * d`` with ``d`` the
    distance from the axis.  ``radii``/``heights`` (M,) are the surface
    particles used (distance from the axis, top z) and ``residuals`` (M,) their
    heights minus the line.  ``profile_radii``/``profile_heights`` (A,) are the
    median surface per annulus, all annuli, for plotting; ``z_min``/``z_max``
    the height window of the annuli kept.
    """

    angle_deg: float
    slope: float
    intercept: float
    z_min: float
    z_max: float
    radii: np.ndarray
    heights: np.ndarray
    residuals: np.ndarray
    profile_radii: np.ndarray
    profile_heights: np.ndarray

    @property
    def rms_residual(self) -> float:
        return float(np.sqrt(np.mean(self.residuals**2)))


def cone_fit_angle(
    positions,
    radii,
    center=(0.0, 0.0),
    base_z=0.0,
    *,
    apex_z=None,
    apex_radius=None,
    apex_rank=3,
    bin_width=None,
    fit_range=(0.2, 0.8),
    fit_band=None,
) -> ConeFit:
    """Angle of repose from a straight line fitted to the heap's top surface.

    ``positions`` (N, 3) and ``radii`` (N,) in m, the heap only.  ``bin_width``
    (m, default one mean diameter) sets the annuli and sectors.  The window
    of profile heights kept is ``fit_band`` (absolute z_min, z_max in m) if
    given, else ``fit_range`` (fractions of the apex height above
    ``base_z``).  See the module docstring.
    """
    positions, radii = _check_particles(positions, radii)
    mean_radius = float(np.mean(radii))
    if apex_z is None:
        apex_z = apex_height(positions, radii, center, apex_radius, apex_rank)
    width = 2.0 * mean_radius if bin_width is None else float(bin_width)
    cx, cy = (float(c) for c in center)
    dx, dy = positions[:, 0] - cx, positions[:, 1] - cy
    d = np.hypot(dx, dy)
    tops = positions[:, 2] + radii

    ring = np.floor(d / width).astype(np.int64)
    n_sectors = np.maximum(1, np.round(2.0 * np.pi * (ring + 0.5))).astype(np.int64)
    phi = np.mod(np.arctan2(dy, dx), 2.0 * np.pi)
    sector = np.minimum((phi / (2.0 * np.pi) * n_sectors).astype(np.int64), n_sectors - 1)
    bin_id = ring * (int(n_sectors.max()) + 1) + sector
    # highest top per bin: sort by bin, then by descending top; first of each bin
    order = np.lexsort((-tops, bin_id))
    first = np.ones(len(order), dtype=bool)
    first[1:] = bin_id[order][1:] != bin_id[order][:-1]
    surface = order[first]
    surface_ring = ring[surface]

    rings = np.unique(surface_ring)
    profile_radii = np.array([np.median(d[surface[surface_ring == k]]) for k in rings])
    profile_heights = np.array([np.median(tops[surface[surface_ring == k]]) for k in rings])
    if fit_band is not None:
        z_min, z_max = (float(z) for z in fit_band)
    else:
        lo, hi = fit_range
        z_min = base_z + float(lo) * (apex_z - base_z)
        z_max = base_z + float(hi) * (apex_z - base_z)
    kept_rings = rings[(profile_heights >= z_min) & (profile_heights <= z_max)]
    used = surface[np.isin(surface_ring, kept_rings)]
    if len(kept_rings) < 2 or len(used) < 3:
        raise ValueError(
            f"too few surface annuli between z = {(z_min - base_z) * 1e3:.2f} and {(z_max - base_z) * 1e3:.2f} mm "
            "above the base for a cone fit"
        )
    x, y = d[used], tops[used]
    design = np.column_stack([np.ones_like(x), x])
    (intercept, slope), *_ = np.linalg.lstsq(design, y, rcond=None)
    return ConeFit(
        angle_deg=math.degrees(math.atan(-slope)),
        slope=float(slope),
        intercept=float(intercept),
        z_min=float(z_min),
        z_max=float(z_max),
        radii=x,
        heights=y,
        residuals=y - (intercept + slope * x),
        profile_radii=profile_radii,
        profile_heights=profile_heights,
    )


# --------------------------------------------------------------------------- laboratory


@dataclass(frozen=True)
class LabReading:
    """The laboratory's reading of a heap; lengths in m, angle in degrees.

    ``height`` is H (apex above the base), ``diameters`` (K,) the outline's
    widths along the K directions ``directions_deg``, ``diameter`` their mean
    D, and ``tan(angle_deg) = 2 H / D``.
    """

    angle_deg: float
    height: float
    diameter: float
    diameters: np.ndarray
    directions_deg: tuple[float, ...]
    gap: float


def outline_reach(positions, radii, center, direction_deg, gap) -> float:
    """Distance (m) from the axis to where the heap's outline ends along one half-line.

    The particles' silhouettes on the base (discs of their radius) that the
    half-line from ``center`` at ``direction_deg`` (degrees from +x) crosses
    form intervals along it; the outline runs from the axis outwards until
    the first gap between intervals wider than ``gap`` (m).  0 when no
    silhouette covers the axis itself or starts within ``gap`` of it.
    """
    positions, radii = _check_particles(positions, radii)
    angle = math.radians(float(direction_deg))
    u = np.array([math.cos(angle), math.sin(angle)])
    rel = positions[:, :2] - np.asarray(center, dtype=np.float64)
    along = rel @ u
    across = rel @ np.array([-u[1], u[0]])
    crossed = np.abs(across) < radii
    half = np.sqrt(radii[crossed] ** 2 - across[crossed] ** 2)
    start, end = along[crossed] - half, along[crossed] + half
    ahead = end > 0
    order = np.argsort(start[ahead])
    reach = 0.0
    for s, e in zip(start[ahead][order], end[ahead][order]):
        if s > reach + gap:
            break
        reach = max(reach, float(e))
    return reach


def ruler_reading(
    positions, radii, center=(0.0, 0.0), base_z=0.0, *, apex_z=None, apex_radius=None, apex_rank=3,
    directions_deg=(0.0, 90.0), gap=None,
) -> LabReading:
    """Angle of repose as the laboratory read it: ``atan(2 H / D)`` (see the module docstring).

    ``positions`` (N, 3), ``radii`` (N,) in m, the connected heap only.  Each
    diameter along a direction is the outline's reach on both half-lines
    (:func:`outline_reach`); ``gap`` (m) defaults to one mean diameter.
    """
    positions, radii = _check_particles(positions, radii)
    if apex_z is None:
        apex_z = apex_height(positions, radii, center, apex_radius, apex_rank)
    gap = 2.0 * float(np.mean(radii)) if gap is None else float(gap)
    diameters = np.array([
        outline_reach(positions, radii, center, a, gap) + outline_reach(positions, radii, center, a + 180.0, gap)
        for a in directions_deg
    ])
    height = float(apex_z) - float(base_z)
    diameter = float(np.mean(diameters))
    if not diameter > 0:
        raise ValueError("the heap's outline does not cover the funnel axis")
    return LabReading(
        angle_deg=math.degrees(math.atan2(2.0 * height, diameter)),
        height=height,
        diameter=diameter,
        diameters=diameters,
        directions_deg=tuple(float(a) for a in directions_deg),
        gap=gap,
    )


# --------------------------------------------------------------------------- both


@dataclass(frozen=True)
class ReposeResult:
    """Angle of repose by the three methods for one heap; lengths in m, angles in degrees.

    ``slicing`` holds the planes, chosen circles, circle radii and counts
    (frequencies via ``slicing.frequency_lower/upper``); ``cone_fit`` the
    fitted line and residuals; ``lab`` the laboratory's height and diameters;
    ``angle_slicing_c2max_deg`` the slicing angle by the paper's own circle
    rule (``max_c2``).  ``n_heap``/``n_scattered`` are the particle counts from
    :func:`split_heap`; ``methods_disagree`` is set when the slicing and
    cone-fit angles, measured on the same band, differ by more than
    ``disagreement_threshold_deg``.  A heap without a slope has ``no_slope``
    set, every angle NaN and ``slicing``/``cone_fit`` None.
    """

    angle_slicing_deg: float
    angle_conefit_deg: float
    angle_lab_deg: float
    angle_slicing_c2max_deg: float
    apex_z: float
    base_z: float
    center: tuple[float, float]
    n_heap: int
    n_scattered: int
    methods_disagree: bool
    disagreement_threshold_deg: float
    slicing: SlicingMeasurement | None
    cone_fit: ConeFit | None
    lab: LabReading | None
    no_slope: bool = False
    no_slope_reason: str = ""

    def to_dict(self) -> dict:
        """Scalar summary, JSON-serialisable (metres, degrees; NaN as None)."""

        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        s, c, lab = self.slicing, self.cone_fit, self.lab
        out = {
            "no_slope": self.no_slope,
            "no_slope_reason": self.no_slope_reason,
            "angle_slicing_deg": num(self.angle_slicing_deg),
            "angle_conefit_deg": num(self.angle_conefit_deg),
            "angle_lab_deg": num(self.angle_lab_deg),
            "angle_slicing_c2max_deg": num(self.angle_slicing_c2max_deg),
            "methods_disagree": self.methods_disagree,
            "disagreement_threshold_deg": self.disagreement_threshold_deg,
            "apex_z": num(self.apex_z),
            "apex_height": num(self.apex_z - self.base_z),
            "base_z": self.base_z,
            "center": list(self.center),
            "lab_height": num(lab.height) if lab else None,
            "lab_diameter": num(lab.diameter) if lab else None,
            "lab_diameters": [float(d) for d in lab.diameters] if lab else None,
            "n_heap": self.n_heap,
            "n_scattered": self.n_scattered,
        }
        if s is not None:
            out.update({
                "z_lower": s.z_lower, "z_upper": s.z_upper, "r_lower": s.r_lower, "r_upper": s.r_upper,
                "circle_id_lower": s.circle_id_lower, "circle_id_upper": s.circle_id_upper,
                "circle_step": float(s.circle_radii[0]), "circle_rule": s.circle_rule,
            })
        if c is not None:
            out.update({
                "conefit_slope": c.slope, "conefit_intercept": c.intercept, "conefit_z_min": c.z_min,
                "conefit_z_max": c.z_max, "conefit_rms_residual": c.rms_residual,
                "conefit_n_surface": int(len(c.radii)),
            })
        return out


def measure_repose(
    positions,
    radii,
    center=(0.0, 0.0),
    base_z=0.0,
    *,
    contact_gap=None,
    apex_radius=None,
    apex_rank=3,
    upper_fraction=0.8,
    lower_offset=None,
    circle_step=None,
    circle_rule="edge",
    edge_fraction=0.5,
    bin_width=None,
    fit_range=None,
    lab_directions_deg=(0.0, 90.0),
    lab_gap=None,
    disagreement_threshold_deg=1.5,
    min_heap_particles=10,
    min_layers=3.0,
    min_angle_deg=5.0,
) -> ReposeResult:
    """Split off scattered particles, then measure the angle by the three methods.

    ``positions`` (N, 3) and ``radii`` (N,) in m; ``center`` (m) the funnel
    axis; ``base_z`` (m) the base.  Keyword parameters are those of
    :func:`split_heap`, :func:`slicing_angle`, :func:`cone_fit_angle`
    (``fit_range=None``: the slicing planes' band) and :func:`ruler_reading`;
    ``min_heap_particles``, ``min_layers`` (mean diameters of height) and
    ``min_angle_deg`` (laboratory angle) define a heap with a slope.
    """
    if circle_rule not in CIRCLE_RULES:
        raise ValueError(f"circle_rule: expected one of {CIRCLE_RULES}, got {circle_rule!r}")
    positions, radii = _check_particles(positions, radii)
    center = (float(center[0]), float(center[1]))
    base_z = float(base_z)
    threshold = float(disagreement_threshold_deg)
    heap = split_heap(positions, radii, center, base_z, contact_gap)
    n_heap = int(np.count_nonzero(heap))
    p, r = positions[heap], radii[heap]

    def flat(reason, apex_z=math.nan, lab=None):
        return ReposeResult(
            angle_slicing_deg=math.nan, angle_conefit_deg=math.nan, angle_lab_deg=math.nan,
            angle_slicing_c2max_deg=math.nan, apex_z=float(apex_z), base_z=base_z, center=center,
            n_heap=n_heap, n_scattered=int(len(heap) - n_heap), methods_disagree=False,
            disagreement_threshold_deg=threshold, slicing=None, cone_fit=None, lab=lab,
            no_slope=True, no_slope_reason=reason,
        )

    if n_heap < min_heap_particles:
        return flat(f"only {n_heap} connected particle(s) at the funnel axis "
                    f"({len(heap) - n_heap} scattered), fewer than {min_heap_particles}")
    apex_z = apex_height(p, r, center, apex_radius, apex_rank)
    lab = ruler_reading(p, r, center, base_z, apex_z=apex_z, directions_deg=lab_directions_deg, gap=lab_gap)
    diameter = 2.0 * float(np.mean(r))
    if lab.height < min_layers * diameter:
        return flat(f"height {lab.height * 1e3:.2f} mm is less than {min_layers:g} particle diameters "
                    f"({min_layers * diameter * 1e3:.2f} mm)", apex_z, lab)
    if lab.angle_deg < min_angle_deg:
        return flat(f"height over radius {2 * lab.height / lab.diameter:.3f} gives {lab.angle_deg:.2f} deg, "
                    f"below {min_angle_deg:g} deg", apex_z, lab)
    planes = dict(apex_z=apex_z, upper_fraction=upper_fraction, lower_offset=lower_offset,
                  circle_step=circle_step, edge_fraction=edge_fraction)
    try:
        slicing = slicing_angle(p, r, center, base_z, circle_rule=circle_rule, **planes)
        paper_rule = slicing if circle_rule == "max_c2" else slicing_angle(p, r, center, base_z, circle_rule="max_c2", **planes)
        band = (slicing.z_lower, slicing.z_upper) if fit_range is None else None
        cone_fit = cone_fit_angle(p, r, center, base_z, apex_z=apex_z, bin_width=bin_width,
                                  fit_range=fit_range or (0.2, 0.8), fit_band=band)
    except ValueError as err:  # a plateau: height and width, but no flank between the planes
        return flat(f"no flank to measure: {err}", apex_z, lab)
    return ReposeResult(
        angle_slicing_deg=slicing.angle_deg,
        angle_conefit_deg=cone_fit.angle_deg,
        angle_lab_deg=lab.angle_deg,
        angle_slicing_c2max_deg=paper_rule.angle_deg,
        apex_z=apex_z,
        base_z=base_z,
        center=center,
        n_heap=n_heap,
        n_scattered=int(len(heap) - n_heap),
        methods_disagree=bool(abs(slicing.angle_deg - cone_fit.angle_deg) > threshold),
        disagreement_threshold_deg=threshold,
        slicing=slicing,
        cone_fit=cone_fit,
        lab=lab,
    )


# --------------------------------------------------------------------------- plot


def plot_slicing(result: ReposeResult, path) -> Path:
    """Figure 7(c) analogue plus the heap's elevation profile, saved to ``path``.

    Left: sphere-intersecting frequency C1/C2 against circle ID on both
    planes (C2 dashed, right axis), chosen circles marked.  Right: the surface
    profile (mm), the surface particles used by the cone fit, the fitted line,
    the two planes and the slicing line.
    """
    if result.no_slope:
        raise ValueError(f"no slope to plot: {result.no_slope_reason}")
    plt = pyplot()

    s, c, lab = result.slicing, result.cone_fit, result.lab
    mm = 1e3
    ids = np.arange(1, len(s.circle_radii) + 1)
    fig, (ax, ax_profile) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    ax_counts = ax.twinx()
    planes = (
        ("lower", s.frequency_lower, s.c2_lower, s.circle_id_lower, s.z_lower, "tab:blue"),
        ("upper", s.frequency_upper, s.c2_upper, s.circle_id_upper, s.z_upper, "tab:red"),
    )
    for name, frequency, c2, chosen, z, colour in planes:
        label = f"{name} plane, z = {(z - result.base_z) * mm:.1f} mm"
        ax.plot(ids, frequency, color=colour, lw=1.4, label=label)
        ax_counts.plot(ids, c2, color=colour, lw=0.8, ls="--", alpha=0.6)
        ax.axvline(chosen, color=colour, lw=0.8, ls=":")
        ax.annotate(
            f"circle {chosen}",
            (chosen, frequency[chosen - 1]),
            textcoords="offset points",
            xytext=(4, 6),
            color=colour,
            fontsize=8,
        )
    finite = np.concatenate([f[np.isfinite(f)] for _, f, *_ in planes])
    chosen_f = [s.frequency_lower[s.circle_id_lower - 1], s.frequency_upper[s.circle_id_upper - 1]]
    # past the heap's edge C1/C2 shoots up as C2 -> 0; keep the informative part
    top = max(chosen_f) * 2.0 if np.all(np.isfinite(chosen_f)) else (finite.max() if finite.size else 1.0)
    ax.set_ylim(0, top)
    ax.set_xlim(1, ids[-1])
    ax.set_xlabel(f"circle ID (radius = ID x {s.circle_radii[0] * mm:.3g} mm)")
    ax.set_ylabel("sphere-intersecting frequency C1/C2")
    ax_counts.set_ylabel("C2 (dashed): particles cut by the circle")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"circle slicing ({s.circle_rule}): {result.angle_slicing_deg:.2f} deg", fontsize=10)

    z0 = result.base_z
    ax_profile.plot(c.radii * mm, (c.heights - z0) * mm, ".", ms=2, color="0.6", label="surface particles (fit)")
    ax_profile.plot(c.profile_radii * mm, (c.profile_heights - z0) * mm, color="k", lw=1, label="surface profile")
    d_line = np.array([0.0, (z0 - c.intercept) / c.slope]) if c.slope < 0 else np.array([0.0, c.radii.max()])
    ax_profile.plot(
        d_line * mm,
        (c.intercept + c.slope * d_line - z0) * mm,
        color="tab:green",
        lw=1.2,
        label=f"cone fit: {result.angle_conefit_deg:.2f} deg",
    )
    ax_profile.plot(
        [s.r_upper * mm, s.r_lower * mm],
        [(s.z_upper - z0) * mm, (s.z_lower - z0) * mm],
        "o-",
        color="tab:purple",
        lw=1.2,
        label=f"slicing: {result.angle_slicing_deg:.2f} deg",
    )
    ax_profile.plot(
        [0.0, 0.5 * lab.diameter * mm],
        [lab.height * mm, 0.0],
        "--",
        color="tab:orange",
        lw=1.0,
        label=f"laboratory (2H/D): {result.angle_lab_deg:.2f} deg",
    )
    for _, _, _, _, z, colour in planes:
        ax_profile.axhline((z - z0) * mm, color=colour, lw=0.8, ls=":")
    ax_profile.axhspan((c.z_min - z0) * mm, (c.z_max - z0) * mm, color="tab:green", alpha=0.06)
    ax_profile.set_xlim(0, max(s.r_lower, c.profile_radii.max(), 0.5 * lab.diameter) * mm * 1.05)
    ax_profile.set_ylim(0, (result.apex_z - z0) * mm * 1.1)
    ax_profile.set_xlabel("distance from the funnel axis (mm)")
    ax_profile.set_ylabel("height above the base (mm)")
    ax_profile.legend(loc="upper right", fontsize=8)
    ax_profile.set_title(
        f"heap: {result.n_heap} particles, {result.n_scattered} scattered", fontsize=10
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- CLI


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m post.repose",
        description="Angle of repose of a settled heap in a LIGGGHTS dump, "
        "by circle slicing (the paper's method) and by a cone fit.",
    )
    parser.add_argument(
        "dump", help="particle dump: legacy .vtk (dump custom/vtk), .vtp or .vtu with a 'radius' point array"
    )
    parser.add_argument(
        "--center", nargs=2, type=float, default=(0.0, 0.0), metavar=("X", "Y"), help="funnel axis (m), default 0 0"
    )
    parser.add_argument("--base-z", type=float, default=0.0, metavar="Z", help="height of the base (m), default 0")
    parser.add_argument("--json", action="store_true", help="print a JSON object instead of text")
    parser.add_argument("--plot", metavar="OUT.png", help="write the Figure 7(c) analogue here")
    return parser


def _report(dump, result: ReposeResult) -> str:
    s, c, lab = result.slicing, result.cone_fit, result.lab
    mm = 1e3
    head = f"{dump}: {result.n_heap} heap particles, {result.n_scattered} scattered"
    if result.no_slope:
        return f"{head}\nNO SLOPE: {result.no_slope_reason}; no angle of repose"

    def plane(name, z, radius, circle):
        return f"{name} plane z = {(z - result.base_z) * mm:.2f} mm, R = {radius * mm:.2f} mm, circle {circle}"

    lines = [
        head,
        f"angle of repose, circle slicing: {result.angle_slicing_deg:.2f} deg  "
        f"({plane('lower', s.z_lower, s.r_lower, s.circle_id_lower)}; "
        f"{plane('upper', s.z_upper, s.r_upper, s.circle_id_upper)})",
        f"  with the paper's circle rule (max C2): {result.angle_slicing_c2max_deg:.2f} deg",
        f"angle of repose, cone fit:       {result.angle_conefit_deg:.2f} deg  "
        f"({len(c.radii)} surface particles, rms residual {c.rms_residual * mm:.2f} mm)",
        f"angle of repose, laboratory:     {result.angle_lab_deg:.2f} deg  "
        f"(H = {lab.height * mm:.2f} mm, D = {' / '.join(f'{d * mm:.1f}' for d in lab.diameters)} mm)",
        f"apex height {(result.apex_z - result.base_z) * mm:.2f} mm"
        + ("; SLICING AND CONE FIT DISAGREE" if result.methods_disagree else ""),
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    """Command-line entry point; returns the exit status (2 on bad input, post/cli.py)."""
    args = _parser().parse_args(argv)
    try:
        positions, radii, _ = read_dump(args.dump)
        result = measure_repose(positions, radii, tuple(args.center), args.base_z)
        if args.plot and not result.no_slope:
            plot_slicing(result, args.plot)
    except (OSError, ValueError) as error:
        message = str(error)
        if not message.startswith(str(args.dump)):
            message = f"{args.dump}: {message}"
        return cli.fail(message, "post.repose")
    print(json.dumps(result.to_dict()) if args.json else _report(args.dump, result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
