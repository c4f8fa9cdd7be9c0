"""Segregation estimators on synthetic heaps of known segregation (no mocks).

The heaps are built here, independently of ``post.segregation``: a jittered
face-centred cubic lattice (nearest neighbours 2 mm apart, so spheres of the
DEM's radii 0.77-1.0 mm do not overlap; volume fraction ~0.5) cut to a cone
of 30 degrees and 36 mm base radius, ~4.8k spheres, built in ~20 ms.  A
particle at distance d from the axis is sand with a planted probability
p(d / R0), e.g. 0.8 at the axis falling linearly to 0.2 at the foot, or a step
(sand inside R/2, rubber outside).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from post import segregation as sg

SIZES = np.array([0.77, 0.83, 0.89, 0.95, 1.00]) * 1e-3  # m, the DEM's radii
R0 = 0.036  # m, planted base radius of the cone of centres
ANGLE = 30.0  # degrees


def gradient(x):
    """Planted sand probability: 0.8 on the axis, 0.2 at the foot (x = d / R0)."""
    return 0.8 - 0.6 * np.clip(x, 0.0, 1.0)


def cone_heap(seed, sand_probability=None, base_radius=R0, angle_deg=ANGLE):
    """Spheres filling a cone on the base z = 0, axis x = y = 0.

    Returns positions (N, 3) m, radii (N,) m, is_sand (N,) bool; sand with
    probability ``sand_probability(d / base_radius)`` (default 0.5, well mixed).
    """
    rng = np.random.default_rng(seed)
    a = 2.0e-3 * math.sqrt(2.0)  # cubic cell of an FCC lattice with neighbours 2 mm apart
    tan = math.tan(math.radians(angle_deg))
    n = int(math.ceil(base_radius / a)) + 1
    cells = np.stack(np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1),
                                 np.arange(int(math.ceil(base_radius * tan / a)) + 1),
                                 indexing="ij"), axis=-1).reshape(-1, 1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    pos = (a * (cells + basis)).reshape(-1, 3) + np.array([0.0, 0.0, 1.0e-3])
    pos += rng.uniform(-1e-4, 1e-4, pos.shape)
    pos = pos[pos[:, 2] < (base_radius - np.hypot(pos[:, 0], pos[:, 1])) * tan]
    radii = rng.choice(SIZES, len(pos))
    pos[:, 2] = np.maximum(pos[:, 2], radii)  # resting on the base, not through it
    d = np.hypot(pos[:, 0], pos[:, 1])
    prob = 0.5 if sand_probability is None else sand_probability(d / base_radius)
    return pos, radii, rng.random(len(pos)) < prob


def truncated(pos, radii, sand, fraction=0.5):
    apex, big_r = sg.heap_geometry(pos, radii)
    z_cut = sg.cut_height(apex, 0.0, fraction)
    keep = sg.truncate(pos, radii, z_cut)
    return pos[keep], radii[keep], sand[keep], big_r, z_cut


def brute_force_raster(pos, radii, x, y):
    """Top particle index and surface height over every cell centre, (cells x particles) at once."""
    gx, gy = np.meshgrid(x, y)  # rows along y
    d2 = (gx.ravel()[:, None] - pos[None, :, 0]) ** 2 + (gy.ravel()[:, None] - pos[None, :, 1]) ** 2
    h = np.where(d2 < radii ** 2, pos[None, :, 2] + np.sqrt(np.maximum(radii ** 2 - d2, 0.0)), -np.inf)
    top = np.argmax(h, axis=1)
    best = h[np.arange(len(top)), top]
    top = np.where(np.isfinite(best), top, -1)
    return top.reshape(gx.shape), best.reshape(gx.shape)


def region_truth(d, big_r, weights, sand):
    """Weighted sand fractions of d < R/2 and R/2 <= d < R, by binning (np.digitize)."""
    zone = np.digitize(d, [0.5 * big_r, big_r])  # 0 circle, 1 ring, 2 outside
    return [float(np.sum(weights[(zone == k) & sand]) / np.sum(weights[zone == k])) for k in (0, 1)]


# ------------------------------------------------------------------ Eq. 5


def test_segregation_coefficient_values():
    assert sg.segregation_coefficient(0.6986, 0.3209) == pytest.approx(0.3704, abs=1e-4)
    assert sg.segregation_coefficient(69.86, 32.09) == pytest.approx(0.3704, abs=1e-4)  # percent
    assert sg.segregation_coefficient(0.5, 0.5) == 0.0
    assert sg.segregation_coefficient(1.0, 0.0) == 1.0
    assert math.isnan(sg.segregation_coefficient(0.0, 0.0))
    arr = sg.segregation_coefficient(np.array([0.6, 0.0]), np.array([0.2, 0.0]))
    assert arr[0] == pytest.approx(0.5) and math.isnan(arr[1])


# ---------------------------------------------------------- cut and truncate


def test_cut_height_and_truncate_keep_centres_below_the_plane():
    pos, radii, _ = cone_heap(1)
    apex, _ = sg.heap_geometry(pos, radii)
    assert sg.cut_height(apex) == pytest.approx(0.5 * apex)
    assert sg.cut_height(0.03, base_z=0.01, fraction=0.25) == pytest.approx(0.015)
    z_cut = sg.cut_height(apex, 0.0, 0.5)
    keep = sg.truncate(pos, radii, z_cut)
    assert keep.dtype == bool and keep.shape == (len(pos),)
    assert np.all(pos[keep, 2] < z_cut) and np.all(pos[~keep, 2] >= z_cut)
    assert 0.7 < keep.mean() < 0.95  # a cone keeps 7/8 of its volume below mid height
    # a kept particle may stick out of the plane by at most its radius
    assert np.all(pos[keep, 2] + radii[keep] < z_cut + radii[keep] + 1e-15)
    for bad in (0.0, 1.0, 1.5):
        with pytest.raises(ValueError):
            sg.cut_height(apex, 0.0, bad)


# ------------------------------------------------------------- plan raster


def test_plan_raster_is_an_exact_z_buffer_of_spheres():
    rng = np.random.default_rng(7)
    n = 160
    pos = np.column_stack([rng.uniform(-6e-3, 6e-3, n), rng.uniform(-6e-3, 6e-3, n),
                           rng.uniform(0.0, 3e-3, n)])
    radii = rng.choice(SIZES, n)
    ras = sg.plan_raster(pos, radii, center=(0.0, 0.0), pixel=0.2e-3)
    x, y = ras.cell_centres()
    top, height = brute_force_raster(pos, radii, x, y)
    np.testing.assert_array_equal(ras.index, top)
    np.testing.assert_allclose(ras.height[top >= 0], height[top >= 0], rtol=0, atol=1e-12)
    assert np.all(np.isneginf(ras.height[top < 0]))
    # the painter's order of sphere tops would differ somewhere: the z-buffer matters
    painted = np.full(top.shape, -1)
    gx, gy = np.meshgrid(x, y)
    for i in np.argsort(pos[:, 2] + radii):
        painted[(gx - pos[i, 0]) ** 2 + (gy - pos[i, 1]) ** 2 < radii[i] ** 2] = i
    assert np.any(painted != top)
    # the grid covers every particle, cells map back to themselves
    assert np.all(ras.covered[ras.cell_of(pos)])
    i, j = ras.cell_of(np.column_stack([x[[3, 10]], y[[5, 20]]]))
    np.testing.assert_array_equal(i, [5, 20])
    np.testing.assert_array_equal(j, [3, 10])


def test_plan_view_fractions_match_brute_force_cells():
    rng = np.random.default_rng(3)
    n = 220
    d = 8e-3 * np.sqrt(rng.random(n))
    phi = rng.uniform(0, 2 * np.pi, n)
    pos = np.column_stack([d * np.cos(phi), d * np.sin(phi), rng.uniform(0, 2e-3, n)])
    radii = rng.choice(SIZES, n)
    sand = rng.random(n) < np.where(d < 4e-3, 0.8, 0.3)
    big_r = 8.5e-3
    pixel = 0.2e-3
    res = sg.plan_view_fractions(pos, radii, sand, big_r, pixel=pixel)
    x, y = sg.plan_raster(pos, radii, pixel=pixel).cell_centres()
    top, _ = brute_force_raster(pos, radii, x, y)
    dist = np.hypot(*np.meshgrid(x, y))
    covered = top >= 0
    truth = region_truth(dist[covered], big_r, np.ones(covered.sum()), sand[top[covered]])
    assert res.method == "plan_view"
    assert res.sand_fraction_inner == pytest.approx(truth[0], abs=1e-12)
    assert res.sand_fraction_outer == pytest.approx(truth[1], abs=1e-12)
    assert res.Cs == pytest.approx((truth[0] - truth[1]) / (truth[0] + truth[1]), abs=1e-12)
    inner_ids = np.unique(top[covered & (dist < 0.5 * big_r)])
    assert res.n_inner == len(inner_ids) and res.n_sand_inner == int(sand[inner_ids].sum())
    assert 1 < res.n_eff_inner <= res.n_inner


# ---------------------------------------------------------------- geometry


def test_heap_geometry_apex_and_silhouette_radius():
    pos, radii, _ = cone_heap(2)
    apex, big_r = sg.heap_geometry(pos, radii)
    tops = pos[:, 2] + radii
    assert tops.max() - 1.5e-3 < apex <= tops.max()
    assert R0 * math.tan(math.radians(ANGLE)) - 2e-3 < apex
    # the foot of this lattice heap is ragged between ~31 and ~35 mm
    outer_edge = np.max(np.hypot(pos[:, 0], pos[:, 1]) + radii)
    assert 0.9 * R0 < big_r < outer_edge
    # moving the heap and its axis together changes nothing but rounding to a cell
    shift = np.array([5e-3, -3e-3, 0.0])
    apex2, big_r2 = sg.heap_geometry(pos + shift, radii, center=shift[:2])
    assert apex2 == pytest.approx(apex, abs=1e-12)
    assert big_r2 == pytest.approx(big_r, abs=0.25 * SIZES.min())  # one raster cell
    with pytest.raises(ValueError):
        sg.heap_geometry(pos, radii, base_z=1.0)


# ---------------------------------------------------------- volume fractions


def test_volume_fractions_match_count_truth_and_planted_gradient():
    pos, radii, sand = cone_heap(4, gradient)
    p, r, s, big_r, _ = truncated(pos, radii, sand)
    res = sg.volume_fractions(p, r, s, big_r)
    d = np.hypot(p[:, 0], p[:, 1])
    truth = region_truth(d, big_r, r ** 3, s)
    assert res.method == "volume"
    assert res.sand_fraction_inner == pytest.approx(truth[0], abs=1e-12)
    assert res.sand_fraction_outer == pytest.approx(truth[1], abs=1e-12)
    zone = np.digitize(d, [0.5 * big_r, big_r])
    assert (res.n_inner, res.n_outer) == (np.sum(zone == 0), np.sum(zone == 1))
    assert res.n_sand_inner == np.sum((zone == 0) & s)
    # the planted expectation, within 3 standard errors
    planted = [np.sum(r[zone == k] ** 3 * gradient(d[zone == k] / R0)) / np.sum(r[zone == k] ** 3)
               for k in (0, 1)]
    assert abs(res.sand_fraction_inner - planted[0]) < 3 * res.stderr_inner
    assert abs(res.sand_fraction_outer - planted[1]) < 3 * res.stderr_outer
    cs_planted = (planted[0] - planted[1]) / (planted[0] + planted[1])
    assert res.Cs > 0.1 and abs(res.Cs - cs_planted) < 3 * res.Cs_stderr


def test_volume_layer_is_the_skin_under_the_exposed_surface():
    pos, radii, sand = cone_heap(5, gradient)
    p, r, s, big_r, z_cut = truncated(pos, radii, sand)
    bulk = sg.volume_fractions(p, r, s, big_r)
    deep = sg.volume_fractions(p, r, s, big_r, layer=1.0)  # 1 m: every particle
    assert deep.method == "volume_layer"
    assert deep.sand_fraction_inner == bulk.sand_fraction_inner
    assert deep.sand_fraction_outer == bulk.sand_fraction_outer
    layer = 4 * SIZES.mean()
    skin = sg.volume_fractions(p, r, s, big_r, layer=layer)
    d = np.hypot(p[:, 0], p[:, 1])
    # in the circle the skin is a slab just below the cut (the surface there is within
    # a radius of the plane), in the ring it follows the flank down to the foot
    slab = (d < 0.5 * big_r) & (p[:, 2] > z_cut - layer - 2 * SIZES.max())
    assert 0 < skin.n_inner <= slab.sum()
    assert skin.n_inner > 0.5 * np.sum((d < 0.5 * big_r) & (p[:, 2] > z_cut - layer + SIZES.max()))
    assert 0.2 * bulk.n_outer < skin.n_outer < 0.8 * bulk.n_outer
    # the planted gradient shows in the skin too
    assert skin.sand_fraction_inner > skin.sand_fraction_outer + 0.1
    with pytest.raises(ValueError):
        sg.volume_fractions(p, r, s, big_r, layer=0.0)


# ------------------------------------------------------- all the estimators


def test_step_segregation_is_recovered_by_every_estimator():
    pos, radii, _ = cone_heap(6)
    apex, big_r = sg.heap_geometry(pos, radii)
    sand = np.hypot(pos[:, 0], pos[:, 1]) < 0.5 * big_r
    z_cut = sg.cut_height(apex)
    keep = sg.truncate(pos, radii, z_cut)
    p, r, s = pos[keep], radii[keep], sand[keep]
    vol = sg.volume_fractions(p, r, s, big_r)
    assert (vol.sand_fraction_inner, vol.sand_fraction_outer, vol.Cs) == (1.0, 0.0, 1.0)
    assert vol.n_sand_outer == 0 and vol.n_sand_inner == vol.n_inner
    # seen from above, only discs straddling R/2 spill over the boundary
    plan = sg.plan_view_fractions(p, r, s, big_r)
    assert plan.sand_fraction_inner > 0.95 and plan.sand_fraction_outer < 0.05 and plan.Cs > 0.9
    face = sg.cut_face_fractions(p, r, s, big_r, z_cut)
    assert face.sand_fraction_inner == 1.0 and face.n_inner > 100
    assert face.sand_fraction_outer == plan.sand_fraction_outer


def test_gradient_is_recovered_from_above_and_on_the_cut_face():
    pos, radii, sand = cone_heap(8, gradient)
    p, r, s, big_r, z_cut = truncated(pos, radii, sand)
    plan = sg.plan_view_fractions(p, r, s, big_r)
    face = sg.cut_face_fractions(p, r, s, big_r, z_cut)
    # expectation: the planted probability at the visible particles' centres, area-weighted
    ras = sg.plan_raster(p, r)
    top = ras.index[ras.covered]
    dist = ras.axis_distance()[ras.covered]
    d_top = np.hypot(p[top, 0], p[top, 1])
    expect = [np.mean(gradient(d_top[m] / R0)) for m in (dist < 0.5 * big_r,
                                                         (dist >= 0.5 * big_r) & (dist < big_r))]
    assert abs(plan.sand_fraction_inner - expect[0]) < 3 * plan.stderr_inner
    assert abs(plan.sand_fraction_outer - expect[1]) < 3 * plan.stderr_outer
    assert plan.Cs > 0.1
    assert face.n_inner < plan.n_inner  # only the particles cut by the plane
    cut = (np.abs(p[:, 2] - z_cut) < r) & (np.hypot(p[:, 0], p[:, 1]) < 0.5 * big_r)
    assert face.n_inner == cut.sum()
    d_cut = np.hypot(p[cut, 0], p[cut, 1])
    section = np.pi * (r[cut] ** 2 - (p[cut, 2] - z_cut) ** 2)
    assert face.sand_fraction_inner == pytest.approx(np.sum(section * s[cut]) / np.sum(section), abs=1e-12)
    assert abs(face.sand_fraction_inner - np.mean(gradient(d_cut / R0))) < 3 * face.stderr_inner


def test_well_mixed_heap_gives_cs_consistent_with_zero():
    pos, radii, _ = cone_heap(9)
    apex, big_r = sg.heap_geometry(pos, radii)
    z_cut = sg.cut_height(apex)
    keep = sg.truncate(pos, radii, z_cut)
    p, r = pos[keep], radii[keep]
    rng = np.random.default_rng(10)
    cs = {"volume": [], "plan_view": []}
    se = {"volume": [], "plan_view": []}
    for k in range(20):
        s = rng.random(len(r)) < 0.5
        results = [sg.volume_fractions(p, r, s, big_r), sg.plan_view_fractions(p, r, s, big_r)]
        if k < 3:
            results += [sg.volume_fractions(p, r, s, big_r, layer=4 * SIZES.mean()),
                        sg.cut_face_fractions(p, r, s, big_r, z_cut)]
        for res in results:
            assert abs(res.Cs) < 3.5 * res.Cs_stderr, res
            assert 0.005 < res.Cs_stderr < 0.1
            if res.method in cs:
                cs[res.method].append(res.Cs)
                se[res.method].append(res.Cs_stderr)
    # the reported standard error is the actual scatter over type draws
    for method in cs:
        ratio = np.std(cs[method], ddof=1) / np.mean(se[method])
        assert 0.6 < ratio < 1.5, (method, ratio)
        assert abs(np.mean(cs[method])) < 3 * np.mean(se[method]) / math.sqrt(20)


# ------------------------------------------------------------- everything


def test_analyse_heap_is_json_ready():
    pos, radii, sand = cone_heap(11, gradient)
    out = sg.analyse_heap(pos, radii, sand)
    text = json.dumps(out, allow_nan=False)
    back = json.loads(text)
    assert back["z_cut"] == pytest.approx(0.5 * back["apex_z"])
    assert back["n_truncated"] < back["n_heap"] == len(pos)
    for key in ("plan_view", "volume", "volume_layer", "cut_face"):
        block = back[key]
        assert block["method"] == key
        assert block["sand_fraction_inner"] > block["sand_fraction_outer"]
        assert block["Cs"] == pytest.approx(sg.segregation_coefficient(
            block["sand_fraction_inner"], block["sand_fraction_outer"]))
        assert block["n_inner"] > 0 and block["n_outer"] > 0


def test_bad_input_is_rejected():
    pos, radii, sand = cone_heap(12)
    with pytest.raises(ValueError, match="types == sand_type"):
        sg.plan_view_fractions(pos, radii, sand.astype(int) + 1, 0.03)
    with pytest.raises(ValueError, match="shape"):
        sg.volume_fractions(pos, radii[:-1], sand, 0.03)
    with pytest.raises(ValueError, match="base_radius"):
        sg.volume_fractions(pos, radii, sand, -1.0)
    with pytest.raises(ValueError, match="positive"):
        sg.plan_raster(pos, -radii)
    empty = sg.volume_fractions(pos, radii, sand, 1e-4)  # no particle centre inside R/2
    assert math.isnan(empty.sand_fraction_inner) and empty.n_inner == 0
    assert empty.to_dict()["sand_fraction_inner"] is None
