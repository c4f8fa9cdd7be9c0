"""The three angle-of-repose operators on synthetic heaps with a toe and a rounded tip.

Each operator's expected reading is derived from the heap's known surface
(:func:`tests.test_repose_geometry.heap_surface`, the surface of particle
centres), not fitted to the operator's output:

* the generator keeps a particle when its centre lies below the surface plus
  a uniform offset of +-1 radius, so the surface of centres crosses a height
  z where ``heap_surface(d) = z`` (half the particles kept), and the foot of
  the base layer (centres at z = r) lies where the surface falls from 2 r to
  0 (all kept to none kept);
* slicing: circles on the planes z_lower = mean radius and z_upper = 80 % of
  the apex; the heap's radius on each is where the surface of centres
  crosses it;
* cone fit on the same band: the least-squares slope of the surface of
  centres over the radii whose surface lies in the band, each radius
  weighted by its circumference (the fit's bins have equal areas);
* laboratory: H the apex, D/2 the foot of the base layer plus a radius.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from post.repose import measure_repose, outline_reach, ruler_reading
from tests.test_repose_geometry import SIZES, _write_dump, heap_surface, synthetic_heap

MAIN = Path(__file__).resolve().parents[1]
R_MEAN = float(SIZES.mean())


def _radius_where(z, surface, d_max=0.08):
    """Distance (m) from the axis where a decreasing surface falls to height z (m)."""
    d = np.linspace(0.0, d_max, 160001)
    below = np.nonzero(surface(d) <= z)[0]
    return float(d[below[0]]) if len(below) else d_max


def expected_readings(surface, apex_height):
    """Each operator's reading (deg) on a heap with this surface of centres and apex (m)."""
    z_lower, z_upper = R_MEAN, 0.8 * apex_height
    r_lower, r_upper = _radius_where(z_lower, surface), _radius_where(z_upper, surface)
    slicing = math.degrees(math.atan2(z_upper - z_lower, r_lower - r_upper))
    d = np.linspace(r_upper, r_lower, 4001)
    z = surface(d)
    slope = np.polyfit(d, z, 1, w=np.sqrt(d))[0]
    cone_fit = math.degrees(math.atan(-slope))
    # the foot of the base layer: between where the surface is at 2 r and at 0
    foot = (_radius_where(2 * R_MEAN, surface) + R_MEAN, _radius_where(0.0, surface) + R_MEAN)
    lab = tuple(math.degrees(math.atan2(apex_height, f)) for f in foot[::-1])
    return slicing, cone_fit, lab


HEAPS = {
    "cone": dict(),
    "toe": dict(toe=(18.0, 0.004)),
    "rounded tip": dict(tip=0.008),
    "toe and rounded tip": dict(toe=(18.0, 0.004), tip=0.008),
}


@pytest.fixture(scope="module", params=list(HEAPS), ids=list(HEAPS))
def shaped_heap(request):
    shape = HEAPS[request.param]
    positions, radii, _ = synthetic_heap(32.0, seed=21, **shape)
    return request.param, shape, positions, radii


def test_each_operator_reads_what_the_surface_says(shaped_heap):
    name, shape, positions, radii = shaped_heap
    result = measure_repose(positions, radii)
    assert not result.no_slope
    surface = lambda d: heap_surface(d, 32.0, **shape)  # noqa: E731
    slicing, cone_fit, lab = expected_readings(surface, result.apex_z)
    assert result.angle_slicing_deg == pytest.approx(slicing, abs=1.0), name
    assert result.angle_conefit_deg == pytest.approx(cone_fit, abs=1.0), name
    # the laboratory reading lies between the two ends of the foot (a derived interval)
    assert lab[0] - 0.3 <= result.angle_lab_deg <= lab[1] + 0.3, (name, result.angle_lab_deg, lab)
    # (the apex itself, the height every operator starts from, is checked in test_repose_geometry)


def test_the_operators_part_by_the_derived_amount(shaped_heap):
    # The difference between slicing and the laboratory reading is a property
    # of the shape: near zero on a plain cone, of the derived sign and size
    # on a toe or a rounded tip.
    name, shape, positions, radii = shaped_heap
    result = measure_repose(positions, radii)
    slicing, _, lab = expected_readings(lambda d: heap_surface(d, 32.0, **shape), result.apex_z)
    expected_gap = (slicing - lab[1], slicing - lab[0])
    gap = result.angle_slicing_deg - result.angle_lab_deg
    assert expected_gap[0] - 1.0 <= gap <= expected_gap[1] + 1.0, (name, gap, expected_gap)
    if not shape:
        assert abs(gap) < 1.5 and not result.methods_disagree, gap
    assert math.isfinite(result.angle_slicing_c2max_deg)


def test_outline_reach_stops_at_the_first_wide_gap():
    r = 1e-3
    # discs along +x at 0, 2, 4 mm (touching), then a 2.5 mm gap, then one at 8.5 mm
    x = np.array([0.0, 2e-3, 4e-3, 8.5e-3, -2e-3])
    positions = np.column_stack([x, np.zeros(5), np.full(5, r)])
    radii = np.full(5, r)
    assert outline_reach(positions, radii, (0, 0), 0.0, gap=2e-3) == pytest.approx(5e-3)
    assert outline_reach(positions, radii, (0, 0), 0.0, gap=3e-3) == pytest.approx(9.5e-3)
    assert outline_reach(positions, radii, (0, 0), 180.0, gap=2e-3) == pytest.approx(3e-3)
    # a disc off the line by 0.6 r is crossed by a chord of 0.8 r half-length
    off = np.array([[0.0, 0.0, r], [2.8e-3, 0.6e-3, r]])
    assert outline_reach(off, np.full(2, r), (0, 0), 0.0, gap=2e-3) == pytest.approx(2.8e-3 + 0.8e-3)
    reading = ruler_reading(positions, radii, apex_z=4e-3, gap=2e-3)
    # along x 5 + 3 mm; along y a single disc of 2 mm
    assert reading.diameters == pytest.approx([8e-3, 2e-3])
    assert reading.angle_deg == pytest.approx(math.degrees(math.atan2(2 * 4e-3, 5e-3)))


def _pancake(n_layers, seed=0, extent=0.06):
    """Hexagonal layers of 1 mm spheres: a heap without a slope."""
    pitch = 2.05e-3
    i = np.arange(-int(extent / pitch), int(extent / pitch) + 1)
    u, v = np.meshgrid(i, i, indexing="ij")
    xy = np.column_stack([(u + 0.5 * v).ravel(), (v * math.sqrt(3) / 2).ravel()]) * pitch
    xy = xy[np.hypot(*xy.T) < extent]
    layers = [np.column_stack([xy + k * pitch / 2, np.full(len(xy), 1e-3 + k * 1.7e-3)]) for k in range(n_layers)]
    positions = np.vstack(layers)
    return positions, np.full(len(positions), 1e-3)


def test_a_layer_has_no_slope():
    positions, radii = _pancake(2)
    result = measure_repose(positions, radii)
    assert result.no_slope
    assert "particle diameters" in result.no_slope_reason
    for angle in (result.angle_slicing_deg, result.angle_conefit_deg, result.angle_lab_deg):
        assert math.isnan(angle)
    as_json = result.to_dict()
    assert as_json["no_slope"] is True and as_json["angle_slicing_deg"] is None


def test_a_wide_low_heap_has_no_slope():
    # 4 layers high (above the 3-layer rule) but 18 cm wide: about 4.5 degrees
    positions, radii = _pancake(4, extent=0.09)
    result = measure_repose(positions, radii)
    assert result.no_slope and "below 5 deg" in result.no_slope_reason, result.no_slope_reason
    # with a lower threshold the angle rule lets it through, and the plateau rule refuses it
    plateau = measure_repose(positions, radii, min_angle_deg=1.0)
    assert plateau.no_slope and "no flank" in plateau.no_slope_reason, plateau.no_slope_reason


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "post.repose", *map(str, args)], capture_output=True,
                          text=True, cwd=MAIN)


def test_cli_flags_a_heap_without_a_slope(tmp_path):
    positions, radii = _pancake(2)
    dump = _write_dump(tmp_path / "layer.vtk", positions, radii)
    out = _cli(dump, "--json")
    assert out.returncode == 0, out.stderr
    flagged = json.loads(out.stdout)
    assert flagged["no_slope"] is True
    assert flagged["angle_slicing_deg"] is None and flagged["angle_lab_deg"] is None
    text = _cli(dump)
    assert "NO SLOPE" in text.stdout and "deg" not in text.stdout.split("NO SLOPE")[0]
    rng = np.random.default_rng(0)
    lonely = _write_dump(tmp_path / "five.vtk", np.column_stack([rng.uniform(-0.05, 0.05, (5, 2)), np.full(5, 1e-3)]),
                         np.full(5, 1e-3))
    assert json.loads(_cli(lonely, "--json").stdout)["no_slope"] is True
