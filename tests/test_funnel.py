"""Funnel mesh (paper Figure 6): geometry, STL round trip, validation, volume."""

import copy
import math

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")

from post.funnel import (  # noqa: E402
    funnel_mesh,
    funnel_profile,
    funnel_radius_at,
    funnel_top_height,
    funnel_volume,
    insertion_cones,
    validate_funnel,
    write_funnel_stl,
)

PAPER_FUNNEL = {
    "funnel": {
        "outlet_diameter": 0.015,
        "outlet_height": 0.060,
        "cones": [
            {"top_diameter": 0.030, "height": 0.020},
            {"top_diameter": 0.070, "height": 0.040},
        ],
        "bands_per_cone": 4,
        "segments": 48,
    }
}


@pytest.fixture(scope="module")
def mesh():
    return funnel_mesh(PAPER_FUNNEL)


def test_vertices_lie_on_the_cones(mesh):
    points = np.asarray(mesh.points)
    assert points.dtype == np.float64
    radius = np.hypot(points[:, 0], points[:, 1])
    expected = funnel_radius_at(PAPER_FUNNEL, points[:, 2])
    assert not np.any(np.isnan(expected))
    np.testing.assert_allclose(radius, expected, rtol=0, atol=1e-9)


def test_facets_stay_within_the_polygon_sagitta(mesh):
    # Between vertices the flat facets follow the chords of the circle:
    # inside the cone by at most r * (1 - cos(pi / segments)).
    faces = mesh.regular_faces
    mid = mesh.points[faces].mean(axis=1)
    radius = np.hypot(mid[:, 0], mid[:, 1])
    wall = funnel_radius_at(PAPER_FUNNEL, mid[:, 2])
    sagitta = wall * (1 - math.cos(math.pi / 48))
    assert np.all(radius <= wall + 1e-12)
    assert np.all(wall - radius <= sagitta + 1e-12)


def test_mesh_resolution_and_topology(mesh):
    n_rings = 2 * 4 + 1
    assert len(funnel_profile(PAPER_FUNNEL)) == n_rings
    assert mesh.is_all_triangles
    assert mesh.n_points == n_rings * 48
    assert mesh.n_cells == 2 * 48 * (n_rings - 1)
    # Open at outlet and top: exactly two boundary loops, no seam left open.
    edges = mesh.extract_feature_edges(
        boundary_edges=True, non_manifold_edges=True, feature_edges=False, manifold_edges=False
    )
    assert edges.n_cells == 2 * 48
    boundary_z = np.unique(np.round(edges.points[:, 2], 12))
    np.testing.assert_allclose(boundary_z, [0.060, 0.120], atol=1e-12)


def test_normals_point_into_the_funnel(mesh):
    normals = mesh.cell_data["Normals"]
    centres = mesh.cell_centers().points
    radial = np.einsum("ij,ij->i", normals[:, :2], centres[:, :2])
    assert np.all(radial < 0)


def test_bounding_box(mesh):
    np.testing.assert_allclose(
        mesh.bounds, [-0.035, 0.035, -0.035, 0.035, 0.060, 0.120], rtol=0, atol=1e-12
    )
    assert funnel_top_height(PAPER_FUNNEL) == pytest.approx(0.120, abs=1e-15)


def test_stl_round_trip(tmp_path, mesh):
    path = write_funnel_stl(PAPER_FUNNEL, tmp_path / "funnel.stl")
    text = path.read_text()
    assert text.startswith("solid")  # ASCII, which LIGGGHTS reads safely
    back = pv.read(str(path))
    assert back.n_cells == mesh.n_cells
    np.testing.assert_allclose(back.bounds, mesh.bounds, atol=1e-7)


def test_radius_at():
    assert funnel_radius_at(PAPER_FUNNEL, 0.060) == pytest.approx(0.0075)
    assert funnel_radius_at(PAPER_FUNNEL, 0.070) == pytest.approx(0.01125)
    assert funnel_radius_at(PAPER_FUNNEL, 0.080) == pytest.approx(0.015)
    assert funnel_radius_at(PAPER_FUNNEL, 0.100) == pytest.approx(0.025)
    assert funnel_radius_at(PAPER_FUNNEL, 0.120) == pytest.approx(0.035)
    assert math.isnan(funnel_radius_at(PAPER_FUNNEL, 0.059))
    assert math.isnan(funnel_radius_at(PAPER_FUNNEL, 0.121))


def test_volume_matches_frustum_formula():
    one_cone = {
        "outlet_diameter": 0.02,
        "outlet_height": 0.05,
        "cones": [{"top_diameter": 0.06, "height": 0.03}],
        "bands_per_cone": 2,
        "segments": 12,
    }
    # pi*h/3*(R^2 + R*r + r^2) with r = 0.01, R = 0.03, h = 0.03
    assert funnel_volume(one_cone) == pytest.approx(math.pi * 0.03 / 3 * (9e-4 + 3e-4 + 1e-4), rel=1e-12)
    # Both cones of the paper funnel, summed
    v1 = math.pi * 0.020 / 3 * (0.0075**2 + 0.0075 * 0.015 + 0.015**2)
    v2 = math.pi * 0.040 / 3 * (0.015**2 + 0.015 * 0.035 + 0.035**2)
    assert funnel_volume(PAPER_FUNNEL) == pytest.approx(v1 + v2, rel=1e-12)


def test_insertion_cones_keep_the_clearance_from_the_wall():
    clearance = 0.001
    pieces = insertion_cones(PAPER_FUNNEL, clearance)
    assert len(pieces) == 2
    for z_bottom, z_top, r_bottom, r_top in pieces:
        wall_bottom = funnel_radius_at(PAPER_FUNNEL, z_bottom)
        wall_top = funnel_radius_at(PAPER_FUNNEL, z_top)
        # perpendicular distance between the two parallel slant lines
        slant = math.hypot(z_top - z_bottom, wall_top - wall_bottom)
        gap = (wall_bottom - r_bottom) * (z_top - z_bottom) / slant
        assert gap == pytest.approx(clearance, rel=1e-12)
        assert (wall_top - wall_bottom) == pytest.approx(r_top - r_bottom, rel=1e-12)
    assert pieces[0][1] == pytest.approx(pieces[1][0])
    with pytest.raises(ValueError, match="clearance"):
        insertion_cones(PAPER_FUNNEL, 0.01)
    with pytest.raises(ValueError, match="clearance"):
        insertion_cones(PAPER_FUNNEL, -0.001)


def test_section_alone_is_accepted():
    assert funnel_volume(PAPER_FUNNEL["funnel"]) == funnel_volume(PAPER_FUNNEL)


def _broken(edit):
    geometry = copy.deepcopy(PAPER_FUNNEL)
    edit(geometry["funnel"])
    return geometry


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda f: f.update(outlet_diameter=0.0), "outlet_diameter"),
        (lambda f: f.update(outlet_diameter=-0.015), "outlet_diameter"),
        (lambda f: f.update(outlet_height=0.0), "outlet_height"),
        (lambda f: f.update(outlet_height=-0.01), "outlet_height"),
        (lambda f: f["cones"][1].update(top_diameter=0.0), r"cones\[1\]\.top_diameter"),
        (lambda f: f["cones"][1].update(top_diameter=-0.07), r"cones\[1\]\.top_diameter"),
        (lambda f: f["cones"][0].update(height=0.0), r"cones\[0\]\.height"),
        (lambda f: f["cones"][1].update(height=-0.04), r"cones\[1\]\.height"),
        # a cone narrower at the top than at its bottom
        (lambda f: f["cones"][1].update(top_diameter=0.025), r"cones\[1\]\.top_diameter"),
        # the outlet wider than the first cone's top
        (lambda f: f.update(outlet_diameter=0.040), r"cones\[0\]\.top_diameter"),
        (lambda f: f.update(cones=[]), "cones"),
        (lambda f: f.pop("cones"), "cones"),
        (lambda f: f.pop("outlet_height"), "outlet_height"),
        (lambda f: f.update(bands_per_cone=0), "bands_per_cone"),
        (lambda f: f.update(segments=2), "segments"),
        (lambda f: f["cones"][0].update(height="2 cm"), r"cones\[0\]\.height"),
    ],
)
def test_validation_names_the_field(edit, field):
    geometry = _broken(edit)
    with pytest.raises(ValueError, match=field):
        validate_funnel(geometry)
    with pytest.raises(ValueError, match=field):
        funnel_mesh(geometry)


def test_valid_geometry_passes():
    validate_funnel(PAPER_FUNNEL)
