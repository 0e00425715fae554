"""Minimisers: convergence to a stated force tolerance, lattices, and the rigidity transition."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.sim import energy_and_forces, lattice, minimize


@pytest.mark.parametrize("method", ["fire", pytest.param("cg", marks=pytest.mark.slow),
                                    pytest.param("lbfgs", marks=pytest.mark.slow)])
def test_fluid_minimises_to_zero_energy(method):
    """Above the rigidity transition (s0 = 5.8) a random packing relaxes to zero energy."""
    points, box = data.random_points(64, seed=2)
    res = minimize(points, np.zeros(64, int), box, s0=5.8, method=method, ftol=1e-9, max_iter=20000)
    assert res.converged, res.message
    assert res.max_force <= 1e-9
    assert res.energy_per_cell < 1e-12
    e, f = energy_and_forces(res.points, np.zeros(64, int), box, s0=5.8)
    assert np.abs(f).max() == pytest.approx(res.max_force, abs=1e-12)


def test_kinetic_and_fresh_triangulations_minimise_alike():
    """The minimiser keeps and repairs the triangulation between evaluations by default; away
    from degenerate vertices that is the same path as fresh builds (measured: energies equal to
    1e-14, points to 7e-12 after 200 FIRE iterations)."""
    points, box = data.random_points(64, seed=3)
    types = np.arange(64) % 2
    a = minimize(points, types, box, s0=5.6, sigma=0.5, max_iter=200, kinetic=False)
    b = minimize(points, types, box, s0=5.6, sigma=0.5, max_iter=200)
    assert b.n_evaluations == a.n_evaluations
    assert b.energy == pytest.approx(a.energy, rel=1e-10)
    np.testing.assert_allclose(b.points, a.points, atol=1e-8)


def test_bcc_is_already_minimal():
    points, box = data.bcc(3)
    res = minimize(points, np.zeros(len(points), int), box, s0=5.3147, ftol=1e-9)
    assert res.converged and res.n_evaluations == 1


@pytest.mark.parametrize("kind,n", [("fcc", 108), ("hexagonal_prisms", 96),
                                    pytest.param("hcp", 96, marks=pytest.mark.slow)])
def test_degenerate_lattices_minimise_without_error(kind, n):
    points, box = lattice(kind, n)
    types = np.arange(n) % 2
    res = minimize(points, types, box, s0=5.5, sigma=0.5, method="fire", ftol=1e-6, max_iter=400)
    assert np.isfinite(res.energy)
    assert res.message  # converged or said why not


def test_unsuitable_input():
    points, box = data.random_points(8, seed=0)
    with pytest.raises(ValueError, match="method must be"):
        minimize(points, np.zeros(8, int), box, s0=5.5, method="newton")
    with pytest.raises(ValueError, match="ftol"):
        minimize(points, np.zeros(8, int), box, s0=5.5, ftol=0)


# energy per cell of minimised random states; the paper's own code (CG to max |F| 1e-9) gives
# 0.14 / 0.033 / 0.006 at s0 = 5.0 / 5.2 / 5.3 with <s> = 5.37-5.38, small but non-zero energy
# at 5.40 and zero energy with <s> = s0 from 5.45 up
RIGIDITY = [(5.0, 0.12, 0.17), (5.2, 0.028, 0.038), (5.3, 0.004, 0.008), (5.4, 1e-7, 1e-3),
            (5.45, 0.0, 1e-12), (5.6, 0.0, 1e-12)]


@pytest.mark.slow
@pytest.mark.parametrize("s0,lo,hi,n,seeds", [(*r, 64, (1, 2)) for r in RIGIDITY]
                         + [(*r, 216, (1,)) for r in RIGIDITY if r[0] in (5.3, 5.45)])
def test_rigidity_transition(s0, lo, hi, n, seeds):
    """Minimised random states (max |F| <= 1e-9) are frustrated below s0* ~ 5.41 and reach
    the target shape above it; at N = 216 on the two sides of the transition."""
    from hitgeom.geometry import tessellate

    for seed in seeds:
        points, box = data.random_points(n, seed=seed)
        res = minimize(points, np.zeros(n, int), box, s0=s0, method="lbfgs", ftol=1e-9, max_iter=50000)
        assert res.converged, res.message
        assert lo <= res.energy_per_cell <= hi
        s = tessellate(res.points, box).shape_indices.mean()
        if s0 <= 5.3:
            assert 5.36 <= s <= 5.39
        if s0 >= 5.45:
            assert s == pytest.approx(s0, abs=1e-6)


def test_steepest_descent_follows_the_gradient_exactly():
    """On E = |x|^2 each step multiplies x by 1 - 2 dt: it stops at the first k with
    2 |1 - 2 dt|^k max|x0| <= ftol, and the trace sees every step."""
    from hitgeom.sim import steepest_descent

    x0, dt, ftol = np.array([1.0, -2.0]), 0.05, 1e-6
    seen = []
    res = steepest_descent(lambda x: (float(x @ x), -2 * x), x0, dt=dt, ftol=ftol,
                           callback=lambda k, e, f: seen.append(k))
    k = int(np.ceil(np.log(ftol / (2 * 2.0)) / np.log(1 - 2 * dt)))
    assert res.converged and res.n_iterations == k and seen == list(range(k + 1))
    np.testing.assert_allclose(res.x, x0 * (1 - 2 * dt) ** k, rtol=1e-12)
    with pytest.raises(ValueError, match="dt must be positive"):
        steepest_descent(lambda x: (0.0, x), x0, dt=0.0)


def test_steepest_descent_is_the_papers_minimiser():
    """minimize(method="steepest") steps the Voronoi forces: one step of dt moves every point
    by dt F."""
    points, box = data.random_points(64, seed=5)
    types = np.arange(64) % 2
    _, f = energy_and_forces(points, types, box, s0=5.5, sigma=0.3)
    res = minimize(points, types, box, s0=5.5, sigma=0.3, method="steepest", dt=0.001, max_iter=1)
    d = res.points - points
    d -= box * np.round(d / box)
    np.testing.assert_allclose(d, 0.001 * f, atol=1e-12)
    assert res.n_evaluations == 2 and not res.converged


def test_fixed_topology_finds_a_smooth_minimum_and_says_so():
    """A perturbed BCC solid (s0 = 5.0 < 5.31) has a smooth minimum, the lattice: one round at
    fixed topology reaches it to 1e-9, and its triangulation is Delaunay there."""
    points, box = data.bcc(4)
    rng = np.random.default_rng(0)
    q = np.mod(points + 0.02 * rng.normal(size=points.shape), box)
    res = minimize(q, np.zeros(len(q), int), box, s0=5.0, method="fixed-topology", ftol=1e-9, max_iter=2000)
    assert res.converged and res.max_force <= 1e-9, res.message
    assert len(res.rounds) == 1 and res.rounds[0]["violations"] == 0 and "Delaunay" in res.message
    d = res.points - points
    d -= box * np.round(d / box)
    np.testing.assert_allclose(d - d.mean(axis=0), 0.0, atol=1e-8)
    with pytest.raises(ValueError, match="max_rounds"):
        minimize(q, np.zeros(len(q), int), box, s0=5.0, method="fixed-topology", max_rounds=0)
