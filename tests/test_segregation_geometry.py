"""Geometry or composition (post/segregation_geometry.py) on synthetic heaps of known structure.

The heaps are the lattice cones of ``tests/test_segregation.py`` (36 mm base radius of the cone of
centres, 30 degrees, ~4.8k spheres of the DEM's radii), labelled here by a planted rule: well
mixed, sand-rich toward the axis, or a sand-rich skin of given depth below the cone's surface.
"""

from __future__ import annotations

import glob
import json
import math
from pathlib import Path

import numpy as np
import pytest

from post import repose
from post import segregation as sg
from post import segregation_geometry as sgg
from post import segregation_study as study
from tests.test_segregation import ANGLE, R0, SIZES, cone_heap, gradient

MEAN_D = 2.0 * SIZES.mean()  # m, the mean diameter the module measures shells in (equal numbers of each size)
ROOT = Path(__file__).resolve().parents[1]


def planted_depth(pos, base_radius=R0, angle_deg=ANGLE):
    """Vertical depth (m) of each centre below the planted cone of centres, independent of the module."""
    return (base_radius - np.hypot(pos[:, 0], pos[:, 1])) * math.tan(math.radians(angle_deg)) - pos[:, 2]


def skin_heap(seed, skin=3.0e-3, p_skin=0.9, p_deep=0.2):
    """A cone whose composition depends on depth only: sand with p_skin above ``skin`` (m), p_deep below."""
    pos, radii, _ = cone_heap(seed)
    rng = np.random.default_rng(seed + 100)
    sand = rng.random(len(pos)) < np.where(planted_depth(pos) < skin, p_skin, p_deep)
    return pos, radii, sand


def truncated_weights(pos, radii, fraction=0.5):
    apex, big_r = sg.heap_geometry(pos, radii)
    z_cut = sg.cut_height(apex, 0.0, fraction)
    keep = sg.truncate(pos, radii, z_cut)
    return keep, sgg.region_weights(pos[keep], radii[keep], big_r, z_cut, layer=2 * MEAN_D), big_r, z_cut


# ---------------------------------------------------------------- weights


def test_region_weights_reproduce_every_estimator():
    pos, radii, sand = cone_heap(21, gradient)
    keep, weights, big_r, z_cut = truncated_weights(pos, radii)
    p, r, s = pos[keep], radii[keep], sand[keep]
    direct = {"plan_view": sg.plan_view_fractions(p, r, s, big_r),
              "volume": sg.volume_fractions(p, r, s, big_r),
              "volume_layer": sg.volume_fractions(p, r, s, big_r, layer=2 * MEAN_D),
              "cut_face": sg.cut_face_fractions(p, r, s, big_r, z_cut)}
    assert set(weights) == set(sgg.ESTIMATORS) == set(direct)
    for name, (wi, wo) in weights.items():
        f_in, f_out, cs = sgg.fractions_from_weights(wi, wo, s)
        assert f_in == pytest.approx(direct[name].sand_fraction_inner, abs=1e-12), name
        assert f_out == pytest.approx(direct[name].sand_fraction_outer, abs=1e-12), name
        assert cs == pytest.approx(direct[name].Cs, abs=1e-12), name
    # many labellings at once: one row each
    f_in, _, cs = sgg.fractions_from_weights(*weights["volume"], np.stack([s, ~s, s]))
    assert f_in.shape == cs.shape == (3,) and cs[0] == pytest.approx(cs[2], abs=1e-15)
    assert f_in[1] == pytest.approx(1.0 - f_in[0]) and cs[1] < 0 < cs[0]  # rubber's Cs has the other sign


# ---------------------------------------------------- relabelling counterfactual


def test_shuffled_labels_give_cs_consistent_with_zero_by_every_estimator():
    """The required test: labels shuffled, the same heap's Cs covers 0; the planted heap's does not."""
    pos, radii, sand = cone_heap(22, gradient)  # sand 0.8 on the axis, 0.2 at the foot
    keep, weights, _, _ = truncated_weights(pos, radii)
    k = 300
    out = sgg.relabel_counterfactual(weights, sand[keep], n_shuffles=k, seed=5)
    for name in sgg.ESTIMATORS:
        block = out[name]
        assert block["lo"] < 0.0 < block["hi"], (name, block)
        # the mean over shuffles is 0 within its own standard error (plus a ratio-estimator bias << 0.01)
        assert abs(block["mean"]) < 3 * block["sd"] / math.sqrt(k) + 0.005, (name, block)
        # and the unshuffled planted heap is far outside: the test can fail
        assert block["Cs_real"] > 0.1 and block["Cs_real"] > block["hi"] + 2 * block["sd"], (name, block)
    # seeded: the same numbers again
    assert sgg.relabel_counterfactual(weights, sand[keep], n_shuffles=k, seed=5) == out


def test_shuffle_within_depth_shells_keeps_a_depth_only_cs():
    """A heap whose composition depends on depth only: its Cs is all depth profile through the shape."""
    pos, radii, sand = skin_heap(23)
    keep, weights, _, _ = truncated_weights(pos, radii)
    depth = sgg.depth_below_surface(pos, radii)[keep]
    strata = np.minimum(np.floor(depth / MEAN_D).astype(int), 5)
    shuffled = sgg.relabel_counterfactual(weights, sand[keep], n_shuffles=200, seed=1)
    in_depth = sgg.relabel_counterfactual(weights, sand[keep], n_shuffles=200, seed=2, strata=strata)
    for name in sgg.ESTIMATORS:
        real = shuffled[name]["Cs_real"]
        # a sand-rich skin: the ring (flank, skin) holds more sand than the circle (cut face, deep)
        assert real < shuffled[name]["lo"], (name, real, shuffled[name])
        # permuting within shells keeps it: the real Cs is a typical depth-shuffled one
        assert in_depth[name]["lo"] - 0.02 < real < in_depth[name]["hi"] + 0.02, (name, real, in_depth[name])
    # the permutation within strata keeps each stratum's count of sand
    labels = sgg._shuffled(sand[keep], np.random.default_rng(0), 4, strata)
    for g in np.unique(strata):
        assert np.all(labels[:, strata == g].sum(axis=1) == sand[keep][strata == g].sum())


# ---------------------------------------------------------------- depth shells


def test_depth_below_surface_follows_the_planted_surface():
    pos, radii, _ = cone_heap(24)
    depth = sgg.depth_below_surface(pos, radii)
    truth = planted_depth(pos)
    # at least the particle's own cap (a cell centre is off the particle centre by < one cell)
    assert depth.shape == (len(pos),) and np.all(depth > 0.9 * radii)
    inside = np.hypot(pos[:, 0], pos[:, 1]) < 0.7 * R0
    # the free surface is the sphere tops (a radius above their centres) of a top layer that lies up
    # to one lattice layer (1.4 mm) below the planted cone: within a layer of the planted depth
    excess = depth[inside] - truth[inside]
    assert abs(np.median(excess)) < 1.0e-3 and np.percentile(np.abs(excess - np.median(excess)), 90) < 1.5e-3
    slope = np.polyfit(truth[inside], depth[inside], 1)[0]
    assert 0.9 < slope < 1.1


def test_shells_by_depth_recover_a_planted_sand_rich_skin():
    pos, radii, sand = skin_heap(25, skin=3.0e-3, p_skin=0.9, p_deep=0.2)
    depth = sgg.depth_below_surface(pos, radii)
    # on a lattice the vertical depths come in steps of the cubic cell (2.83 mm per two layers):
    # shells one cell thick hold two layers each, thinner ones alias (some would be empty)
    cell = 2.0e-3 * math.sqrt(2.0)
    shells = sgg.shell_fractions(depth, radii, sand, cell, 5)
    w, se, n = shells["sand_fraction"], shells["stderr"], shells["n"]
    assert shells["depth_lo"][1] == pytest.approx(cell) and w.shape == (5,)
    assert abs(w[0] - 0.9) < 3 * se[0] + 0.03  # 0-2.8 mm: all skin
    for k in (2, 3, 4):  # >= 5.7 mm: all below the 3 mm skin
        assert n[k] > 50 and abs(w[k] - 0.2) < 3 * se[k] + 0.02, (k, w[k], se[k])
    assert w[0] > w[1] > w[2] - 3 * se[2]  # falling through the transition
    # a well-mixed heap is flat
    mixed = sgg.shell_fractions(depth, radii, np.random.default_rng(3).random(len(pos)) < 0.5, cell, 5)
    assert np.all(np.abs(mixed["sand_fraction"] - 0.5) < 4 * mixed["stderr"])
    assert int(mixed["n"].sum()) <= len(pos)
    with pytest.raises(ValueError):
        sgg.shell_fractions(depth, radii, sand, 0.0, 6)


# ---------------------------------------------------------------- shape


def test_heap_shape_of_a_cone_and_of_a_cone_with_a_toe():
    pos, radii, _ = cone_heap(26)
    cone = sgg.heap_shape(pos, radii)
    assert cone.has_core and cone.core_problem is None
    assert cone.height == pytest.approx(R0 * math.tan(math.radians(ANGLE)), abs=2.5e-3)
    assert abs(cone.slope_lower_deg - ANGLE) < 4 and abs(cone.cone_slope_deg - ANGLE) < 4
    assert abs(cone.face_ratio - 1.0) < 0.15  # a cone's mid-height section is R/2
    assert abs(cone.toe) < 2.5e-3 and cone.centroid_offset < 0.3e-3
    assert json.loads(json.dumps(cone.to_dict(), allow_nan=False))["has_core"] is True
    # a one-layer apron around the foot (a square grid of 1 mm spheres 1.9 mm apart, so the
    # silhouette stays connected) out to 8 mm beyond the cone of centres: R grows, the cut face does not
    g = np.arange(-R0 - 8e-3, R0 + 8e-3, 1.9e-3)
    gx, gy = (a.ravel() for a in np.meshgrid(g, g))
    ring = (np.hypot(gx, gy) > np.max(np.hypot(pos[:, 0], pos[:, 1]))) & (np.hypot(gx, gy) < R0 + 8e-3)
    apron = np.column_stack([gx[ring], gy[ring], np.full(ring.sum(), 1.0e-3)])
    toe = sgg.heap_shape(np.vstack([pos, apron]), np.concatenate([radii, np.full(len(apron), 1e-3)]))
    assert toe.base_radius > cone.base_radius + 2e-3
    assert toe.cut_face_radius == pytest.approx(cone.cut_face_radius, abs=0.5e-3)
    assert toe.face_ratio < cone.face_ratio - 0.05 and toe.toe > cone.toe + 2e-3
    # a heap off the funnel axis: the centroid offset says by how much
    shifted = sgg.heap_shape(pos + [3e-3, 0.0, 0.0], radii)
    assert shifted.centroid_offset == pytest.approx(3e-3, abs=0.3e-3)


def test_sensitivity_rows():
    pos, radii, sand = cone_heap(27, gradient)
    shape = sgg.heap_shape(pos, radii)
    rows = sgg.cs_sensitivity(pos, radii, sand, shape)
    assert [r["vary"] for r in rows] == ["R"] * 3 + ["cut_fraction"] * 3 + ["center"] * 2
    out = sg.analyse_heap(pos, radii, sand)
    for name in sgg.ESTIMATORS:
        for row in (rows[1], rows[4], rows[6]):  # the unchanged choices reproduce analyse_heap
            assert row[name] == pytest.approx(out[name]["Cs"], abs=1e-12)
        # a planted gradient survives every choice (but the cut face of a lattice heap depends on
        # where the plane falls between layers: at 0.45 it cuts few particles in the circle)
        assert all(r[name] > 0.05 for r in rows if name != "cut_face" or r["vary"] != "cut_fraction"), name
    assert rows[0]["value"] == pytest.approx(shape.base_radius - shape.mean_diameter)
    assert rows[7]["value"] == shape.centroid_offset


# ---------------------------------------------------------- no core: refusal


@pytest.mark.parametrize("build", [
    lambda: cone_heap(28, angle_deg=5.0),  # a pancake two layers thick
    lambda: cone_heap(29, base_radius=6e-3),  # too few particles (~40) for a cone
], ids=["flat", "few"])
def test_a_heap_without_a_core_is_refused(build):
    pos, radii, sand = build()
    shape = sgg.heap_shape(pos, radii)
    assert not shape.has_core and "mean diameters high" in shape.core_problem
    with pytest.raises(sgg.NoCoreError, match="no core"):
        sgg.check_core(shape)
    with pytest.raises(sgg.NoCoreError):
        sgg.analyse_geometry(pos, radii, sand)
    # the study's record is flagged and carries no Cs of any kind
    geo = study.geometry(pos, radii, sand, 0.5, n_shuffles=10)
    assert geo["has_core"] is False and "no core" in geo["core_problem"]
    cols = study.geometry_columns(geo, "plan_view")
    assert cols["has_core"] is False
    assert all(math.isnan(v) for k, v in cols.items() if k.startswith("Cs_") or k.startswith("sand_shell"))


def test_face_ratio_limits_refuse_a_flank_only_or_a_mesa_circle():
    height, diameter = 0.02, 1.77e-3  # m: a heap 11 diameters high
    assert sgg._core_problem(height, diameter, 0.3, 200).startswith("cut face radius only")
    assert "flat top" in sgg._core_problem(height, diameter, 1.8, 200)
    assert "particles cut" in sgg._core_problem(height, diameter, 1.0, 5)
    assert sgg._core_problem(height, diameter, 1.0, 200) is None


# ------------------------------------------------------------- study columns


def test_study_columns_of_a_heap_and_of_an_old_record():
    pos, radii, sand = cone_heap(30, gradient)
    geo = study.geometry(pos, radii, sand, 0.5, n_shuffles=20)
    text = json.dumps(geo, allow_nan=False)  # JSON-ready
    assert json.loads(text)["has_core"] is True
    cols = study.geometry_columns(geo, "volume")
    assert cols["face_ratio"] == pytest.approx(geo["shape"]["face_ratio"])
    assert cols["Cs_shuffle_lo"] < 0 < cols["Cs_shuffle_hi"] and cols["Cs_R_plus_d"] > 0
    assert cols["apex_height_mm"] == pytest.approx(1e3 * geo["shape"]["height"])
    # analyses written before the geometry record: the columns exist and are NaN
    old = study.geometry_columns(None, "volume")
    assert set(old) == set(cols) and all(math.isnan(v) for v in old.values())


# ------------------------------------------------------------- a real heap


REAL = sorted(glob.glob(str(ROOT / "results/equivalence/runs/reference/mixture/n6000/*/seed0/final.vtk")))


@pytest.mark.skipif(not REAL, reason="no default-scale mixture dump on disk")
def test_shuffled_labels_of_a_real_mixture_heap_give_cs_consistent_with_zero():
    positions, radii, types = repose.read_dump(REAL[0])
    in_heap = repose.split_heap(positions, radii)
    p, r, is_sand = positions[in_heap], radii[in_heap], types[in_heap] == 1  # sand is type 1 (composition order)
    geo = sgg.analyse_geometry(p, r, is_sand, n_shuffles=200, sensitivity=False)
    assert geo["shape"]["has_core"]
    for name in sgg.ESTIMATORS:
        block = geo["shuffle_all"][name]
        assert block["lo"] < 0.0 < block["hi"] and abs(block["mean"]) < 0.01, (name, block)


def test_a_profile_read_through_its_own_heap_is_the_within_depth_shuffles_mean():
    # profile_cs is the expectation of the within-depth shuffle (the counterfactual swaps build on it)
    p, r, s = skin_heap(11)
    _, _, kept, weights, strata = sgg.truncated_strata(p, r)
    profile = sgg.depth_profile(strata, s[kept], int(strata.max()) + 1)
    analytic = sgg.profile_cs(weights, strata, profile)
    shuffled = sgg.relabel_counterfactual(weights, s[kept], n_shuffles=400, seed=3, strata=strata)
    for name, cs in analytic.items():
        # Monte-Carlo error of the mean of 400 shuffles, plus the ratio's small bias
        assert abs(cs - shuffled[name]["mean"]) <= 4 * shuffled[name]["sd"] / math.sqrt(400) + 0.005, name
    # a stratum the other profile lacks gives no number
    assert all(math.isnan(v) for v in sgg.profile_cs(weights, strata, np.full(len(profile), np.nan)).values())
