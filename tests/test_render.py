"""Off-screen renderings of synthetic heaps, analysed by the real DIP (no mocks).

A truncated heap of known segregation (tests/test_segregation.py, ~4.1k
spheres) is rendered from above in the photograph palette at 600 x 600 px
and analysed by :func:`post.dip.analyse_image` with its defaults; the result
must agree with :func:`post.segregation.plan_view_fractions` of the same
particles.  One plotter serves every test (the first frame compiles the
shaders, a few seconds; later frames take well under a second).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from post import dip, render
from post import segregation as sg
from post.funnel import funnel_mesh
from tests.test_segregation import SIZES, cone_heap, gradient

SIZE = (600, 600)


@pytest.fixture(scope="module")
def plotter():
    pl = render.make_plotter(SIZE)
    yield pl
    pl.close()


@pytest.fixture(scope="module")
def heap():
    pos, radii, sand = cone_heap(21, gradient)
    apex, big_r = sg.heap_geometry(pos, radii)
    keep = sg.truncate(pos, radii, sg.cut_height(apex))
    return {"full": (pos, radii, sand), "cut": (pos[keep], radii[keep], sand[keep]), "R": big_r}


@pytest.fixture(scope="module")
def plan_photo(plotter, heap):
    return render.render_heap(*heap["cut"], view="plan", palette="photo", window_size=SIZE,
                              plotter=plotter)


def colour_classes(rgb):
    """Paper palette: (white background, blue sand, green rubber) pixel masks."""
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    white = (r > 250) & (g > 250) & (b > 250)
    blue = (b > r + 40) & (b > g + 40)
    green = (g > r + 40) & (g > b + 40)
    return white, blue, green


def test_dip_of_a_plan_rendering_matches_the_particle_truth(plan_photo, heap):
    rgb, geo = plan_photo
    assert rgb.shape == (SIZE[1], SIZE[0], 3) and rgb.dtype == np.uint8
    p, r, s = heap["cut"]
    big_r = heap["R"]
    truth = sg.plan_view_fractions(p, r, s, big_r)
    res = dip.analyse_image(rgb)  # the paper's rules: blue > 245, threshold 0.35, detected circle
    # the heap's disc: centre and area-equivalent radius
    assert np.hypot(res.center[0] - geo.axis_px[0], res.center[1] - geo.axis_px[1]) < 1.5
    assert res.radius == pytest.approx(geo.length_to_pixels(big_r), rel=0.02)
    # sand fractions (both from 0.63 / 0.39, the planted gradient)
    assert truth.sand_fraction_inner > truth.sand_fraction_outer + 0.15
    assert res.sand_fraction_inner == pytest.approx(truth.sand_fraction_inner, abs=0.02)
    assert res.sand_fraction_outer == pytest.approx(truth.sand_fraction_outer, abs=0.02)
    assert res.Cs == pytest.approx(truth.Cs, abs=0.03)
    # with the true circle, the only difference left is the rasterisation
    given = dip.analyse_image(rgb, center=geo.axis_px, radius=geo.length_to_pixels(big_r))
    assert given.sand_fraction_inner == pytest.approx(truth.sand_fraction_inner, abs=0.01)
    assert given.sand_fraction_outer == pytest.approx(truth.sand_fraction_outer, abs=0.01)


def test_every_pixel_shows_the_particle_of_the_z_buffer(plan_photo, heap):
    rgb, geo = plan_photo
    p, r, s = heap["cut"]
    # a raster whose cells are the image's pixels (rows flipped: the raster's run along +y)
    half = 0.5 * SIZE[0] * geo.metres_per_pixel * (1 - 1e-9)
    ras = sg.plan_raster(p, r, geo.center, pixel=geo.metres_per_pixel, half_width=half)
    assert ras.index.shape == (SIZE[1], SIZE[0])
    covered = ras.covered[::-1]
    sand = (ras.index >= 0)[::-1] & s[ras.index[::-1]]
    grey = dip.grey_level_ntsc(rgb)
    heap_px = ~dip.background_mask(rgb)
    sand_px = dip.classify(grey, heap_px, dip.PAPER_THRESHOLD)
    assert np.mean(heap_px == covered) > 0.98
    both = heap_px & covered
    assert np.mean(sand_px[both] == sand[both]) > 0.97
    # the lighting keeps the classes apart: shading does not cross the threshold (the
    # few pixels that do are at particle edges, where polygon and disc differ)
    assert np.quantile(grey[both & sand], 0.01) > 0.4
    assert np.quantile(grey[both & ~sand], 0.99) < 0.3
    assert grey[heap_px & sand_px].min() > 0.4 and grey[heap_px & ~sand_px].max() < 0.3


def test_pixel_geometry_locates_isolated_spheres(plotter):
    pos = np.array([[0.0, 0.0, 1e-3], [8e-3, 5e-3, 4e-3], [-6e-3, -7e-3, 2e-3]])
    radii = np.array([1.0e-3, 0.8e-3, 1.2e-3])
    sand = np.array([True, False, True])
    for view in ("plan", "elevation"):
        rgb, geo = render.render_heap(pos, radii, sand, view=view, palette="paper",
                                      window_size=(500, 400), theta_resolution=48,
                                      phi_resolution=25, plotter=plotter)
        assert rgb.shape == (400, 500, 3)
        fg = np.any(rgb < 250, axis=2).astype(np.uint8)
        n, _, stats, centroids = cv2.connectedComponentsWithStats(fg, connectivity=8)
        assert n == 4, view  # background + three separate spheres
        want = geo.to_pixels(pos)
        for k in range(3):
            j = np.argmin(np.hypot(*(centroids[1:] - want[k]).T)) + 1
            assert np.hypot(*(centroids[j] - want[k])) < 0.5, (view, k)
            area_radius = np.sqrt(stats[j, cv2.CC_STAT_AREA] / np.pi)
            assert area_radius == pytest.approx(geo.length_to_pixels(radii[k]), rel=0.03)
    # elevation: the base row lies under every sphere's bottom
    assert geo.view == "elevation"
    bottoms = geo.to_pixels(pos - np.column_stack([0 * radii, 0 * radii, radii]))[:, 1]
    assert np.all(bottoms <= geo.axis_px[1] + 1e-9)


def test_paper_palette_views_show_both_materials(plotter, heap):
    pos, radii, sand = heap["full"]
    for view in ("plan", "elevation"):
        rgb, geo = render.render_heap(pos, radii, sand, view=view, palette="paper",
                                      window_size=SIZE, plotter=plotter)
        white, blue, green = colour_classes(rgb)
        assert white.mean() > 0.2
        assert blue.mean() > 0.05 and green.mean() > 0.05, view
        assert (white | blue | green).mean() > 0.9
    # side view (the last one): nothing below the base, the top at the highest particle
    rows = np.nonzero((~white).any(axis=1))[0]
    assert rows.max() <= geo.axis_px[1] + 1
    top_row = geo.to_pixels([[0.0, 0.0, (pos[:, 2] + radii).max()]])[0, 1]
    assert abs(rows.min() - top_row) < 2


def test_reused_plotter_renders_the_requested_view(plotter, heap, plan_photo):
    # after other views, the same request gives the same picture (camera and lights reset)
    render.render_heap(*heap["full"], view="elevation", palette="paper", window_size=(400, 300),
                       plotter=plotter)
    again, geo = render.render_heap(*heap["cut"], view="plan", palette="photo", window_size=SIZE,
                                    plotter=plotter)
    np.testing.assert_array_equal(again, plan_photo[0])
    assert geo == plan_photo[1]


def test_funnel_and_heap_figure(plotter, heap):
    funnel = funnel_mesh({"outlet_diameter": 0.015, "outlet_height": 0.060,
                          "cones": [{"top_diameter": 0.030, "height": 0.020},
                                    {"top_diameter": 0.070, "height": 0.040}],
                          "bands_per_cone": 2, "segments": 32})
    rgb, geo = render.render_funnel_and_heap(*heap["full"], funnel, window_size=(400, 400),
                                             plotter=plotter)
    white, blue, green = colour_classes(rgb)
    assert blue.any() and green.any()
    # the translucent funnel tints the picture above the heap, around the outlet
    outlet_row = int(round(geo.to_pixels([[0.0, 0.0, 0.070]])[0, 1]))
    band = rgb[outlet_row - 3:outlet_row + 3]
    assert np.any(np.all((band > 60) & (band < 245), axis=2))
    assert geo.to_pixels([[0.0, 0.0, 0.12]])[0, 1] > 0  # the funnel's top is in the frame


def test_save_png_round_trip(tmp_path, plan_photo):
    rgb = plan_photo[0]
    path = render.save_png(rgb, tmp_path / "sub" / "plan.png")
    np.testing.assert_array_equal(dip.read_image(path), rgb)  # RGB order kept
    with pytest.raises(ValueError):
        render.save_png(rgb.astype(float), tmp_path / "bad.png")
    with pytest.raises(ValueError):
        render.save_png(rgb, tmp_path / "bad.jpg")


def test_bad_arguments(plotter):
    pos = np.zeros((1, 3))
    r = np.array([SIZES[0]])
    with pytest.raises(ValueError, match="view"):
        render.render_heap(pos, r, np.array([True]), view="side", plotter=plotter)
    with pytest.raises(ValueError, match="palette"):
        render.render_heap(pos, r, np.array([True]), palette="sepia", plotter=plotter)
    with pytest.raises(ValueError, match="types == sand_type"):
        render.render_heap(pos, r, np.array([1]), plotter=plotter)
