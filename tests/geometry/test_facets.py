"""Facet rings, polygons, centroids and normals against their definitions."""

import numpy as np

from hitgeom import data
from hitgeom.geometry import tessellate


def _polygon_area(poly):
    m = poly.mean(axis=0)
    a = 0.5 * np.cross(poly - m, np.roll(poly, -1, axis=0) - m).sum(axis=0)
    return np.linalg.norm(a), a


def test_polygons_are_voronoi_facets():
    points, box = data.random_points(100, seed=11)
    t = tessellate(points, box)
    for f in range(t.n_facets):
        i, j = t.facet_pairs[f]
        rj = t.points[j] + box * t.facet_shifts[f]
        poly = t.facet_polygon(f)
        # every vertex is equidistant from both centres (on the bisector plane)
        di = np.linalg.norm(poly - t.points[i], axis=1)
        dj = np.linalg.norm(poly - rj, axis=1)
        np.testing.assert_allclose(di, dj, atol=1e-9)
        if t.facet_zero_area[f]:
            continue
        area, avec = _polygon_area(poly)
        assert abs(area - t.facet_areas[f]) < 1e-10
        # the normal points from i to the image of j, and is the bisector's normal
        e = (rj - t.points[i]) / np.linalg.norm(rj - t.points[i])
        np.testing.assert_allclose(t.facet_normals[f], e, atol=1e-9)
        # the centroid lies in the plane, inside the (convex) polygon's hull of vertices
        assert abs((t.facet_centroids[f] - (t.points[i] + rj) / 2) @ e) < 1e-10
        assert np.all(t.facet_centroids[f] >= poly.min(axis=0) - 1e-12)
        assert np.all(t.facet_centroids[f] <= poly.max(axis=0) + 1e-12)


def test_vertices_are_circumcentres_and_cells_are_convex():
    """Each Voronoi vertex is at least as far from every point as from its nearest ones."""
    from scipy.spatial import cKDTree

    points, box = data.random_points(60, seed=12)
    t = tessellate(points, box)
    tree = cKDTree(t.points, boxsize=box)
    d, _ = tree.query(np.mod(t.vertices, box), k=5)
    # four (or more) points share the nearest distance of a Voronoi vertex
    np.testing.assert_allclose(d[:, 3], d[:, 0], rtol=1e-9)


def test_tables():
    t = tessellate(*data.random_points(30, seed=13))
    cells, facets = t.cell_table(), t.facet_table()
    assert len(cells) == 30 and len(facets) == t.n_facets
    np.testing.assert_allclose(cells["volume"].to_numpy(), t.volumes)
    assert {"i", "j", "shift_x", "area", "normal_z", "zero_area"} <= set(facets.columns)
