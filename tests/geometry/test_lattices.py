"""Exact lattices: degenerate (5+ cospherical points) input is normal input."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate

S_HEX = 2.0 + 6.0 * np.sqrt(2.0 / (3.0 * np.sqrt(3.0)))  # 5.7224: 2 unit hexagons + 6 unit-height sides

CASES = [
    ("simple cubic", data.simple_cubic, 3, 6.0, 6),
    ("bcc", data.bcc, 3, 5.3147, 14),
    ("fcc", data.fcc, 2, 5.3454, 12),
    ("hexagonal prisms", data.hexagonal_prisms, (3, 2, 3), S_HEX, 8),
    ("hcp", data.hcp, (2, 1, 2), 5.3454, 12),
]


@pytest.mark.parametrize("method", ["auto", "qhull"])
@pytest.mark.parametrize("name,make,n,s_ref,faces", CASES, ids=[c[0] for c in CASES])
def test_lattice_cells_exact(name, make, n, s_ref, faces, method):
    points, box = make(n)
    t = tessellate(points, box, method=method)
    np.testing.assert_allclose(t.volumes, 1.0, rtol=0, atol=1e-10)
    np.testing.assert_allclose(t.shape_indices, t.shape_indices[0], rtol=0, atol=1e-10)
    assert abs(t.shape_indices[0] - s_ref) < 5e-5  # reference values are given to 4 decimals
    assert (t.n_faces == faces).all()
    np.testing.assert_allclose(t.centroids, points, atol=1e-10)
    # all facets of one kind have one area: the nonzero facet areas take few distinct values
    nonzero = t.facet_areas[~t.facet_zero_area]
    assert len(np.unique(np.round(nonzero, 9))) <= 3


def test_exact_reference_shape_indices():
    """Closed forms: cube 6; truncated octahedron (3 + 6 sqrt 3) / 2^(4/3) * ...; prism 5.7224."""
    # truncated octahedron of edge a: V = 8 sqrt(2) a^3, S = (6 + 12 sqrt 3) a^2
    s_bcc = (6 + 12 * np.sqrt(3)) / (8 * np.sqrt(2)) ** (2 / 3)
    # rhombic dodecahedron of edge a: V = 16 sqrt(3)/9 a^3, S = 8 sqrt(2) a^2
    s_fcc = 8 * np.sqrt(2) / (16 * np.sqrt(3) / 9) ** (2 / 3)
    for make, n, s in [(data.bcc, 2, s_bcc), (data.fcc, 2, s_fcc), (data.simple_cubic, 2, 6.0),
                       (data.hexagonal_prisms, (2, 1, 2), S_HEX)]:
        t = tessellate(*make(n))
        np.testing.assert_allclose(t.shape_indices, s, rtol=0, atol=1e-10)


@pytest.mark.parametrize("make,n", [(data.simple_cubic, 1), (data.simple_cubic, 2), (data.bcc, 1),
                                    (data.fcc, 1), (data.hexagonal_prisms, (1, 1, 1))])
def test_tiny_systems(make, n):
    """Down to N = 1 and 2: cells touch their own images; several image layers are needed."""
    points, box = make(n)
    t = tessellate(points, box)
    np.testing.assert_allclose(t.volumes, 1.0, atol=1e-10)
    assert t.volumes.sum() == pytest.approx(np.prod(box), rel=1e-12)
    # facets sum to the surface, counting a self-facet from both sides
    s = np.zeros(len(points))
    np.add.at(s, t.facet_pairs[:, 0], t.facet_areas)
    np.add.at(s, t.facet_pairs[:, 1], t.facet_areas)
    np.testing.assert_allclose(s, t.areas, atol=1e-12)


def test_simple_cubic_neighbours_and_zero_facets():
    points, box = data.simple_cubic(3)
    t = tessellate(points, box)
    assert (t.n_faces == 6).all()
    # zero-area facets (face and body diagonals of the cube cells) are listed and marked
    assert t.facet_zero_area.any()
    np.testing.assert_allclose(t.facet_areas[~t.facet_zero_area], 1.0, atol=1e-12)
    assert (np.diff(t.neighbor_offsets) == 6).all()
    # the six neighbours of cell 0 are the six lattice neighbours
    d = points[t.neighbors(0)] - points[0]
    d -= box * np.round(d / box)
    np.testing.assert_allclose(np.sort(np.abs(d).sum(axis=1)), 1.0, atol=1e-12)


def test_hexagonal_prism_gyration_exact():
    """Regular hexagon of side s: I/A = 5 s^2 / 24 in plane; unit height: 1/12 along z."""
    t = tessellate(*data.hexagonal_prisms((2, 1, 2)))
    s2 = 2.0 / (3.0 * np.sqrt(3.0))
    expected = np.diag([5 * s2 / 24, 5 * s2 / 24, 1.0 / 12.0])
    np.testing.assert_allclose(t.gyration_tensors, np.broadcast_to(expected, t.gyration_tensors.shape), atol=1e-12)


def test_cube_gyration_exact():
    t = tessellate(*data.simple_cubic(2))
    np.testing.assert_allclose(t.gyration_tensors, np.broadcast_to(np.eye(3) / 12, (8, 3, 3)), atol=1e-12)


def test_facet_polygons_of_cube():
    t = tessellate(*data.simple_cubic(2))
    for f in np.flatnonzero(~t.facet_zero_area):
        poly = t.facet_polygon(f)
        assert poly.shape == (4, 3)  # merged vertices: a square has four
        i = t.facet_pairs[f, 0]
        # the polygon lies on the bisector plane, half a spacing from the cell centre
        np.testing.assert_allclose((poly - t.points[i]) @ t.facet_normals[f], 0.5, atol=1e-12)
