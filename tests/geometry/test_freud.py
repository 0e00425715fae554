"""Geometry against an independent engine: freud's Voronoi (voro++ inside, single precision)."""

import numpy as np
import pytest

freud = pytest.importorskip("freud")

from hitgeom import data  # noqa: E402
from hitgeom.geometry import tessellate  # noqa: E402



def freud_voronoi(points, box):
    """freud's Voronoi, with its neighbour list turned into symmetric per-pair facet areas.

    freud 3.4 occasionally lists a facet from one side only (seen at N = 4096, seed 4096: cells
    359 and 2199 share a facet of area 0.057 that only cell 2199's list holds), so per-pair
    areas take the larger of the two directions.
    """
    from scipy.sparse import coo_array

    n = len(points)
    fbox = freud.box.Box(*box)
    v = freud.locality.Voronoi()
    v.compute((fbox, points - box / 2))
    nl = v.nlist
    qi, pj, w = (np.asarray(a) for a in (nl.query_point_indices, nl.point_indices, nl.weights))
    m = coo_array((w.astype(float), (qi, pj)), shape=(n, n)).tocsr()
    return v, m.maximum(m.T).tocsr()


def our_pairs(t):
    from scipy.sparse import coo_array

    n = t.n_cells
    i, j = t.facet_pairs[:, 0], t.facet_pairs[:, 1]
    m = coo_array((t.facet_areas, (i, j)), shape=(n, n)).tocsr()
    # a self-facet (i == i) bounds cell i twice (once from each side)
    return (m + m.T).tocsr()


@pytest.mark.parametrize("method", ["auto", "qhull"])
@pytest.mark.parametrize("n", [64, 512, pytest.param(4096, marks=pytest.mark.slow)])
def test_random_points_match_freud(n, method):
    points, box = data.random_points(n, seed=n)
    t = tessellate(points, box, method=method)
    v, theirs = freud_voronoi(points, box)
    ours = our_pairs(t)
    np.testing.assert_allclose(t.volumes, v.volumes, rtol=1e-5)
    np.testing.assert_allclose(t.areas, np.asarray(ours.sum(axis=1)).ravel(), rtol=1e-12)
    np.testing.assert_allclose(t.areas, np.asarray(theirs.sum(axis=1)).ravel(), rtol=1e-5)
    diff = abs(ours - theirs)
    assert diff.max() < 1e-5 * max(1.0, ours.max())
    # neighbour sets, for facets clearly above freud's precision (it drops facets below ~1e-5)
    big = lambda m: {(int(a), int(b)) for a, b in zip(*m.nonzero()) if m[a, b] > 1e-4}  # noqa: E731
    assert big(ours) == big(theirs)
    # and our neighbour lists say the same
    nb = {(int(i), int(j)) for i in range(n) for j in t.neighbors(i)}
    assert big(ours) <= nb


def test_anisotropic_box_matches_freud():
    points, box = data.random_points(300, seed=7, box=(4.0, 6.0, 12.5))
    t = tessellate(points, box)
    v, theirs = freud_voronoi(points, box)
    np.testing.assert_allclose(t.volumes, v.volumes, rtol=1e-5)
    np.testing.assert_allclose(t.areas, np.asarray(theirs.sum(axis=1)).ravel(), rtol=1e-5)


def _polytope_moments(verts):
    """Centroid and gyration tensor of a convex polytope from its vertices (scipy's hull)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(verts)
    c0 = verts.mean(axis=0)
    vol = 0.0
    m1 = np.zeros(3)
    m2 = np.zeros((3, 3))
    for tri in hull.simplices:
        v = np.vstack([c0, verts[tri]])
        vt = abs(np.linalg.det(v[1:] - v[0])) / 6.0
        s = v.sum(axis=0)
        vol += vt
        m1 += vt * s / 4.0
        m2 += vt / 20.0 * (v.T @ v + np.outer(s, s))
    c = m1 / vol
    return c, m2 / vol - np.outer(c, c)


def test_centroids_and_gyration_match_freud_polytopes():
    n = 64
    points, box = data.random_points(n, seed=3)
    t = tessellate(points, box)
    v, _ = freud_voronoi(points, box)
    for i, poly in enumerate(v.polytopes):
        verts = np.asarray(poly, dtype=float) + box / 2
        # freud returns each polytope around its point's image in the centred box
        shift = box * np.round((points[i] - verts.mean(axis=0)) / box)
        c, g = _polytope_moments(verts + shift)
        np.testing.assert_allclose(t.centroids[i], c, atol=2e-5)
        np.testing.assert_allclose(t.gyration_tensors[i], g, atol=2e-5)
