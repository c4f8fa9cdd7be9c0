"""Segregation of a truncated rubber-sand heap from particle data.

Reproduces, on DEM particles, the measurement of Wang, Deng & Taheri,
"Digital image processing on segregation of rubber sand mixture": a 50/50
heap poured from a funnel has its top cone removed at mid height and is
photographed from above; the sand fraction W of the central circle
(r < R/2, W_I) and of the peripheral ring (R/2 <= r < R, W_O), R the heap's
base radius, give the segregation coefficient of Eq. (5),
``Cs = (W_I - W_O) / (W_I + W_O)``.

Why the circle and the ring sample different things: a cone of base radius
R has radius R/2 at mid height, so the flat face left by the cut *is* the
central circle, and the ring is the conical flank of the lower half.  The
photograph sees the cut face inside R/2 and the flank outside.

Workflow
--------
1. :func:`heap_geometry` -- apex height and base radius R of the whole heap
   (pass the connected heap, e.g. from :func:`post.repose.split_heap`).
2. :func:`cut_height` and :func:`truncate` -- remove the top cone.
3. The estimators, all on the truncated particles:

   * :func:`plan_view_fractions` -- the **area** fraction of sand seen from
     above (a z-buffer of spheres, :func:`plan_raster`).  This is what the
     paper's DIP of a photograph measures, and the particle-data truth for
     the DIP of a rendering (:mod:`post.render`).
   * :func:`volume_fractions` -- the **volume** fraction of sand of the
     particles whose centre lies in the inner cylinder / outer annulus,
     over the whole truncated heap or in a skin of given thickness below the
     exposed surface.
   * :func:`cut_face_fractions` -- the cut face's section areas in the
     circle, the surface seen from above in the ring.

   :func:`analyse_heap` runs them all.

4. How much of Cs the heap's shape alone makes (cut-face radius against
   R/2, composition by depth below the free surface, the same heap with
   shuffled labels, Cs's sensitivity to R, the cut and the centre):
   :mod:`post.segregation_geometry`.

Which one is the paper's W?  The paper defines W as the "volumetric
proportion of material A in the inner core / outer ring" but measures it as
the area fraction of sand in a top-view photograph.  Its numbers are
therefore :func:`plan_view_fractions`; the volume fractions say how well the
exposed surface stands for the material beneath it (``layer`` of a few
diameters: the near-surface material; ``layer=None``: the bulk of the core
and of the ring).

Conventions
-----------
* Lengths in metres (SI); the heap axis is the vertical line through
  ``center = (cx, cy)`` (default the origin), the base is ``z = base_z``.
* ``positions`` ``(N, 3)`` float (m), ``radii`` ``(N,)`` float (m),
  ``is_sand`` ``(N,)`` bool (from a dump: ``types == sand_type``).
* The regions are decided by the distance ``d`` from the axis of a point --
  a raster cell centre for areas, a particle centre for volumes: the circle
  ``d < R/2`` and the ring ``R/2 <= d < R``, the same rule as
  :func:`post.dip.region_map` applies to pixel centres.
* Fractions are dimensionless in [0, 1] (not percent), ``Cs`` in [-1, 1];
  result keys match :class:`post.dip.DipResult` (``sand_fraction_inner``,
  ``sand_fraction_outer``, ``Cs``) so the two can be tabulated together.

Noise
-----
Every estimator reports the particles counted in each region and a
binomial standard error ``sqrt(W (1 - W) / n_eff)``, with ``n_eff`` Kish's
effective number of particles ``(sum w)^2 / sum w^2`` for the weights ``w``
(visible area, volume or section area per particle).  It is the scatter
of W if each particle's material were drawn independently with probability
W -- the noise of a well-mixed heap -- and ``Cs_stderr`` follows by the
delta method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from post.repose import _check_particles, apex_height

__all__ = [
    "DEFAULT_CUT_FRACTION",
    "PlanRaster",
    "RegionFractions",
    "segregation_coefficient",
    "heap_geometry",
    "cut_height",
    "truncate",
    "plan_raster",
    "plan_view_fractions",
    "volume_fractions",
    "cut_face_fractions",
    "analyse_heap",
]

#: The paper removes the top cone at mid height of the heap.
DEFAULT_CUT_FRACTION = 0.5

_PIXEL_PER_RMIN = 0.25  # default raster cell: a quarter of the smallest radius
_PAIRS_PER_CHUNK = 1 << 21  # (particle, cell) candidates per vectorised block


# ------------------------------------------------------------------------ input


def _check(positions, radii, is_sand=None):
    p, r = _check_particles(positions, radii)
    if is_sand is None:
        return p, r
    s = np.asarray(is_sand)
    # an integer type array would silently read as "all sand"
    if s.dtype != bool:
        raise ValueError(f"is_sand: expected a bool array, got {s.dtype} "
                         f"(from particle types use `types == sand_type`)")
    if s.shape != (len(p),):
        raise ValueError(f"is_sand: expected shape ({len(p)},), got {s.shape}")
    return p, r, s


def _check_radius(base_radius) -> float:
    big_r = float(base_radius)
    if not (math.isfinite(big_r) and big_r > 0):
        raise ValueError(f"base_radius must be a positive length (m), got {base_radius}")
    return big_r


def _axis_distance(points, center) -> np.ndarray:
    return np.hypot(points[:, 0] - float(center[0]), points[:, 1] - float(center[1]))


# ---------------------------------------------------------------------- results


def segregation_coefficient(w_inner, w_outer):
    """Eq. (5): ``Cs = (W_I - W_O) / (W_I + W_O)``, dimensionless in [-1, 1].

    ``w_inner``, ``w_outer``: sand fractions of the central circle and the
    peripheral ring (fractions or percent: the ratio is the same), scalars or
    arrays of one shape.  NaN where both are 0.
    """
    wi = np.asarray(w_inner, dtype=np.float64)
    wo = np.asarray(w_outer, dtype=np.float64)
    total = wi + wo
    with np.errstate(divide="ignore", invalid="ignore"):
        cs = np.where(total == 0, np.nan, (wi - wo) / np.where(total == 0, 1.0, total))
    return float(cs) if cs.ndim == 0 else cs


def _stderr(w: float, n_eff: float) -> float:
    return math.sqrt(w * (1.0 - w) / n_eff) if n_eff > 0 and math.isfinite(w) else float("nan")


@dataclass(frozen=True)
class RegionFractions:
    """Sand fractions of the central circle (r < R/2) and the ring (R/2 <= r < R).

    ``sand_fraction_inner`` / ``sand_fraction_outer`` (W_I, W_O) are fractions
    in [0, 1] of area or volume (see ``method``), NaN for an empty region;
    ``Cs`` is Eq. (5).  ``n_inner`` / ``n_outer`` count the particles that
    contribute to each region (a particle straddling R/2 in a raster counts
    in both), ``n_sand_*`` the sand ones among them, ``n_eff_*`` Kish's
    effective number of particles, ``(sum w)^2 / sum w^2``, which sets the
    binomial standard errors ``stderr_*`` and ``Cs_stderr`` (see the module
    docstring).  ``base_radius`` is R (m).
    """

    method: str  # "plan_view", "volume", "volume_layer" or "cut_face"
    sand_fraction_inner: float
    sand_fraction_outer: float
    n_inner: int
    n_outer: int
    n_sand_inner: int
    n_sand_outer: int
    n_eff_inner: float
    n_eff_outer: float
    base_radius: float

    @property
    def Cs(self) -> float:  # noqa: N802 -- the paper's symbol, as in post.dip
        return segregation_coefficient(self.sand_fraction_inner, self.sand_fraction_outer)

    @property
    def stderr_inner(self) -> float:
        return _stderr(self.sand_fraction_inner, self.n_eff_inner)

    @property
    def stderr_outer(self) -> float:
        return _stderr(self.sand_fraction_outer, self.n_eff_outer)

    @property
    def Cs_stderr(self) -> float:  # noqa: N802
        a, b = self.sand_fraction_inner, self.sand_fraction_outer
        if not (a + b > 0):
            return float("nan")
        # delta method: dCs/da = 2b/(a+b)^2, dCs/db = -2a/(a+b)^2
        return 2.0 * math.hypot(b * self.stderr_inner, a * self.stderr_outer) / (a + b) ** 2

    def to_dict(self) -> dict:
        """JSON-ready scalars (NaN becomes None)."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("Cs", "stderr_inner", "stderr_outer", "Cs_stderr"):
            d[k] = getattr(self, k)
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}


def _weighted(method, sand, inner, outer, base_radius) -> RegionFractions:
    """Fractions from per-particle weights (K,) of the inner and outer region.

    ``inner`` / ``outer`` are (K,) float weights of each particle in each
    region (0 where it does not contribute), ``sand`` (K,) bool.
    """
    def one(w):
        # sand / (sand + rubber): exactly 1 (or 0) for a single-material region
        w_sand, w_rubber = float(w[sand].sum()), float(w[~sand].sum())
        total = w_sand + w_rubber
        if total <= 0:
            return float("nan"), 0, 0, 0.0
        return (w_sand / total, int(np.count_nonzero(w)), int(np.count_nonzero(w[sand])),
                total * total / float(np.sum(w * w)))

    wi, ni, si, ei = one(inner)
    wo, no, so, eo = one(outer)
    return RegionFractions(method, wi, wo, ni, no, si, so, ei, eo, float(base_radius))


# --------------------------------------------------------------------- geometry


def cut_height(apex_z: float, base_z: float = 0.0, fraction: float = DEFAULT_CUT_FRACTION) -> float:
    """Height (m) of the cutting plane: ``base_z + fraction * (apex_z - base_z)``.

    The paper cuts at mid height (``fraction = 0.5``), where a cone's radius
    is R/2, so the cut face is exactly the central circle.
    """
    f = float(fraction)
    if not (0.0 < f < 1.0):
        raise ValueError(f"fraction must be in (0, 1), got {fraction}")
    return float(base_z) + f * (float(apex_z) - float(base_z))


def truncate(positions, radii, z_cut: float) -> np.ndarray:
    """Mask ``(N,) bool`` of the particles kept when the heap is cut at ``z_cut`` (m).

    A particle is kept when its **centre** lies strictly below the plane.
    Scraping the top cone off takes a particle with it once more than half of
    it sticks out (it is no longer held in place by its neighbours), while one
    mostly below the plane stays; the kept particles can poke out above the
    plane by up to their radius, as they do on the real cut face.  ``radii``
    is only checked for shape.
    """
    p, _ = _check(positions, radii)
    return p[:, 2] < float(z_cut)


@dataclass(frozen=True)
class PlanRaster:
    """The heap seen from straight above: a z-buffer of spheres on a square grid.

    ``index`` ``(H, W) int64``: the particle whose sphere surface is highest
    above each cell centre (-1 where no sphere covers the cell); ``height``
    ``(H, W) float64``: that surface height ``z + sqrt(r^2 - d^2)`` (m; -inf
    where uncovered).  Cell ``[i, j]`` has its centre at
    ``x = x0 + (j + 0.5) * pixel``, ``y = y0 + (i + 0.5) * pixel`` (m): rows
    run along **+y** (an image shown with row 0 at the top is mirrored).
    """

    index: np.ndarray
    height: np.ndarray
    x0: float
    y0: float
    pixel: float

    @property
    def covered(self) -> np.ndarray:
        """``(H, W) bool``: cells covered by some particle."""
        return self.index >= 0

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x (W,), y (H,))`` coordinates (m) of the cell centres."""
        h, w = self.index.shape
        return (self.x0 + (np.arange(w) + 0.5) * self.pixel,
                self.y0 + (np.arange(h) + 0.5) * self.pixel)

    def axis_distance(self, center=(0.0, 0.0)) -> np.ndarray:
        """``(H, W)`` distance (m) of each cell centre from the axis ``center``."""
        x, y = self.cell_centres()
        return np.hypot(x[None, :] - float(center[0]), y[:, None] - float(center[1]))

    def cell_of(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Row and column ``(i (N,), j (N,))`` of the cells holding points ``(N, >=2)`` (m), clipped."""
        pts = np.asarray(points, dtype=np.float64)
        h, w = self.index.shape
        i = np.clip(np.floor((pts[:, 1] - self.y0) / self.pixel).astype(np.int64), 0, h - 1)
        j = np.clip(np.floor((pts[:, 0] - self.x0) / self.pixel).astype(np.int64), 0, w - 1)
        return i, j


def plan_raster(positions, radii, center=(0.0, 0.0), pixel=None, half_width=None) -> PlanRaster:
    """Rasterise the particles seen from straight above (orthographic view down -z).

    Parameters
    ----------
    positions : ``(N, 3)`` particle centres (m).  radii : ``(N,)`` (m).
    center : ``(cx, cy)`` (m), the centre of the grid (the heap axis).
    pixel : cell size (m); default a quarter of the smallest radius, fine
        enough that the area of a sphere's disc is resolved to about 1 %.
    half_width : half the side of the square grid (m); default the farthest
        particle edge from the axis along x or y, plus one cell.

    Returns
    -------
    :class:`PlanRaster`.  A cell belongs to a sphere when its centre lies
    strictly inside the sphere's disc; among the spheres over it, the one whose
    surface is highest there wins (an exact z-buffer of spheres, not a
    painter's order of sphere tops: the rim of a higher-topped sphere can be
    lower than the middle of its neighbour).  Vectorised over blocks of
    particles: each block lists its (particle, cell) candidates in the
    particles' bounding boxes, and the highest candidate per cell replaces
    the buffer where it is higher.
    """
    p, r = _check(positions, radii)
    cx, cy = float(center[0]), float(center[1])
    px = _PIXEL_PER_RMIN * float(r.min()) if pixel is None else float(pixel)
    if not (math.isfinite(px) and px > 0):
        raise ValueError(f"pixel must be a positive length (m), got {pixel}")
    if half_width is None:
        reach = np.maximum(np.abs(p[:, 0] - cx), np.abs(p[:, 1] - cy)) + r
        hw = float(reach.max()) + px
    else:
        hw = float(half_width)
    n = max(1, int(math.ceil(2.0 * hw / px)))
    if n * n > 1 << 28:
        raise ValueError(f"raster of {n} x {n} cells is too large; raise `pixel` ({px:.3g} m)")
    x0, y0 = cx - 0.5 * n * px, cy - 0.5 * n * px
    zbuf = np.full(n * n, -np.inf)
    index = np.full(n * n, -1, dtype=np.int64)

    # bounding box of each disc in cells; k x k candidates per particle
    j0 = np.floor((p[:, 0] - r - x0) / px).astype(np.int64)
    i0 = np.floor((p[:, 1] - r - y0) / px).astype(np.int64)
    k_all = np.ceil(2.0 * r / px).astype(np.int64) + 1
    order = np.argsort(r)  # blocks of similar radius waste fewer candidates
    step = max(1, _PAIRS_PER_CHUNK // int(k_all.max()) ** 2)
    for start in range(0, len(order), step):
        sel = order[start:start + step]
        k = int(k_all[sel].max())
        off = np.arange(k)
        jj = j0[sel, None, None] + off[None, None, :]  # (m, 1, k)
        ii = i0[sel, None, None] + off[None, :, None]  # (m, k, 1)
        dx = x0 + (jj + 0.5) * px - p[sel, 0, None, None]
        dy = y0 + (ii + 0.5) * px - p[sel, 1, None, None]
        d2 = dx * dx + dy * dy  # (m, k, k)
        rr = (r[sel] ** 2)[:, None, None]
        ok = (d2 < rr) & (ii >= 0) & (ii < n) & (jj >= 0) & (jj < n)
        m_idx, a_idx, b_idx = np.nonzero(ok)
        if len(m_idx) == 0:
            continue
        cell = ii[m_idx, a_idx, 0] * n + jj[m_idx, 0, b_idx]
        h = p[sel[m_idx], 2] + np.sqrt(rr[m_idx, 0, 0] - d2[m_idx, a_idx, b_idx])
        better = h > zbuf[cell]
        cell, h, who = cell[better], h[better], sel[m_idx[better]]
        # highest candidate per cell: sort by (cell, height), take the last of each cell
        srt = np.lexsort((h, cell))
        last = np.ones(len(srt), dtype=bool)
        last[:-1] = cell[srt][1:] != cell[srt][:-1]
        win = srt[last]
        zbuf[cell[win]] = h[win]
        index[cell[win]] = who[win]
    return PlanRaster(index.reshape(n, n), zbuf.reshape(n, n), x0, y0, px)


def _filled_silhouette(covered: np.ndarray) -> np.ndarray:
    """Largest 8-connected region of ``covered`` with its holes filled (as post.dip.detect_heap)."""
    from scipy import ndimage

    labels, count = ndimage.label(covered, structure=np.ones((3, 3), dtype=bool))
    if count == 0:
        raise ValueError("no particle covers the raster")
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return ndimage.binary_fill_holes(labels == int(np.argmax(sizes)))


def heap_geometry(
    positions,
    radii,
    center=(0.0, 0.0),
    base_z: float = 0.0,
    *,
    pixel=None,
    apex_radius=None,
    apex_rank: int = 3,
) -> tuple[float, float]:
    """Apex height and base radius of a heap: ``(apex_z, R)``, both in m.

    Pass the whole (untruncated) connected heap (see
    :func:`post.repose.split_heap`).

    * ``apex_z`` (absolute z): :func:`post.repose.apex_height`, the
      ``apex_rank``-th highest particle top within ``apex_radius`` (default
      four mean radii) of the axis -- robust to one particle perched on top.
    * ``R``: the **area-equivalent radius of the heap's silhouette seen from
      above**, ``sqrt(A / pi)``, with A the area of the largest 8-connected
      region of the :func:`plan_raster` coverage, holes filled.  This is the
      rule :func:`post.dip.detect_heap` applies to a photograph (largest
      component, outer contour filled, ``sqrt(A / pi)``), so R from the
      particles and R from the DIP of a rendering agree to a cell: R reaches
      the outer edge of the particles, not their centres, and a few
      particles sticking out of the foot move it by only ~``r^2 / (2 R)``
      each.  ``base_z`` is not needed for R (the silhouette of a heap is its
      foot) and only checks that the apex is above the base.
    """
    p, r = _check(positions, radii)
    apex_z = apex_height(p, r, center, apex_radius, apex_rank)
    if not apex_z > float(base_z):
        raise ValueError(f"apex z = {apex_z:.4g} m is not above the base z = {float(base_z):.4g} m")
    raster = plan_raster(p, r, center, pixel)
    area = float(np.count_nonzero(_filled_silhouette(raster.covered))) * raster.pixel ** 2
    return float(apex_z), math.sqrt(area / math.pi)


# ------------------------------------------------------------------ estimators


def _raster_region_weights(raster: PlanRaster, n_particles: int, base_radius: float, center):
    """Visible area (m^2) of each particle in the circle and in the ring: two ``(N,)`` arrays."""
    d = raster.axis_distance(center)
    idx = raster.index
    cell_area = raster.pixel ** 2
    half = 0.5 * base_radius
    inner = np.bincount(idx[(d < half) & (idx >= 0)], minlength=n_particles) * cell_area
    outer = np.bincount(idx[(d >= half) & (d < base_radius) & (idx >= 0)], minlength=n_particles) * cell_area
    return inner.astype(np.float64), outer.astype(np.float64)


def plan_view_fractions(
    positions, radii, is_sand, base_radius, center=(0.0, 0.0), *, pixel=None
) -> RegionFractions:
    """Area fractions of sand seen from straight above (what a camera sees).

    Parameters
    ----------
    positions, radii, is_sand : the truncated heap (``(N, 3)`` m, ``(N,)`` m,
        ``(N,)`` bool).
    base_radius : R (m), e.g. from :func:`heap_geometry` of the whole heap.
    center : heap axis ``(cx, cy)`` (m).
    pixel : raster cell (m), default a quarter of the smallest radius.

    Returns
    -------
    :class:`RegionFractions` (``method="plan_view"``): the fraction of covered
    cells whose top particle is sand, among covered cells whose centre lies in
    the circle ``d < R/2`` (W_I) or in the ring ``R/2 <= d < R`` (W_O);
    uncovered cells (background between the particles at the foot) do not
    count, as in :mod:`post.dip`.  Particles are weighted by their visible
    area; ``n_*`` count the particles visible in each region.
    """
    p, r, s = _check(positions, radii, is_sand)
    big_r = _check_radius(base_radius)
    raster = plan_raster(p, r, center, pixel)
    inner, outer = _raster_region_weights(raster, len(r), big_r, center)
    return _weighted("plan_view", s, inner, outer, big_r)


def volume_fractions(
    positions, radii, is_sand, base_radius, center=(0.0, 0.0), *, layer=None, pixel=None
) -> RegionFractions:
    """Volume fractions of sand in the inner core and the outer ring.

    A particle belongs to the core when its centre lies in the cylinder
    ``d < R/2`` and to the ring when ``R/2 <= d < R`` (d from the axis);
    particles are weighted by their volume (``r^3``).

    Parameters
    ----------
    positions, radii, is_sand : the truncated heap (``(N, 3)`` m, ``(N,)`` m,
        ``(N,)`` bool).
    base_radius : R (m).  center : heap axis ``(cx, cy)`` (m).
    layer : None -- every particle given: the bulk of the truncated heap's
        core and ring (``method="volume"``).  A thickness (m) -- only the skin:
        particles whose centre lies less than ``layer`` below the exposed
        surface straight above it, ``S(x, y) - z < layer``, with ``S`` the
        :func:`plan_raster` height (``method="volume_layer"``).  In the circle
        the exposed surface is the cut face, so the skin is the layer just
        below the cutting plane; in the ring it is the flank.  (A horizontal
        slab just below the plane would miss the ring: at mid height the
        heap's radius is only R/2.)  A surface particle has ``S - z`` about
        its radius, so ``layer`` should exceed the largest radius; a thicker
        layer counts more particles (less noise) but reaches material the
        camera does not see.
    pixel : raster cell (m) for ``S``; only used with ``layer``.
    """
    p, r, s = _check(positions, radii, is_sand)
    big_r = _check_radius(base_radius)
    keep = np.ones(len(r), dtype=bool)
    method = "volume"
    if layer is not None:
        thickness = float(layer)
        if not (math.isfinite(thickness) and thickness > 0):
            raise ValueError(f"layer must be a positive thickness (m) or None, got {layer}")
        raster = plan_raster(p, r, center, pixel)
        i, j = raster.cell_of(p)
        # the cell under a particle's centre is covered at least by the particle itself
        keep = raster.height[i, j] - p[:, 2] < thickness
        method = "volume_layer"
    d = _axis_distance(p, center)
    vol = r ** 3
    inner = np.where(keep & (d < 0.5 * big_r), vol, 0.0)
    outer = np.where(keep & (d >= 0.5 * big_r) & (d < big_r), vol, 0.0)
    return _weighted(method, s, inner, outer, big_r)


def cut_face_fractions(
    positions, radii, is_sand, base_radius, z_cut, center=(0.0, 0.0), *, pixel=None
) -> RegionFractions:
    """Sand fraction of the cut face in the circle, of the visible flank in the ring.

    Circle (W_I): the particles cut by the plane ``z = z_cut`` (``|z - z_cut| <
    r``) with centre at ``d < R/2``, weighted by their section area
    ``pi (r^2 - (z - z_cut)^2)`` -- the composition of the plane itself, free
    of the bias of a view from above toward particles poking out of it.
    Ring (W_O): the area fraction of sand seen from above in
    ``R/2 <= d < R`` (as :func:`plan_view_fractions`), since the ring is the
    flank, which the plane does not cut.

    Pass the truncated heap (its particles all have ``z < z_cut``); ``z_cut``
    and ``base_radius`` in m.
    """
    p, r, s = _check(positions, radii, is_sand)
    big_r = _check_radius(base_radius)
    offset = p[:, 2] - float(z_cut)
    section = np.where(np.abs(offset) < r, np.pi * (r * r - offset * offset), 0.0)
    inner = np.where(_axis_distance(p, center) < 0.5 * big_r, section, 0.0)
    raster = plan_raster(p, r, center, pixel)
    _, outer = _raster_region_weights(raster, len(r), big_r, center)
    return _weighted("cut_face", s, inner, outer, big_r)


def analyse_heap(
    positions,
    radii,
    is_sand,
    center=(0.0, 0.0),
    base_z: float = 0.0,
    *,
    cut_fraction: float = DEFAULT_CUT_FRACTION,
    layer=None,
    pixel=None,
) -> dict:
    """All estimators on one heap: geometry, truncation and sand fractions.

    ``positions`` ``(N, 3)`` m, ``radii`` ``(N,)`` m, ``is_sand`` ``(N,)`` bool:
    the connected heap before truncation.  The top is cut at
    ``cut_fraction`` of the apex height; ``layer`` (m, default two mean
    diameters) is the skin of ``volume_layer``.

    Returns a JSON-ready dict: ``apex_z``, ``base_radius``, ``z_cut`` (m),
    ``n_heap``, ``n_truncated`` and one :meth:`RegionFractions.to_dict` per
    estimator under ``plan_view``, ``volume``, ``volume_layer``, ``cut_face``.
    """
    p, r, s = _check(positions, radii, is_sand)
    apex_z, big_r = heap_geometry(p, r, center, base_z, pixel=pixel)
    z_cut = cut_height(apex_z, base_z, cut_fraction)
    kept = truncate(p, r, z_cut)
    pt, rt, st = p[kept], r[kept], s[kept]
    skin = 4.0 * float(r.mean()) if layer is None else float(layer)
    return {
        "apex_z": apex_z,
        "base_z": float(base_z),
        "base_radius": big_r,
        "z_cut": z_cut,
        "cut_fraction": float(cut_fraction),
        "layer": skin,
        "n_heap": int(len(r)),
        "n_truncated": int(np.count_nonzero(kept)),
        "plan_view": plan_view_fractions(pt, rt, st, big_r, center, pixel=pixel).to_dict(),
        "volume": volume_fractions(pt, rt, st, big_r, center).to_dict(),
        "volume_layer": volume_fractions(pt, rt, st, big_r, center, layer=skin, pixel=pixel).to_dict(),
        "cut_face": cut_face_fractions(pt, rt, st, big_r, z_cut, center, pixel=pixel).to_dict(),
    }
