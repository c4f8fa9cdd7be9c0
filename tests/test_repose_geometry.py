"""Angle of repose on synthetic sphere heaps of known angle (no mocks).

The heaps are built here, independently of ``post.repose``:

* a base layer of particles resting on the base (a jittered hexagonal layer,
  centres at z = r), as a poured DEM heap has;
* above it a randomly rotated, jittered face-centred cubic lattice whose
  spacing gives a nominal volume fraction of 0.6 (0.53-0.55 once cut to the
  cone), radii drawn from the DEM's discrete sizes {0.77, ..., 1.0} mm;
* a particle is kept if its centre lies below the cone surface
  z = (R - d) tan(angle) plus a uniform offset of +-1 radius per particle:
  a rough surface, with particles sticking out or missing by about a radius;
* a few sweeps push overlapping pairs apart (overlaps < 0.1 radius for 99 %
  of the contacts), and the few particles left touching nothing of the body
  (by a flood fill from the centre) are removed, since a settled heap has none;
* 20 scattered particles on the base 15-40 mm beyond the foot.

A heap of 40 mm base radius holds 5.6k-8.7k spheres and takes ~0.4 s to build.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from post.repose import (
    CIRCLE_RULES,
    measure_repose,
    plot_slicing,
    read_dump,
    slicing_counts,
    split_heap,
)

SIZES = np.array([0.77, 0.83, 0.89, 0.95, 1.00]) * 1e-3  # m, the DEM's radii
MAIN = Path(__file__).resolve().parents[1]


def _rotation(rng) -> np.ndarray:
    w, x, y, z = (q := rng.normal(size=4)) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _relax(positions, radii, on_base, sweeps=6):
    """Push overlapping pairs apart (Jacobi sweeps); base-layer particles stay on the base."""
    positions = positions.copy()
    for _ in range(sweeps):
        pairs = cKDTree(positions).query_pairs(2 * SIZES.max(), output_type="ndarray")
        a, b = pairs[:, 0], pairs[:, 1]
        delta = positions[b] - positions[a]
        dist = np.linalg.norm(delta, axis=1)
        overlap = radii[a] + radii[b] - dist
        push = np.where(overlap > 0, 0.5 * overlap / np.maximum(dist, 1e-12), 0.0)[:, None] * delta
        move = np.zeros_like(positions)
        np.add.at(move, a, -push)
        np.add.at(move, b, push)
        move[on_base, 2] = 0.0
        positions += move
        positions[:, 2] = np.maximum(positions[:, 2], radii)
    return positions


def _body(positions, radii, gap=0.25 * SIZES.mean()):
    """Mask of the particles reached from the one nearest the origin through contacts
    (surface gap <= ``gap``), by breadth-first flood fill."""
    tree = cKDTree(positions)
    reached = np.zeros(len(radii), bool)
    frontier = np.array([np.argmin(np.linalg.norm(positions, axis=1))])
    reached[frontier] = True
    while len(frontier):
        found = []
        for i, near in zip(frontier, tree.query_ball_point(positions[frontier], 2 * SIZES.max() + gap)):
            near = np.asarray(near, dtype=int)
            near = near[~reached[near]]
            touching = np.linalg.norm(positions[near] - positions[i], axis=1) <= radii[near] + radii[i] + gap
            found.append(near[touching])
        frontier = np.unique(np.concatenate(found)) if found else np.array([], int)
        reached[frontier] = True
    return reached


def heap_surface(d, angle_deg, base_radius=0.040, *, truncate_at=None, toe=None, tip=None):
    """Height (m) of the synthetic heap's surface of particle centres at distance ``d`` (m) from the axis.

    A cone of ``angle_deg`` reaching the base at ``base_radius``; ``tip`` (m)
    rounds the apex into the hyperbola ``(R - sqrt(d**2 + tip**2)) tan(angle)``
    (the cone far from the axis, lower by about ``tip * tan(angle)`` on it);
    ``toe`` (angle_deg, height_m) a gentler cone that takes over near the base;
    ``truncate_at`` cuts the cone flat at this fraction of its height.
    """
    tan = math.tan(math.radians(angle_deg))
    flank = np.hypot(d, tip) if tip else np.asarray(d, dtype=float)
    z = (base_radius - flank) * tan
    if toe is not None:
        toe_tan = math.tan(math.radians(toe[0]))
        kink = base_radius - toe[1] / toe_tan
        z = np.maximum(toe[1] + (kink - flank) * tan, (base_radius - d) * toe_tan)
    if truncate_at is not None:
        z = np.minimum(z, truncate_at * base_radius * tan)
    return z


def synthetic_heap(
    angle_deg,
    *,
    seed,
    base_radius=0.040,
    volume_fraction=0.6,
    roughness=1.0,
    truncate_at=None,
    toe=None,
    tip=None,
    n_scattered=20,
):
    """Sphere packing filling a cone of known angle on the base z = 0, axis at x = y = 0.

    The surface is :func:`heap_surface` (``truncate_at``, ``toe``, ``tip``
    as there).  Returns positions (N, 3) m, radii (N,) m and a mask of the
    scattered particles.
    """
    rng = np.random.default_rng(seed)
    r_mean = SIZES.mean()
    spacing = (4 * np.mean(4 / 3 * np.pi * SIZES**3) / volume_fraction) ** (1 / 3)
    tan = math.tan(math.radians(angle_deg))
    height = base_radius * tan

    def surface(d):
        return heap_surface(d, angle_deg, base_radius, truncate_at=truncate_at, toe=toe, tip=tip)

    extent = 1.1 * max(base_radius, height)
    i = np.arange(-int(extent / spacing) - 2, int(extent / spacing) + 3)
    cells = np.stack(np.meshgrid(i, i, i, indexing="ij"), axis=-1).reshape(-1, 1, 3)
    fcc = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    bulk = ((cells + fcc) * spacing).reshape(-1, 3) @ _rotation(rng).T
    bulk += rng.uniform(-0.5, 0.5, 3) * spacing + [0, 0, extent / 2]
    bulk += rng.normal(scale=0.05 * spacing, size=bulk.shape)
    bulk_r = rng.choice(SIZES, size=len(bulk))
    above = bulk[:, 2] - bulk_r >= 1.4 * r_mean
    bulk, bulk_r = bulk[above], bulk_r[above]

    pitch = 2.15 * r_mean
    m = int(base_radius / pitch) + 3
    u, v = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1), indexing="ij")
    xy = np.column_stack([(u + 0.5 * v).ravel(), (v * math.sqrt(3) / 2).ravel()]) * pitch
    phi = rng.uniform(0, 2 * np.pi)
    xy = xy @ np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]]).T
    xy += rng.normal(scale=0.05 * pitch, size=xy.shape)
    layer_r = rng.choice(SIZES, size=len(xy))
    layer = np.column_stack([xy, layer_r])
    # bulk particles that would sink into the base layer are left out
    dist, j = cKDTree(layer).query(bulk)
    clear = dist >= bulk_r + layer_r[j] - 0.15 * r_mean
    positions = np.vstack([layer, bulk[clear]])
    radii = np.concatenate([layer_r, bulk_r[clear]])

    d = np.hypot(positions[:, 0], positions[:, 1])
    inside = positions[:, 2] <= surface(d) + rng.uniform(-roughness, roughness, len(radii)) * radii
    positions, radii = positions[inside], radii[inside]

    positions = _relax(positions, radii, on_base=np.abs(positions[:, 2] - radii) < 1e-12)
    # the cut leaves a few particles (at the foot, mostly) touching nothing of the
    # body; a settled heap has none
    body = _body(positions, radii)
    positions, radii = positions[body], radii[body]

    far_r = rng.choice(SIZES, size=n_scattered)
    far_d = rng.uniform(base_radius + 0.015, base_radius + 0.040, n_scattered)
    far_phi = rng.uniform(0, 2 * np.pi, n_scattered)
    far = np.column_stack([far_d * np.cos(far_phi), far_d * np.sin(far_phi), far_r])
    scattered = np.r_[np.zeros(len(radii), bool), np.ones(n_scattered, bool)]
    return np.vstack([positions, far]), np.concatenate([radii, far_r]), scattered


@pytest.fixture(scope="module", params=[25.0, 30.0, 35.0], ids=lambda a: f"{a:g}deg")
def heap(request):
    angle = request.param
    positions, radii, scattered = synthetic_heap(angle, seed=int(angle))
    return angle, positions, radii, scattered


def test_synthetic_heap_looks_like_a_heap(heap):
    angle, positions, radii, scattered = heap
    body = ~scattered
    height = 0.040 * math.tan(math.radians(angle))
    cone_volume = math.pi * 0.040**2 * height / 3
    fraction = np.sum(4 / 3 * np.pi * radii[body] ** 3) / cone_volume
    assert 0.5 < fraction < 0.62
    pairs = cKDTree(positions).query_pairs(2 * SIZES.max(), output_type="ndarray")
    overlap = radii[pairs[:, 0]] + radii[pairs[:, 1]] - np.linalg.norm(
        positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1
    )
    assert np.quantile(overlap / SIZES.mean(), 0.99) < 0.1
    assert np.all(positions[:, 2] >= radii - 1e-12)  # nothing below the base


def test_both_methods_measure_the_known_angle(heap):
    angle, positions, radii, scattered = heap
    result = measure_repose(positions, radii)
    assert result.angle_slicing_deg == pytest.approx(angle, abs=1.0)
    assert result.angle_conefit_deg == pytest.approx(angle, abs=1.0)
    assert not result.methods_disagree
    assert result.n_scattered == scattered.sum()
    assert result.n_heap == len(radii) - scattered.sum()
    # the planes: lower one mean radius above the base, upper at 80 % of the apex
    assert result.slicing.z_lower == pytest.approx(np.mean(radii[~scattered]))
    assert result.slicing.z_upper == pytest.approx(0.8 * result.apex_z)
    assert result.apex_z == pytest.approx(0.040 * math.tan(math.radians(angle)), abs=2.5 * SIZES.max())
    assert result.slicing.circle_id_lower > result.slicing.circle_id_upper
    s = result.slicing
    assert s.r_lower == pytest.approx(s.circle_radii[s.circle_id_lower - 1])
    # the foot of the heap's centres is about one radius / tan(angle) inside the cone's
    assert 0.040 - 4e-3 < result.slicing.r_lower < 0.040


def test_the_method_can_fail(heap):
    angle, positions, radii, _ = heap
    result = measure_repose(positions, radii)
    for other in (angle - 5, angle + 5):
        assert abs(result.angle_slicing_deg - other) > 1.0
        assert abs(result.angle_conefit_deg - other) > 1.0


def test_split_heap_finds_the_scattered_particles(heap):
    _, positions, radii, scattered = heap
    np.testing.assert_array_equal(split_heap(positions, radii), ~scattered)


def test_scattered_particles_do_not_move_the_result(heap):
    _, positions, radii, scattered = heap
    with_them = measure_repose(positions, radii)
    without = measure_repose(positions[~scattered], radii[~scattered])
    assert with_them.angle_slicing_deg == without.angle_slicing_deg
    assert with_them.angle_conefit_deg == without.angle_conefit_deg
    assert without.n_scattered == 0


def test_circle_counts_by_brute_force():
    rng = np.random.default_rng(1)
    positions = rng.uniform(-0.01, 0.01, (400, 3))
    radii = rng.choice(SIZES, 400)
    rho = np.linspace(0.0005, 0.014, 30)
    c1, c2 = slicing_counts(positions, radii, 0.002, rho, center=(0.001, -0.002))
    offset = positions[:, 2] - 0.002
    cut = np.abs(offset) < radii
    d = np.hypot(positions[:, 0] - 0.001, positions[:, 1] + 0.002)
    s = np.sqrt(np.where(cut, radii**2 - offset**2, 0))
    for k, circle in enumerate(rho):
        assert c1[k] == np.sum(cut & (d < circle))
        assert c2[k] == np.sum(cut & (np.abs(d - circle) < s))


def test_off_centre_heap_and_raised_base():
    positions, radii, scattered = synthetic_heap(30.0, seed=7)
    shifted = positions + [0.1, -0.05, 0.3]
    moved = measure_repose(shifted, radii, center=(0.1, -0.05), base_z=0.3)
    here = measure_repose(positions, radii)
    assert moved.angle_slicing_deg == pytest.approx(here.angle_slicing_deg, abs=1e-6)
    assert moved.angle_conefit_deg == pytest.approx(here.angle_conefit_deg, abs=1e-6)
    assert moved.slicing.z_lower == pytest.approx(0.3 + np.mean(radii[~scattered]))
    assert moved.n_scattered == scattered.sum()


@pytest.mark.parametrize("truncate_at", [0.9, 0.6])
def test_flat_topped_heap_measures_its_flank(truncate_at):
    # The apex is then the plateau; both the 80 % plane and the 20-80 % window
    # lie on the flank, whatever the truncation height.
    positions, radii, _ = synthetic_heap(30.0, seed=3, truncate_at=truncate_at)
    result = measure_repose(positions, radii)
    assert result.apex_z == pytest.approx(truncate_at * 0.040 * math.tan(math.radians(30)), abs=2.5e-3)
    assert result.angle_slicing_deg == pytest.approx(30.0, abs=1.0)
    assert result.angle_conefit_deg == pytest.approx(30.0, abs=1.0)


def test_a_gentle_toe_on_the_same_band_and_on_the_flank_only():
    # 35 degree flanks on a 15 degree toe 3 mm high.  On the slicing planes'
    # band (the default) both methods see the toe and agree; a cone fit on
    # 20-80 % of the height sees only the flank, and the flag says so.
    positions, radii, _ = synthetic_heap(35.0, seed=5, toe=(15.0, 0.003))
    same_band = measure_repose(positions, radii)
    assert not same_band.methods_disagree
    assert same_band.angle_slicing_deg < 33.0 and same_band.angle_conefit_deg < 33.0
    flank = measure_repose(positions, radii, fit_range=(0.2, 0.8))
    assert flank.methods_disagree
    assert flank.angle_conefit_deg == pytest.approx(35.0, abs=1.5)
    assert flank.angle_slicing_deg == same_band.angle_slicing_deg
    relaxed = measure_repose(positions, radii, fit_range=(0.2, 0.8), disagreement_threshold_deg=10.0)
    assert not relaxed.methods_disagree


def test_circle_rules_on_a_known_heap():
    # Evidence for the default rule; see the module docstring for the statistics.
    positions, radii, _ = synthetic_heap(30.0, seed=11)
    measured = {
        rule: measure_repose(positions, radii, circle_rule=rule).angle_slicing_deg for rule in CIRCLE_RULES
    }
    assert all(abs(angle - 30.0) < 5.0 for angle in measured.values()), measured
    assert measured["edge"] == pytest.approx(30.0, abs=1.0)
    with pytest.raises(ValueError, match="circle_rule"):
        measure_repose(positions, radii, circle_rule="nearest")


def test_frequencies_exposed_for_the_figure(tmp_path, heap):
    _, positions, radii, _ = heap
    s = measure_repose(positions, radii).slicing
    k = len(s.circle_radii)
    for array in (s.c1_lower, s.c2_lower, s.c1_upper, s.c2_upper, s.frequency_lower, s.frequency_upper):
        assert array.shape == (k,)
    np.testing.assert_allclose(s.circle_radii, s.circle_radii[0] * np.arange(1, k + 1))
    inside = s.c2_upper > 0
    np.testing.assert_allclose(s.frequency_upper[inside], s.c1_upper[inside] / s.c2_upper[inside])
    assert np.all(np.isnan(s.frequency_upper[~inside]))


def test_plot(tmp_path, dump):
    _, positions, radii, *_ = dump
    path = plot_slicing(measure_repose(positions, radii), tmp_path / "fig7c.png")
    assert path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------- dumps and CLI


def _write_dump(path, positions, radii, types=None, arrays=("radius", "type")):
    import pyvista as pv

    cloud = pv.PolyData(np.asarray(positions, dtype=np.float32))  # LIGGGHTS writes float
    if "radius" in arrays:
        cloud.point_data["radius"] = np.asarray(radii, dtype=np.float32)
    if "type" in arrays:
        cloud.point_data["type"] = np.ones(len(radii), np.int32) if types is None else types
    cloud.save(str(path), binary=False)
    return path


def _cli(*args):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, "-m", "post.repose", *map(str, args)],
        cwd=MAIN,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture(scope="module")
def dump(tmp_path_factory):
    positions, radii, scattered = synthetic_heap(30.0, seed=2)
    types = np.where(np.random.default_rng(0).random(len(radii)) < 0.5, 1, 2).astype(np.int32)
    path = _write_dump(tmp_path_factory.mktemp("dump") / "heap.vtk", positions, radii, types)
    return path, positions, radii, types, scattered


def test_read_dump(dump):
    path, positions, radii, types, _ = dump
    assert path.read_text().startswith("# vtk DataFile")
    p, r, t = read_dump(path)
    assert p.dtype == np.float64 and r.dtype == np.float64
    np.testing.assert_allclose(p, positions, atol=1e-7)
    np.testing.assert_allclose(r, radii, rtol=1e-6)
    np.testing.assert_array_equal(t, types)


def test_read_dump_liggghts_legacy_ascii(tmp_path, dump):
    # the layout of LIGGGHTS' `dump custom/vtk`: version 2.0, vertices, scalars
    _, positions, radii, types, _ = dump
    n = len(radii)
    lines = ["# vtk DataFile Version 2.0", "LIGGGHTS dump", "ASCII", "DATASET POLYDATA", f"POINTS {n} float"]
    lines += [f"{x:.7g} {y:.7g} {z:.7g}" for x, y, z in positions]
    lines += [f"VERTICES {n} {2 * n}"] + [f"1 {i}" for i in range(n)]
    lines += [f"POINT_DATA {n}", "SCALARS type int 1", "LOOKUP_TABLE default"] + [str(t) for t in types]
    lines += ["SCALARS radius float 1", "LOOKUP_TABLE default"] + [f"{r:.7g}" for r in radii]
    path = tmp_path / "dump_1000.vtk"
    path.write_text("\n".join(lines) + "\n")
    p, r, t = read_dump(path)
    np.testing.assert_allclose(p, positions, atol=1e-7)
    np.testing.assert_allclose(r, radii, rtol=1e-6)
    np.testing.assert_array_equal(t, types)


def test_read_dump_xml(tmp_path, dump):
    import pyvista as pv

    _, positions, radii, types, _ = dump
    cloud = pv.PolyData(positions.astype(np.float32))
    cloud.point_data["radius"] = radii.astype(np.float32)
    cloud.point_data["type"] = types
    cloud.save(str(tmp_path / "heap.vtp"))
    cloud.cast_to_unstructured_grid().save(str(tmp_path / "heap.vtu"))
    for name in ("heap.vtp", "heap.vtu"):
        p, r, t = read_dump(tmp_path / name)
        np.testing.assert_allclose(p, positions, atol=1e-7)
        np.testing.assert_array_equal(t, types)


def test_cli_json_equals_the_library(tmp_path, dump):
    path, *_, scattered = dump
    out = _cli(path, "--json", "--plot", tmp_path / "fig.png")
    assert out.returncode == 0, out.stderr
    reported = json.loads(out.stdout)
    positions, radii, _ = read_dump(path)
    expected = json.loads(json.dumps(measure_repose(positions, radii).to_dict()))
    assert reported == expected
    for key in (
        "angle_slicing_deg",
        "angle_conefit_deg",
        "apex_height",
        "r_lower",
        "r_upper",
        "circle_id_lower",
        "circle_id_upper",
        "n_heap",
        "n_scattered",
        "methods_disagree",
    ):
        assert key in reported
    assert reported["angle_slicing_deg"] == pytest.approx(30.0, abs=1.0)
    assert reported["n_scattered"] == scattered.sum()
    assert (tmp_path / "fig.png").stat().st_size > 10_000


def test_cli_text_output(dump, capsys):
    from post.repose import main

    path, positions, radii, *_ = dump
    assert main([str(path), "--center", "0", "0", "--base-z", "0"]) == 0
    text = capsys.readouterr().out
    result = measure_repose(*read_dump(path)[:2])
    assert f"circle slicing: {result.angle_slicing_deg:.2f} deg" in text
    assert f"cone fit:       {result.angle_conefit_deg:.2f} deg" in text


def _bad_inputs(tmp):
    missing = tmp / "missing.vtk"
    text = tmp / "notes.vtk"
    text.write_text("these are not particles\n")
    no_radius = _write_dump(tmp / "no_radius.vtk", np.zeros((3, 3)), np.ones(3), arrays=("type",))
    empty = tmp / "empty.vtk"
    empty.write_text("# vtk DataFile Version 2.0\nempty\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n")
    return [
        (missing, "no such file"),
        (text, "not a legacy VTK file"),
        (no_radius, "no point array 'radius'"),
        (empty, "no particles"),
    ]


def test_cli_bad_input(tmp_path):
    for path, problem in _bad_inputs(tmp_path):
        out = _cli(path)
        assert out.returncode != 0, path
        assert out.stdout == ""
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1, out.stderr
        assert str(path) in lines[0] and problem in lines[0], lines[0]
        assert "Traceback" not in out.stderr
