"""Geometry or composition: how much of a heap's Cs its shape alone can make.

The regions of Eq. (5) are fixed by the heap's outline: the circle
``d < R/2`` and the ring ``R/2 <= d < R``, R the area-equivalent radius of the
silhouette, toe included.  A cone has its mid-height section at exactly R/2,
so the cut face *is* the circle; a heap with a long toe (or a rounded top)
has a cut face smaller (or larger) than R/2, and then the circle holds flank
as well as face, or the ring holds face as well as flank.  A heap whose
composition depends only on the depth below its free surface (a rubber-rich
skin, say) then gives plan-view and volume fractions that move with the
shape, in different directions, with no change of composition.  This module
separates the two:

* :func:`heap_shape` -- per heap: apex height, R, the flank slopes, the toe,
  the actual cut-face radius against R/2 and the centroid offset from the
  funnel axis; :func:`check_core` refuses a heap without a cut face worth the
  name (too flat, too few particles).
* :func:`depth_below_surface` and :func:`shell_fractions` -- composition by
  depth below the free surface of the poured heap, in shells that do not
  depend on R.
* :func:`region_weights`, :func:`fractions_from_weights` and
  :func:`relabel_counterfactual` -- the same heap with its labels shuffled,
  over all particles (no composition structure at all: the shape's own Cs,
  which should be 0 +- noise) or within depth shells (the depth profile kept,
  any radial structure beyond it destroyed: the Cs that the depth profile
  makes through this heap's shape).
* :func:`cs_sensitivity` -- Cs at R +- one mean diameter, at cut fractions
  0.45 / 0.50 / 0.55 and with the regions centred on the heap's centroid.

:func:`analyse_geometry` runs them all on one heap.

Conventions as :mod:`post.segregation`: lengths in m, ``positions`` ``(N, 3)``,
``radii`` ``(N,)``, ``is_sand`` ``(N,)`` bool, the funnel axis through
``center`` (default the origin), the base at ``base_z``; fractions in [0, 1],
Cs in [-1, 1].  The estimators are those of :func:`post.segregation.analyse_heap`
(``plan_view``, ``volume``, ``volume_layer``, ``cut_face``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from post import segregation as sg

__all__ = [
    "ESTIMATORS",
    "MIN_CORE_HEIGHT_DIAMETERS",
    "MIN_FACE_RATIO",
    "MAX_FACE_RATIO",
    "MIN_FACE_PARTICLES",
    "NoCoreError",
    "HeapShape",
    "heap_shape",
    "check_core",
    "depth_below_surface",
    "shell_fractions",
    "region_weights",
    "fractions_from_weights",
    "relabel_counterfactual",
    "depth_profile",
    "profile_cs",
    "truncated_strata",
    "cs_sensitivity",
    "analyse_geometry",
]

ESTIMATORS = ("plan_view", "volume", "volume_layer", "cut_face")

#: A heap lower than this (apex above base, in mean diameters) is cut within two
#: diameters of its base: the "core" below the cut face is one or two layers.
MIN_CORE_HEIGHT_DIAMETERS = 4.0
#: A cut face whose area-equivalent radius is below this fraction of R/2 leaves
#: most of the central circle to the flank: the circle no longer samples a face.
MIN_FACE_RATIO = 0.5
#: A cut face wider than this fraction of R/2 covers most of the outline: a
#: pancake or a mesa cut through its top layers, not a cone (a cone gives 1).
MAX_FACE_RATIO = 1.6
#: Fewer particles than this cut by the plane inside R/2: W_I of the face is noise.
MIN_FACE_PARTICLES = 30

_FIT_LOWER = (0.5, 0.9)  # flank fit range (fractions of R): the ring, foot excluded
_FIT_UPPER = (0.1, 0.5)  # the top cone that the cut removes, apex excluded


class NoCoreError(ValueError):
    """The heap has no cut face to speak of: Cs of its circle and ring would be noise or shape."""


# ------------------------------------------------------------------------ shape


@dataclass(frozen=True)
class HeapShape:
    """The geometry of one heap and of its cut (lengths in m, angles in degrees).

    ``height``: apex above the base.  ``base_radius``: R, the silhouette's
    area-equivalent radius.  ``cone_slope_deg``: ``atan(height / R)``, the
    slope of the cone with this height and outline.  ``slope_upper_deg`` /
    ``slope_lower_deg``: OLS slope of the free surface (sphere tops seen from
    above) against the distance from the axis over 0.1-0.5 R (the top cone)
    and 0.5-0.9 R (the flank under the ring).  ``toe``: R minus the radius
    where the lower flank's line meets the base (> 0: a foot that runs out
    beyond the straight flank).  ``cut_face_radius``: area-equivalent radius
    of the heap's section at ``z_cut`` (the cells where a sphere reaches
    above the plane, the same outer-edge rule as R at the base);
    ``face_ratio = cut_face_radius / (R / 2)``, 1 for a cone.
    ``centroid_offset``: distance of the silhouette's centroid (the centre
    DIP would take) from the funnel axis; ``mass_centroid_offset`` that of
    the particles' volume centroid.  ``n_face_core``: particles cut by the
    plane with centre inside R/2.  ``has_core`` and ``core_problem``: see
    :func:`check_core`.
    """

    apex_z: float
    base_z: float
    height: float
    base_radius: float
    mean_diameter: float
    cone_slope_deg: float
    slope_upper_deg: float
    slope_lower_deg: float
    toe: float
    cut_fraction: float
    z_cut: float
    cut_face_radius: float
    face_ratio: float
    centroid_x: float
    centroid_y: float
    centroid_offset: float
    mass_centroid_offset: float
    n_heap: int
    n_truncated: int
    n_face_core: int
    has_core: bool
    core_problem: str | None

    def to_dict(self) -> dict:
        """JSON-ready scalars (NaN becomes None)."""
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in asdict(self).items()}


def _surface_slope(d, height, lo, hi):
    """OLS of surface height (m) on axis distance (m) over ``lo <= d < hi``: (slope > 0 downhill, intercept)."""
    m = (d >= lo) & (d < hi)
    if np.count_nonzero(m) < 3 or np.ptp(d[m]) == 0:
        return math.nan, math.nan
    b, a = np.polyfit(d[m], height[m], 1)
    return -float(b), float(a)


def _core_problem(height, mean_diameter, face_ratio, n_face_core) -> str | None:
    if not height >= MIN_CORE_HEIGHT_DIAMETERS * mean_diameter:
        return (f"heap only {height / mean_diameter:.1f} mean diameters high (< {MIN_CORE_HEIGHT_DIAMETERS:g}): "
                f"the cut at mid height lies within {0.5 * height / mean_diameter:.1f} diameters of the base")
    if not face_ratio >= MIN_FACE_RATIO:
        return f"cut face radius only {face_ratio:.2f} of R/2 (< {MIN_FACE_RATIO:g}): the circle is mostly flank"
    if face_ratio > MAX_FACE_RATIO:
        return (f"cut face radius {face_ratio:.2f} of R/2 (> {MAX_FACE_RATIO:g}): the plane cuts a flat top, "
                f"the ring is mostly cut face")
    if n_face_core < MIN_FACE_PARTICLES:
        return f"only {n_face_core} particles cut by the plane inside R/2 (< {MIN_FACE_PARTICLES})"
    return None


def heap_shape(positions, radii, center=(0.0, 0.0), base_z: float = 0.0, *,
               cut_fraction: float = sg.DEFAULT_CUT_FRACTION, base_radius=None, pixel=None) -> HeapShape:
    """Geometry of the whole (untruncated) connected heap and of its cut; see :class:`HeapShape`.

    ``positions`` ``(N, 3)`` m, ``radii`` ``(N,)`` m; ``base_radius`` (m)
    overrides R (default :func:`post.segregation.heap_geometry`'s).  Never
    raises for a flat heap: ``has_core`` is False and ``core_problem`` says
    why (use :func:`check_core` to refuse).
    """
    p, r = sg._check(positions, radii)
    apex_z, big_r = sg.heap_geometry(p, r, center, base_z, pixel=pixel)
    if base_radius is not None:
        big_r = sg._check_radius(base_radius)
    z_cut = sg.cut_height(apex_z, base_z, cut_fraction)
    height = apex_z - float(base_z)
    raster = sg.plan_raster(p, r, center, pixel)
    cell = raster.pixel ** 2
    silhouette = sg._filled_silhouette(raster.covered)
    x, y = raster.cell_centres()
    gx, gy = np.meshgrid(x, y)  # rows along y, as the raster
    cx, cy = float(gx[silhouette].mean()), float(gy[silhouette].mean())
    # the section at z_cut by the rule that gives R at the base: cells where a sphere reaches above it
    above = raster.height > z_cut
    face = sg._filled_silhouette(above) if np.any(above) else above
    face_radius = math.sqrt(np.count_nonzero(face) * cell / math.pi)
    d = raster.axis_distance(center)[raster.covered]
    s_top = raster.height[raster.covered]
    slope_lo, a_lo = _surface_slope(d, s_top, *(f * big_r for f in _FIT_LOWER))
    slope_up, _ = _surface_slope(d, s_top, *(f * big_r for f in _FIT_UPPER))
    toe = big_r - (a_lo - float(base_z)) / slope_lo if slope_lo > 0 else math.nan
    vol = r ** 3
    mass_xy = (p[:, :2] * vol[:, None]).sum(axis=0) / vol.sum()
    kept = sg.truncate(p, r, z_cut)
    on_plane = kept & (np.abs(p[:, 2] - z_cut) < r) & (sg._axis_distance(p, center) < 0.5 * big_r)
    mean_d = 2.0 * float(r.mean())
    ratio = face_radius / (0.5 * big_r)
    problem = _core_problem(height, mean_d, ratio, int(np.count_nonzero(on_plane)))
    angle = lambda t: math.degrees(math.atan(t)) if math.isfinite(t) and t > 0 else math.nan  # noqa: E731
    return HeapShape(
        apex_z=float(apex_z), base_z=float(base_z), height=height, base_radius=big_r, mean_diameter=mean_d,
        cone_slope_deg=angle(height / big_r), slope_upper_deg=angle(slope_up), slope_lower_deg=angle(slope_lo),
        toe=float(toe), cut_fraction=float(cut_fraction), z_cut=z_cut, cut_face_radius=face_radius,
        face_ratio=ratio, centroid_x=cx, centroid_y=cy,
        centroid_offset=math.hypot(cx - float(center[0]), cy - float(center[1])),
        mass_centroid_offset=math.hypot(mass_xy[0] - float(center[0]), mass_xy[1] - float(center[1])),
        n_heap=int(len(r)), n_truncated=int(np.count_nonzero(kept)), n_face_core=int(np.count_nonzero(on_plane)),
        has_core=problem is None, core_problem=problem)


def check_core(shape: HeapShape) -> HeapShape:
    """``shape`` unchanged if the heap has a core; else raise :class:`NoCoreError` saying why.

    A heap has a core when it is at least :data:`MIN_CORE_HEIGHT_DIAMETERS`
    mean diameters high, its cut face's radius lies between
    :data:`MIN_FACE_RATIO` and :data:`MAX_FACE_RATIO` of R/2 and the plane
    cuts at least :data:`MIN_FACE_PARTICLES` particles inside R/2.  Below
    that, the circle and ring of Eq. (5) sample a pancake, a mesa's top or a
    flank, and any Cs would be plausible-looking noise.
    """
    if not shape.has_core:
        raise NoCoreError(f"no core to measure: {shape.core_problem}")
    return shape


# --------------------------------------------------------------------- depth


def depth_below_surface(positions, radii, center=(0.0, 0.0), *, pixel=None) -> np.ndarray:
    """Vertical depth ``(N,)`` (m) of each particle centre below the free surface straight above it.

    ``S(x, y) - z`` with ``S`` the :func:`post.segregation.plan_raster` height
    (the highest sphere top over the cell holding the centre).  Pass the
    whole poured heap, so that S is its free surface, not the cut: the
    depth then depends neither on R nor on the cut.  A particle on the
    surface has depth about its radius (its own top); the normal depth below
    a flank of slope theta is ``depth * cos(theta)``.
    """
    p, r = sg._check(positions, radii)
    raster = sg.plan_raster(p, r, center, pixel)
    i, j = raster.cell_of(p)
    # the cell under a centre is covered at least by that particle, so S is finite
    return raster.height[i, j] - p[:, 2]


def shell_fractions(depth, radii, is_sand, thickness: float, n_shells: int, mask=None) -> dict:
    """Volume fraction of sand in shells of depth ``[k t, (k+1) t)``, k = 0 .. n_shells - 1.

    ``depth`` ``(N,)`` m (:func:`depth_below_surface`), ``radii`` ``(N,)`` m,
    ``is_sand`` ``(N,)`` bool, ``thickness`` t (m), ``mask`` ``(N,)`` bool
    (default all) restricts the particles.  Returns arrays of shape
    ``(n_shells,)``: ``depth_lo`` / ``depth_hi`` (m), ``sand_fraction``
    (NaN for an empty shell), ``n`` particles, ``stderr`` (binomial with
    Kish's effective number, as :mod:`post.segregation`).
    """
    dep = np.asarray(depth, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    s = np.asarray(is_sand, dtype=bool)
    t = float(thickness)
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"thickness must be a positive length (m), got {thickness}")
    keep = np.ones(len(dep), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    shell = np.floor(dep / t).astype(np.int64)
    keep = keep & (shell >= 0) & (shell < n_shells)
    w = r ** 3
    k = shell[keep]
    tot = np.bincount(k, w[keep], minlength=n_shells)
    sand = np.bincount(k, (w * s)[keep], minlength=n_shells)
    sq = np.bincount(k, (w * w)[keep], minlength=n_shells)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(tot > 0, sand / tot, np.nan)
        n_eff = np.where(sq > 0, tot * tot / sq, 0.0)
        err = np.where(n_eff > 0, np.sqrt(frac * (1.0 - frac) / n_eff), np.nan)
    edges = t * np.arange(n_shells + 1)
    return {"depth_lo": edges[:-1], "depth_hi": edges[1:], "sand_fraction": frac,
            "n": np.bincount(k, minlength=n_shells), "stderr": err}


# ------------------------------------------------------- weights and labels


def region_weights(positions, radii, base_radius, z_cut, center=(0.0, 0.0), *, layer, pixel=None) -> dict:
    """Per-particle weights of every estimator in the circle and the ring, independent of the labels.

    Pass the truncated heap (``(N, 3)`` m, ``(N,)`` m), R and ``z_cut`` (m)
    and the ``volume_layer`` skin ``layer`` (m).  Returns ``{estimator:
    (inner (N,), outer (N,))}`` float weights -- visible area (m^2) for
    ``plan_view``, volume (``r^3``) for ``volume`` and ``volume_layer``,
    section area (m^2) in the circle and visible area in the ring for
    ``cut_face`` -- exactly those of :mod:`post.segregation`'s estimators, so
    W for any labelling is a weighted mean (:func:`fractions_from_weights`)
    and shuffles need no new raster.
    """
    p, r = sg._check(positions, radii)
    big_r = sg._check_radius(base_radius)
    raster = sg.plan_raster(p, r, center, pixel)
    area_in, area_out = sg._raster_region_weights(raster, len(r), big_r, center)
    d = sg._axis_distance(p, center)
    vol = r ** 3
    in_core, in_ring = d < 0.5 * big_r, (d >= 0.5 * big_r) & (d < big_r)
    i, j = raster.cell_of(p)
    skin = raster.height[i, j] - p[:, 2] < float(layer)
    offset = p[:, 2] - float(z_cut)
    section = np.where(np.abs(offset) < r, np.pi * (r * r - offset * offset), 0.0)
    return {
        "plan_view": (area_in, area_out),
        "volume": (np.where(in_core, vol, 0.0), np.where(in_ring, vol, 0.0)),
        "volume_layer": (np.where(skin & in_core, vol, 0.0), np.where(skin & in_ring, vol, 0.0)),
        "cut_face": (np.where(in_core, section, 0.0), area_out),
    }


def fractions_from_weights(inner, outer, labels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """W_I, W_O and Cs for labellings ``labels`` ``(N,)`` or ``(K, N)`` bool (True: sand).

    ``inner``, ``outer``: ``(N,)`` weights (:func:`region_weights`).  Returns
    three arrays of shape ``()`` or ``(K,)``; NaN for an empty region.
    """
    lab = np.asarray(labels, dtype=np.float64)
    wi, wo = np.asarray(inner, dtype=np.float64), np.asarray(outer, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        f_in = (lab @ wi) / wi.sum()
        f_out = (lab @ wo) / wo.sum()
    return f_in, f_out, sg.segregation_coefficient(f_in, f_out)


def _shuffled(is_sand, rng, n, strata):
    """``(n, N)`` bool: ``n`` permutations of ``is_sand``, within each stratum if given."""
    s = np.asarray(is_sand, dtype=bool)
    out = np.empty((n, len(s)), dtype=bool)
    groups = [np.arange(len(s))] if strata is None else [np.flatnonzero(strata == g) for g in np.unique(strata)]
    for idx in groups:
        # a random key per (shuffle, particle), argsort = a uniform permutation per row
        perm = np.argsort(rng.random((n, len(idx))), axis=1)
        out[:, idx] = s[idx][perm]
    return out


def relabel_counterfactual(weights: dict, is_sand, *, n_shuffles: int = 200, seed: int = 0, strata=None) -> dict:
    """Cs of the same heap with its labels permuted: the part of Cs that is not composition.

    ``weights``: :func:`region_weights` of the truncated heap, ``is_sand``
    ``(N,)`` bool its labels.  ``strata`` ``(N,)`` int (default none):
    permute only within each stratum, e.g. depth shells, which keeps the
    composition-by-depth profile and destroys any other structure.  Without
    strata the shuffled heap has no composition structure and its Cs
    measures the shape's own bias (expected 0); with depth strata it is the
    Cs that the depth profile alone produces through this heap's shape.

    Returns ``{estimator: {"Cs_real", "mean", "sd", "lo", "hi"}}``: the real
    Cs, the mean and standard deviation of the shuffled Cs and its central
    95 % range over ``n_shuffles`` permutations (seeded: reproducible).
    """
    rng = np.random.default_rng(seed)
    labels = _shuffled(is_sand, rng, int(n_shuffles), None if strata is None else np.asarray(strata))
    out = {}
    for name, (wi, wo) in weights.items():
        cs = fractions_from_weights(wi, wo, labels)[2]
        lo, hi = np.nanpercentile(cs, [2.5, 97.5])
        out[name] = {"Cs_real": float(fractions_from_weights(wi, wo, is_sand)[2]), "mean": float(np.nanmean(cs)),
                     "sd": float(np.nanstd(cs, ddof=1)), "lo": float(lo), "hi": float(hi)}
    return out


def depth_profile(strata, is_sand, n_strata: int) -> np.ndarray:
    """``(n_strata,)`` share of sand particles in each depth stratum (NaN where empty): the expected
    label of a particle when labels are shuffled within strata, as :func:`relabel_counterfactual`
    does. ``strata`` ``(N,)`` int in ``[0, n_strata)``, ``is_sand`` ``(N,)`` bool."""
    k = np.asarray(strata, dtype=np.int64)
    s = np.asarray(is_sand, dtype=np.float64)
    n = np.bincount(k, minlength=n_strata).astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(n > 0, np.bincount(k, s, minlength=n_strata) / n, np.nan)


def profile_cs(weights: dict, strata, profile) -> dict:
    """Cs of every estimator when each particle is sand with the probability ``profile[stratum]``.

    ``weights``: :func:`region_weights` of a truncated heap, ``strata`` ``(N,)`` its particles' depth
    strata, ``profile`` ``(n_strata,)`` shares (:func:`depth_profile`), of this heap or of another:
    with the heap's own profile this is the expectation of the within-depth shuffle's Cs (the
    fractions' ratio aside); with another heap's profile it reads that composition by depth through
    this heap's shape and regions. Returns ``{estimator: Cs}``; NaN where a stratum of the heap has no
    share in ``profile``.
    """
    expected = np.asarray(profile, dtype=np.float64)[np.asarray(strata, dtype=np.int64)]
    if not np.isfinite(expected).all():
        return {name: math.nan for name in weights}
    return {name: float(fractions_from_weights(wi, wo, expected)[2]) for name, (wi, wo) in weights.items()}


# -------------------------------------------------------------- sensitivity


def _cs_at(p, r, s, big_r, apex_z, base_z, cut_fraction, center, layer, pixel) -> dict:
    z_cut = sg.cut_height(apex_z, base_z, cut_fraction)
    kept = sg.truncate(p, r, z_cut)
    w = region_weights(p[kept], r[kept], big_r, z_cut, center, layer=layer, pixel=pixel)
    return {name: float(fractions_from_weights(wi, wo, s[kept])[2]) for name, (wi, wo) in w.items()}


def cs_sensitivity(positions, radii, is_sand, shape: HeapShape, center=(0.0, 0.0), *,
                   layer=None, pixel=None, cut_fractions=(0.45, 0.50, 0.55)) -> list[dict]:
    """Cs of every estimator when one choice of the measurement moves.

    ``shape``: :func:`heap_shape` of the same whole heap (``positions`` ``(N,
    3)`` m, ``radii`` ``(N,)`` m, ``is_sand`` ``(N,)`` bool).  Rows
    ``{"vary", "value", <estimator>: Cs}``: ``vary="R"`` at R - D, R, R + D
    (D the mean diameter; ``value`` in m), ``"cut_fraction"`` at each of
    ``cut_fractions`` (R fixed: the cut moves the plane, not the outline),
    ``"center"`` at the funnel axis (``value`` 0) and at the silhouette's
    centroid (``value`` its offset, m) with apex, R and cut kept.  ``layer``
    (m) defaults to two mean diameters, as :func:`post.segregation.analyse_heap`.
    """
    p, r, s = sg._check(positions, radii, is_sand)
    skin = shape.mean_diameter * 2.0 if layer is None else float(layer)
    args = (shape.apex_z, shape.base_z)
    rows = []
    for dr in (-shape.mean_diameter, 0.0, shape.mean_diameter):
        big_r = shape.base_radius + dr
        rows.append({"vary": "R", "value": big_r,
                     **_cs_at(p, r, s, big_r, *args, shape.cut_fraction, center, skin, pixel)})
    for f in cut_fractions:
        rows.append({"vary": "cut_fraction", "value": float(f),
                     **_cs_at(p, r, s, shape.base_radius, *args, f, center, skin, pixel)})
    for value, c in ((0.0, center), (shape.centroid_offset, (shape.centroid_x, shape.centroid_y))):
        rows.append({"vary": "center", "value": value,
                     **_cs_at(p, r, s, shape.base_radius, *args, shape.cut_fraction, c, skin, pixel)})
    return rows


# ------------------------------------------------------------------ all of it


def truncated_strata(positions, radii, center=(0.0, 0.0), base_z: float = 0.0, *,
                     cut_fraction: float = sg.DEFAULT_CUT_FRACTION, layer=None, pixel=None,
                     shell_diameters: float = 1.0, n_shells: int = 6):
    """What the labels are read through: the heap's shape, every particle's depth below the free
    surface ``(N,)`` m, the truncated heap's mask ``(N,)``, its :func:`region_weights` and its
    particles' depth strata (shells of ``shell_diameters`` mean diameters, the deepest one open).
    Raises :class:`NoCoreError` for a heap without a core."""
    p, r = sg._check(positions, radii)
    shape = check_core(heap_shape(p, r, center, base_z, cut_fraction=cut_fraction, pixel=pixel))
    skin = shape.mean_diameter * 2.0 if layer is None else float(layer)
    thickness = shell_diameters * shape.mean_diameter
    depth = depth_below_surface(p, r, center, pixel=pixel)
    kept = sg.truncate(p, r, shape.z_cut)
    weights = region_weights(p[kept], r[kept], shape.base_radius, shape.z_cut, center, layer=skin, pixel=pixel)
    strata = np.minimum(np.floor(depth[kept] / thickness).astype(np.int64), n_shells - 1)
    return shape, depth, kept, weights, strata


def analyse_geometry(positions, radii, is_sand, center=(0.0, 0.0), base_z: float = 0.0, *,
                     cut_fraction: float = sg.DEFAULT_CUT_FRACTION, layer=None, pixel=None,
                     shell_diameters: float = 1.0, n_shells: int = 6, n_shuffles: int = 200,
                     seed: int = 0, sensitivity: bool = True) -> dict:
    """Shape, depth profile, relabelling counterfactuals and sensitivities of one whole heap.

    ``positions`` ``(N, 3)`` m, ``radii`` ``(N,)`` m, ``is_sand`` ``(N,)``
    bool: the connected heap before truncation.  Raises :class:`NoCoreError`
    for a heap without a core (:func:`check_core`).  Shells are
    ``shell_diameters`` mean diameters thick, over the whole heap (``shells``)
    and, for comparison with the circle, the truncated heap's core
    ``d < R/2`` (``shells_core``) and ring (``shells_ring``).  The depth
    strata of the counterfactual are the same shells, the deepest one open.

    Returns a JSON-ready dict: ``shape`` (:meth:`HeapShape.to_dict`),
    ``shells*`` (lists per shell), ``shuffle_all`` and ``shuffle_in_depth``
    (:func:`relabel_counterfactual`), ``sensitivity`` (:func:`cs_sensitivity`
    rows, or None).
    """
    p, r, s = sg._check(positions, radii, is_sand)
    shape, depth, kept, weights, strata = truncated_strata(p, r, center, base_z, cut_fraction=cut_fraction,
                                                           layer=layer, pixel=pixel, shell_diameters=shell_diameters,
                                                           n_shells=n_shells)
    skin = shape.mean_diameter * 2.0 if layer is None else float(layer)
    thickness = shell_diameters * shape.mean_diameter
    d = sg._axis_distance(p, center)

    def listed(block):
        return {k: [None if isinstance(v, float) and math.isnan(v) else v for v in np.asarray(a).tolist()]
                for k, a in block.items()}

    shells = {"shells": listed(shell_fractions(depth, r, s, thickness, n_shells)),
              "shells_core": listed(shell_fractions(depth, r, s, thickness, n_shells,
                                                    kept & (d < 0.5 * shape.base_radius))),
              "shells_ring": listed(shell_fractions(depth, r, s, thickness, n_shells,
                                                    kept & (d >= 0.5 * shape.base_radius) & (d < shape.base_radius)))}
    return {
        "shape": shape.to_dict(),
        "shell_thickness": thickness,
        **shells,
        "shuffle_all": relabel_counterfactual(weights, s[kept], n_shuffles=n_shuffles, seed=seed),
        "shuffle_in_depth": relabel_counterfactual(weights, s[kept], n_shuffles=n_shuffles, seed=seed + 1,
                                                   strata=strata),
        "sensitivity": cs_sensitivity(p, r, s, shape, center, layer=skin, pixel=pixel) if sensitivity else None,
    }
