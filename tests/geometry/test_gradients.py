"""Every analytic gradient against central finite differences of a fresh tessellation."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate

from .helpers import facet_dict

H = 1e-6


def _fd(points, box, k, d):
    """Central differences of volumes, surfaces and facet areas (keyed) for coordinate (k, d)."""
    out = []
    for sign in (+1, -1):
        q = points.copy()
        q[k, d] += sign * H
        t = tessellate(q, box)
        out.append((t.volumes, t.areas, facet_dict(t)))
    (vp, sp, fp), (vm, sm, fm) = out
    if set(fp) != set(fm):
        return None  # the perturbation changed the topology: no derivative to compare
    dv = (vp - vm) / (2 * H)
    ds = (sp - sm) / (2 * H)
    df = {key: (fp[key] - fm[key]) / (2 * H) for key in fp}
    return dv, ds, df


def _check(points, box, coords, rtol=1e-6):
    t = tessellate(points, box, gradients=True)
    gv = t.volume_gradient.to_dense()  # (N, N, 3)
    gs = t.area_gradient.to_dense()
    gf = t.facet_area_gradient.to_dense()  # (F, N, 3)
    keys = list(facet_dict(t))
    scale_v = np.abs(gv).max()
    scale_s = np.abs(gs).max()
    scale_f = np.abs(gf).max()
    checked = 0
    for k, d in coords:
        fd = _fd(points, box, k, d)
        if fd is None:
            continue
        dv, ds, df = fd
        np.testing.assert_allclose(gv[:, k, d], dv, rtol=0, atol=rtol * scale_v)
        np.testing.assert_allclose(gs[:, k, d], ds, rtol=0, atol=rtol * scale_s)
        want = np.array([df[key] for key in keys])
        np.testing.assert_allclose(gf[:, k, d], want, rtol=0, atol=rtol * scale_f)
        checked += 1
    assert checked >= 0.9 * len(coords)
    return t


@pytest.mark.slow
def test_random_small_box_all_coordinates():
    """N = 64 in the reference's small box (L = 4): every coordinate of every point."""
    points, box = data.random_points(64, seed=1)
    coords = [(k, d) for k in range(64) for d in range(3)]
    _check(points, box, coords)


@pytest.mark.parametrize("seed", [2, 3])
def test_random_larger_and_anisotropic(seed):
    points, box = data.random_points(200, seed=seed, box=(5.0, 6.0, 200 / 30.0))
    rng = np.random.default_rng(seed)
    coords = [(int(k), int(d)) for k, d in zip(rng.integers(0, 200, 25), rng.integers(0, 3, 25))]
    _check(points, box, coords)


def test_tiny_periodic_system():
    """N = 3: cells touch their own images; images fold onto their originals."""
    rng = np.random.default_rng(4)
    points = rng.uniform(0, 3 ** (1 / 3), (3, 3))
    coords = [(k, d) for k in range(3) for d in range(3)]
    _check(points, 3 ** (1 / 3), coords)


def test_jacobian_identities():
    """Translation invariance: each row's gradients sum to zero over the points."""
    points, box = data.random_points(100, seed=5)
    t = tessellate(points, box, gradients=True)
    for g in (t.volume_gradient, t.area_gradient, t.facet_area_gradient):
        total = np.zeros((g.shape[0], 3))
        np.add.at(total, g.rows, g.values)
        assert np.abs(total).max() < 1e-10 * np.abs(g.values).max()


def test_contraction_matches_sparse_sums():
    points, box = data.random_points(80, seed=6)
    t = tessellate(points, box, gradients=True)
    rng = np.random.default_rng(0)
    wv, ws, wf = rng.normal(size=80), rng.normal(size=80), rng.normal(size=t.n_facets)
    g = t.gradient(wv, ws, wf)
    want = (t.volume_gradient.weighted_sum(wv) + t.area_gradient.weighted_sum(ws)
            + t.facet_area_gradient.weighted_sum(wf))
    np.testing.assert_allclose(g, want, rtol=0, atol=1e-12 * np.abs(want).max())
    csr = t.facet_area_gradient.to_scipy()
    np.testing.assert_allclose((csr.T @ wf).reshape(-1, 3), t.facet_area_gradient.weighted_sum(wf), atol=1e-12)


def test_energy_descends_along_force():
    """A step along F = -dE/dr lowers the Voronoi energy to first order."""
    points, box = data.random_points(64, seed=8)
    types = np.arange(64) % 2
    s0, sigma = 5.4, 1.0

    def energy(p):
        t = tessellate(p, box, gradients=True)
        het = types[t.facet_pairs[:, 0]] != types[t.facet_pairs[:, 1]]
        e = np.sum((t.volumes - 1) ** 2 + (t.areas - s0) ** 2) + sigma * t.facet_areas[het].sum()
        return e, -t.gradient(2 * (t.volumes - 1), 2 * (t.areas - s0), sigma * het)

    e0, f = energy(points)
    eps = 1e-7
    e1, _ = energy(points + eps * f)
    assert e1 - e0 == pytest.approx(-eps * np.sum(f * f), rel=1e-4)


def test_lattice_gradients():
    """BCC (generic: four cells per vertex) has vanishing forces by symmetry. Lattices with 5+
    cospherical points are points where the energy is not differentiable: the gradients are
    finite and translation invariant, but depend on how the triangulation split the cluster."""
    w = lambda t: (np.ones(t.n_cells), np.ones(t.n_cells), np.ones(t.n_facets))  # noqa: E731
    t = tessellate(*data.bcc(2), gradients=True)
    assert np.abs(t.gradient(*w(t))).max() < 1e-10
    for make, n in [(data.simple_cubic, 3), (data.fcc, 2), (data.hexagonal_prisms, (2, 1, 2))]:
        t = tessellate(*make(n), gradients=True)
        g = t.gradient(*w(t))
        assert np.isfinite(g).all()
        assert np.abs(g.sum(axis=0)).max() < 1e-9
