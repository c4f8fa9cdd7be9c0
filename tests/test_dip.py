"""Tests of post.dip (digital image processing of heap photographs).

All images are real arrays written/read through OpenCV; synthetic photographs
come with a per-pixel truth (tests/synthetic_photo.py).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from functools import lru_cache

import cv2
import numpy as np
import pytest

from post import dip
from post.dip import DipError
from tests.synthetic_photo import SAND, synthetic_heap_photo

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOL = 0.02  # 2 percentage points, as a fraction


@lru_cache(maxsize=None)
def photo(**kw):
    return synthetic_heap_photo(**kw)


def _photo(kw: dict):
    return photo(**kw)


def write_png(path, rgb):
    assert cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    return str(path)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "post.dip", *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)


# ------------------------------------------------------------ Eq. 4 and Eq. 5


def test_grey_level_ntsc_known_pixels():
    px = np.array([[0, 0, 0], [255, 0, 0], [0, 255, 0], [0, 0, 255],
                   [255, 255, 255], [100, 150, 200]], np.uint8)
    expect = (0.2989 * px[:, 0] + 0.5870 * px[:, 1] + 0.1140 * px[:, 2]) / 255.0
    got = dip.grey_level_ntsc(px)
    assert got.dtype == np.float32 and got.shape == (6,)
    np.testing.assert_allclose(got, expect, atol=1e-6)
    np.testing.assert_allclose(got[:5], [0, 0.2989, 0.5870, 0.1140, 0.9999], atol=1e-6)


def test_grey_level_ntsc_channel_order_and_image_shape():
    # an image of pure red must give 0.2989 (R weight), not 0.1140 (B weight)
    img = np.zeros((7, 5, 3), np.uint8)
    img[..., 0] = 255
    g = dip.grey_level_ntsc(img)
    assert g.shape == (7, 5)
    np.testing.assert_allclose(g, 0.2989, atol=1e-6)
    # a larger image spanning several row blocks of the chunked conversion
    rng = np.random.default_rng(1)
    big = rng.integers(0, 256, (700, 4099, 3), dtype=np.uint8)  # 3 blocks of 255 rows
    exp = (big.astype(np.float64) @ np.array([0.2989, 0.5870, 0.1140])) / 255.0
    np.testing.assert_allclose(dip.grey_level_ntsc(big), exp, atol=1e-6)


def test_read_image_returns_rgb(tmp_path):
    img = np.zeros((4, 6, 3), np.uint8)
    img[..., 0] = 200  # red
    p = write_png(tmp_path / "red.png", img)
    back = dip.read_image(p)
    assert back.shape == (4, 6, 3) and back.dtype == np.uint8
    assert (back[..., 0] == 200).all() and (back[..., 2] == 0).all()


@pytest.mark.parametrize("wi, wo, cs", [(0.6986, 0.3209, 0.3704757), (0.5, 0.5, 0.0),
                                        (1.0, 0.0, 1.0), (0.2, 0.6, -0.5)])
def test_segregation_coefficient(wi, wo, cs):
    assert dip.segregation_coefficient(wi, wo) == pytest.approx(cs, abs=1e-6)
    # percent or fraction give the same Cs
    assert dip.segregation_coefficient(100 * wi, 100 * wo) == pytest.approx(cs, abs=1e-6)


def test_segregation_coefficient_undefined():
    assert math.isnan(dip.segregation_coefficient(0.0, 0.0))


# ------------------------------------------------------ building blocks


def test_region_map_matches_squared_distance():
    shape, c, r = (101, 130), (60.3, 49.7), 40.2
    z = dip.region_map(shape, c, r)
    y, x = np.mgrid[0:shape[0], 0:shape[1]]
    d2 = (x - c[0]) ** 2 + (y - c[1]) ** 2
    expect = np.where(d2 < (r / 2) ** 2, 1, np.where(d2 < r * r, 2, 0))
    np.testing.assert_array_equal(z, expect)


def test_ring_fractions_known_pattern():
    h = w = 201
    heap = np.ones((h, w), bool)
    z = dip.region_map((h, w), (100, 100), 80)
    out = dip.ring_fractions(z == 1, heap, (100, 100), 80)  # sand exactly in the circle
    assert out["sand_fraction_inner"] == 1.0 and out["sand_fraction_outer"] == 0.0
    assert out["Cs"] == 1.0
    assert out["inner_pixels"] == np.count_nonzero(z == 1)
    assert out["outer_pixels"] == np.count_nonzero(z == 2)
    half = np.zeros((h, w), bool)
    half[:, :100] = True  # left half sand: about 0.5 in both regions
    out = dip.ring_fractions(half, heap, (100, 100), 80)
    assert out["sand_fraction_inner"] == pytest.approx(0.5, abs=0.01)
    assert out["sand_fraction_outer"] == pytest.approx(0.5, abs=0.01)
    # background pixels are excluded from the denominator
    heap2 = heap & ~((z == 2) & ~half)  # the rubber half of the ring is background
    out = dip.ring_fractions(half, heap2, (100, 100), 80)
    assert out["sand_fraction_outer"] == 1.0
    with pytest.raises(DipError, match="does not fit"):
        dip.ring_fractions(half, heap, (100, 100), 150)


def test_background_mask_rules():
    img = np.array([[[25, 95, 255], [25, 95, 240], [40, 40, 45], [255, 255, 255],
                     [200, 190, 160], [5, 10, 30]]], np.uint8)
    paper = dip.background_mask(img, "paper")
    hue = dip.background_mask(img, "hue")
    assert paper.dtype == bool and paper.shape == (1, 6)
    # paper's rule: only B > 245 (white highlights count as background!)
    assert paper.tolist() == [[True, False, False, True, False, False]]
    # hue rule: saturated blue at any brightness above val_min (0.2); not grey,
    # white, beige, nor very dark (V = 30/255) pixels whose hue is noise
    assert hue.tolist() == [[True, True, False, False, False, False]]
    # the default is the hue rule; "blue" is the paper's rule under its old name
    assert dip.background_mask(img).tolist() == hue.tolist()
    assert dip.background_mask(img, "blue").tolist() == paper.tolist()
    with pytest.raises(DipError):
        dip.background_mask(img, "green")


def test_otsu_threshold_bimodal_and_masked():
    rng = np.random.default_rng(0)
    g = np.concatenate([rng.normal(0.15, 0.03, 4000), rng.normal(0.70, 0.05, 6000)])
    g = np.clip(g, 0, 1).astype(np.float32).reshape(100, 100)
    t = dip.otsu_threshold(g)
    assert 0.3 < t < 0.55
    sand = dip.classify(g, np.ones_like(g, bool), t)
    assert abs(sand.mean() - 0.6) < 0.005
    # the mask matters: a big bright "background" block would drag the threshold up
    # the mask matters: a large block of other pixels (e.g. blue background,
    # Iw ~ 0.38) shifts the unmasked threshold but not the masked one
    g2 = np.concatenate([g.ravel(), np.full(20000, 0.38, np.float32)]).reshape(300, 100)
    mask = np.zeros(g2.shape, bool)
    mask.ravel()[:10000] = True
    assert dip.otsu_threshold(g2, mask) == pytest.approx(t)
    assert abs(dip.otsu_threshold(g2) - t) > 0.05
    with pytest.raises(DipError, match="same grey level"):
        dip.otsu_threshold(np.full((10, 10), 0.5, np.float32))


def test_detect_heap_ignores_scattered_particles():
    h, w = 600, 800
    m = np.zeros((h, w), np.uint8)
    cv2.circle(m, (390, 310), 220, 1, -1)
    for x, y in [(30, 30), (760, 40), (770, 560), (40, 570), (700, 300)]:
        cv2.circle(m, (x, y), 15, 1, -1)
    m[300:320, 380:400] = 0  # a hole inside the heap (e.g. excluded highlights)
    cx, cy, r = dip.detect_heap(m.astype(bool))
    assert abs(cx - 390) < 0.5 and abs(cy - 310) < 0.5
    assert r == pytest.approx(220, rel=0.005)
    # downsampled path on a larger mask gives the same answer, scaled
    big = cv2.resize(m, (w * 3, h * 3), interpolation=cv2.INTER_NEAREST).astype(bool)
    bx, by, br = dip.detect_heap(big)
    assert abs(bx - (390 * 3 + 1)) < 2 and abs(by - (310 * 3 + 1)) < 2
    assert br == pytest.approx(220 * 3, rel=0.005)


# ----------------------------------------------------- synthetic photographs

CASES = {
    "even-s0": dict(seed=0),
    "even-s1": dict(seed=1, sand_inner=0.8, sand_outer=0.2),
    "even-s2-noisy": dict(seed=2, noise_sigma=6.0),
    "even-s3-jpeg85": dict(seed=3, jpeg_quality=85),
    "even-s6-mixed": dict(seed=6, sand_inner=0.5, sand_outer=0.5, width=560, height=520),
    "uneven-s4": dict(seed=4, lighting="uneven"),
    "uneven-s5-jpeg85": dict(seed=5, lighting="uneven", jpeg_quality=85, noise_sigma=4.0),
}


@pytest.mark.parametrize("threshold", [0.35, "otsu"])
@pytest.mark.parametrize("case", list(CASES))
def test_synthetic_fractions_within_2_points(case, threshold):
    # the default background rule (hue) on every case, evenly lit or not
    p = _photo(CASES[case])
    res = dip.analyse_image(p.rgb, threshold=threshold)
    ti, to = p.truth_fractions()
    assert abs(res.sand_fraction_inner - ti) < TOL, (res.sand_fraction_inner, ti)
    assert abs(res.sand_fraction_outer - to) < TOL, (res.sand_fraction_outer, to)
    assert abs(res.Cs - dip.segregation_coefficient(ti, to)) < 0.04
    assert math.hypot(res.center[0] - p.center[0], res.center[1] - p.center[1]) < 3.0
    assert res.radius == pytest.approx(p.radius, rel=0.02)
    if threshold == "otsu":
        assert res.threshold_method == "otsu" and 0.25 < res.threshold < 0.5
    else:
        assert res.threshold == 0.35 and res.threshold_method == "fixed"
    assert res.geometry == "detected" and res.background_method == "hue"


def test_truth_is_pixel_level_not_the_requested_probability():
    p = _photo(CASES["even-s0"])
    ti, to = p.truth_fractions()
    assert 0 < to < ti < 1
    labels = p.labels
    assert set(np.unique(labels)) == {0, 1, 2}
    assert (labels == SAND).any()


def test_wrong_threshold_is_detected():
    # the tolerance is meaningful: threshold 0.9 (everything rubber) and 0.05
    # (everything sand) are far beyond 2 points of the truth
    p = _photo(CASES["even-s0"])
    ti, to = p.truth_fractions()
    for t in (0.9, 0.05):
        res = dip.analyse_image(p.rgb, threshold=t)
        err = max(abs(res.sand_fraction_inner - ti), abs(res.sand_fraction_outer - to))
        assert err > 0.25


def test_given_geometry_is_used():
    p = _photo(CASES["even-s0"])
    ti, to = p.truth_fractions()
    res = dip.analyse_image(p.rgb, center=p.center, radius=p.radius)
    assert res.geometry == "given" and res.center == p.center and res.radius == p.radius
    assert abs(res.sand_fraction_inner - ti) < TOL and abs(res.sand_fraction_outer - to) < TOL
    # a wrong radius (half the heap) changes the answer a lot: geometry matters
    bad = dip.analyse_image(p.rgb, center=p.center, radius=p.radius / 2)
    assert abs(bad.sand_fraction_outer - to) > 0.1
    mixed = dip.analyse_image(p.rgb, center=p.center)
    assert mixed.geometry == "mixed" and mixed.radius == pytest.approx(p.radius, rel=0.02)


def test_uneven_lighting_paper_rule_fails_hue_rule_works():
    p = _photo(CASES["uneven-s4"])
    truth_bg = p.labels == 0
    blue = dip.background_mask(p.rgb, "paper")
    hue = dip.background_mask(p.rgb, "hue")
    # the shaded part of the sheet has blue < 245: the paper's rule misses most of it
    assert np.count_nonzero(blue & truth_bg) / np.count_nonzero(truth_bg) < 0.5
    assert np.count_nonzero(hue & truth_bg) / np.count_nonzero(truth_bg) > 0.99
    assert np.count_nonzero(hue & ~truth_bg) / np.count_nonzero(~truth_bg) < 0.01
    # so the paper's rule merges background and heap: the detected "heap" does not fit
    with pytest.raises(DipError, match="does not fit.*'hue' background rule"):
        dip.analyse_image(p.rgb, background="paper")
    # even with the true geometry it counts shaded background as heap
    res = dip.analyse_image(p.rgb, center=p.center, radius=p.radius, background="paper")
    assert res.background_method == "paper"
    assert res.outer_pixels > 1.01 * np.count_nonzero(
        (dip.region_map(p.labels.shape, p.center, p.radius) == 2) & ~truth_bg)


def test_overlay_image():
    p = _photo(CASES["even-s0"])
    res = dip.analyse_image(p.rgb)
    ov = dip.overlay(p.rgb, res, thickness=1)
    assert ov.shape == p.rgb.shape and ov.dtype == np.uint8
    assert (ov[res.sand_map] == (255, 215, 0)).all(axis=1).mean() > 0.95  # circles cover a few
    assert (ov[res.heap_map & ~res.sand_map] == (20, 20, 20)).all(axis=1).mean() > 0.95
    assert (ov == (255, 0, 255)).all(axis=2).sum() > 1000  # circles drawn


def test_bad_arrays():
    with pytest.raises(DipError, match="RGB uint8"):
        dip.analyse_image(np.zeros((10, 10), np.uint8))
    with pytest.raises(DipError, match="RGB uint8"):
        dip.analyse_image(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(DipError, match="threshold"):
        dip.analyse_image(_photo(CASES["even-s0"]).rgb, threshold=1.5)
    blue = np.zeros((50, 50, 3), np.uint8)
    blue[..., 2] = 255
    with pytest.raises(DipError, match="no heap"):
        dip.analyse_image(blue)


# ------------------------------------------------------------------------ CLI


@pytest.fixture(scope="module")
def heap_png(tmp_path_factory):
    p = _photo(CASES["even-s0"])
    return write_png(tmp_path_factory.mktemp("dip") / "heap.png", p.rgb), p


def test_cli_json_matches_library(heap_png, tmp_path):
    path, p = heap_png
    ov = tmp_path / "ov.png"
    r = run_cli(path, "--json", "--threshold", "otsu", "--overlay", ov)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for k in ("sand_fraction_inner", "sand_fraction_outer", "Cs", "threshold", "center",
              "radius", "image", "inner_pixels", "outer_pixels", "background_method"):
        assert k in d
    lib = dip.analyse_image(dip.read_image(path), threshold="otsu")
    assert d["sand_fraction_inner"] == pytest.approx(lib.sand_fraction_inner, abs=1e-12)
    assert d["sand_fraction_outer"] == pytest.approx(lib.sand_fraction_outer, abs=1e-12)
    assert d["Cs"] == pytest.approx(lib.Cs, abs=1e-12)
    assert d["threshold"] == pytest.approx(lib.threshold)
    assert d["center"] == pytest.approx(list(lib.center)) and d["radius"] == pytest.approx(lib.radius)
    assert 0 <= d["sand_fraction_outer"] < d["sand_fraction_inner"] <= 1  # fractions, not %
    img = cv2.imread(str(ov))
    assert img is not None and img.shape == p.rgb.shape


def test_cli_human_summary_and_given_geometry(heap_png):
    path, p = heap_png
    r = run_cli(path, "--center", *p.center, "--radius", p.radius, "--background", "paper",
                "--threshold", "0.35")
    assert r.returncode == 0, r.stderr
    assert "Cs =" in r.stdout and "%" in r.stdout and "given" in r.stdout
    assert "background rule 'paper'" in r.stdout


def _assert_clean_error(r, name, *words):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    err = r.stderr.strip()
    assert "Traceback" not in r.stderr
    assert len(err.splitlines()) == 1, err
    assert err.startswith("post.dip: error:") and name in err, err
    for w in words:
        assert w in err, err


def test_cli_bad_inputs(tmp_path, heap_png):
    path, p = heap_png
    _assert_clean_error(run_cli(tmp_path / "missing.png"), "missing.png", "not found")

    txt = tmp_path / "notes.png"
    txt.write_text("this is not an image\n")
    _assert_clean_error(run_cli(txt), "notes.png", "not a readable image")

    grey = np.full((120, 160, 3), 128, np.uint8)
    cv2.circle(grey, (80, 60), 40, (30, 30, 30), -1)
    grey_png = write_png(tmp_path / "grey.png", grey)
    _assert_clean_error(run_cli(grey_png), "grey.png", "no blue background", "hue")
    _assert_clean_error(run_cli(grey_png, "--background", "paper"), "grey.png",
                        "no blue background", "blue > 245")

    dark = np.zeros((120, 160, 3), np.uint8)
    dark[::7, ::5] = 12
    _assert_clean_error(run_cli(write_png(tmp_path / "dark.png", dark)), "dark.png",
                        "all dark")

    h, w = p.rgb.shape[:2]
    _assert_clean_error(run_cli(path, "--center", w + 50, 10), "heap.png",
                        "outside the image")
    _assert_clean_error(run_cli(path, "--radius", 2 * w), "heap.png", "does not fit")
    _assert_clean_error(run_cli(path, "--center", 5, 5, "--radius", 100), "heap.png",
                        "does not fit")
