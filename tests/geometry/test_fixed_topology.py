"""The geometry of one triangulation held fixed: the Voronoi cells at its reference, a smooth
continuation (volumes filling the box, analytic gradients) beyond it, and the Delaunay check."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import GeometryError, tessellate
from hitgeom.geometry.fixed_topology import FixedTopology
from hitgeom.sim.minimize import VoronoiObjective


@pytest.fixture(scope="module")
def poisson():
    points, box = data.random_points(64, seed=0)
    return points, box, (points[:, 2] > box[2] / 2).astype(int)


def moved_off_delaunay(ft, points, box):
    """A small random move of the points after which some faces of the kept triangulation are no
    longer Delaunay, but no tetrahedron is inverted."""
    for seed in range(50):
        q = points + 0.003 * np.random.default_rng(seed).normal(size=points.shape)
        if ft.violations(q) > 0:
            try:
                ft.tessellate(q)
            except GeometryError:
                continue
            return q
    raise AssertionError("no off-Delaunay move found")


def test_at_the_reference_it_is_the_voronoi_tessellation(poisson):
    points, box, _ = poisson
    ft = FixedTopology(points, box)
    a, b = ft.tessellate(points), tessellate(points, box)
    assert ft.violations(points) == 0
    np.testing.assert_allclose(a.volumes, b.volumes, atol=1e-12)
    np.testing.assert_allclose(a.areas, b.areas, atol=1e-12)
    np.testing.assert_allclose(np.sort(a.facet_areas), np.sort(b.facet_areas), atol=1e-12)
    shifted = ft.tessellate(points + box)  # periodic images of the same points: the same cells
    np.testing.assert_allclose(shifted.volumes, a.volumes, atol=1e-12)


def test_beyond_delaunay_a_smooth_continuation_with_exact_gradients(poisson):
    """Off the Delaunay region: the cells still fill the box, the energy differs from E (whose
    triangulation has flipped) and its analytic forces match central differences of it."""
    points, box, types = poisson
    ft = FixedTopology(points, box)
    q = moved_off_delaunay(ft, points, box)
    t = ft.tessellate(q)
    assert t.volumes.sum() == pytest.approx(np.prod(box), rel=1e-12)
    fixed = VoronoiObjective(types, box, s0=5.5, sigma=0.5, engine=ft)
    voronoi = VoronoiObjective(types, box, s0=5.5, sigma=0.5, kinetic=False)
    e, f = fixed(q)
    ev, fv = voronoi(q)
    assert abs(e - ev) > 1e-8 and np.abs(f - fv).max() > 1e-3
    h, worst = 1e-6, 0.0
    for i in range(0, 64, 7):
        for d in range(3):
            a, b = q.copy(), q.copy()
            a[i, d] += h
            b[i, d] -= h
            worst = max(worst, abs(-(fixed(a)[0] - fixed(b)[0]) / (2 * h) - f[i, d]))
    assert worst < 1e-6 * np.abs(f).max()


def test_a_move_that_inverts_a_tetrahedron_is_refused(poisson):
    points, box, _ = poisson
    ft = FixedTopology(points, box)
    q = points + 0.1 * np.random.default_rng(0).normal(size=points.shape)
    with pytest.raises(GeometryError, match="too far from the reference"):
        ft.tessellate(q)
    with pytest.raises(ValueError, match="shape"):
        ft.tessellate(points[:10])


def test_flattest_is_the_smallest_relative_volume(poisson):
    """min over the kept tetrahedra of 6 |V| / e^3 (e: the longest edge from the first vertex),
    recomputed here from the triangulation's arrays, at the reference and after a move."""
    points, box, _ = poisson
    ft = FixedTopology(points, box)
    tri = ft.triangulation

    def direct(q):
        x = ft._follow(q)
        P = x[tri.idx] + tri.shifts * box
        p0 = P[tri.S[:, 0]]
        d = P[tri.S[:, 1:]] - p0[:, None, :]
        six_v = np.abs(np.linalg.det(d))
        e = np.linalg.norm(d, axis=2).max(axis=1)
        return float(np.min(six_v / e**3))

    assert ft.flattest(points) == pytest.approx(direct(points), rel=1e-10)
    assert 0 < ft.flattest(points) < 1
    q = moved_off_delaunay(ft, points, box)
    assert ft.flattest(q) == pytest.approx(direct(q), rel=1e-10)

