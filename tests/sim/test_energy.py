"""Energy and forces of the model against the paper's C++ code and finite differences."""

from pathlib import Path

import numpy as np
import pytest

from hitgeom import data
from hitgeom.sim import energy_and_forces

DATA = Path(__file__).parents[1] / "data" / "reference_3dvertvor"


@pytest.mark.parametrize("case", [1, 2, 3, 5])
def test_matches_3dvertvor(case):
    d = np.load(DATA / f"case{case}.npz")
    e, f = energy_and_forces(d["positions"], d["types"], float(d["box_L"]), s0=float(d["s0"]),
                             sigma=float(d["sigma"]), kv=float(d["kv"]))
    assert e == pytest.approx(float(d["energy"]), rel=1e-9)
    np.testing.assert_allclose(f, d["forces"], rtol=0, atol=1e-9 * np.abs(d["forces"]).max())


def test_forces_are_minus_gradient_of_energy():
    points, box = data.random_points(48, seed=21)
    types = np.arange(48) % 2
    kw = dict(s0=5.4, sigma=0.7, kv=1.3)
    _, f = energy_and_forces(points, types, box, **kw)
    h = 1e-6
    rng = np.random.default_rng(0)
    for k, dim in zip(rng.integers(0, 48, 20), rng.integers(0, 3, 20)):
        p, m = points.copy(), points.copy()
        p[k, dim] += h
        m[k, dim] -= h
        fd = -(energy_and_forces(p, types, box, **kw)[0] - energy_and_forces(m, types, box, **kw)[0]) / (2 * h)
        assert f[k, dim] == pytest.approx(fd, abs=1e-6 * np.abs(f).max())


def test_sigma_counts_once_per_heterotypic_facet():
    """The energy grows by exactly sigma times the heterotypic area."""
    from hitgeom.geometry import tessellate

    points, box = data.random_points(40, seed=3)
    types = np.arange(40) % 2
    e0, _ = energy_and_forces(points, types, box, s0=5.5, sigma=0.0)
    e1, _ = energy_and_forces(points, types, box, s0=5.5, sigma=2.0)
    t = tessellate(points, box)
    het = types[t.facet_pairs[:, 0]] != types[t.facet_pairs[:, 1]]
    assert e1 - e0 == pytest.approx(2.0 * t.facet_areas[het].sum(), rel=1e-12)


def test_bcc_is_a_zero_force_state():
    points, box = data.bcc(3)
    e, f = energy_and_forces(points, np.arange(len(points)) % 2, box, s0=5.3147)
    assert np.abs(f).max() < 1e-10
    assert e / len(points) < 1e-7  # s_bcc = 5.314740 vs 5.3147


@pytest.mark.parametrize("types,match", [([0, 1], "one entry per cell"), (np.full(16, 2), "0 or 1"),
                                         (np.full(16, 0.5), "integers")])
def test_bad_types(types, match):
    points, box = data.bcc(2)
    with pytest.raises(ValueError, match=match):
        energy_and_forces(points, types, box, s0=5.4)


def test_tension_on_chosen_facets_and_its_forces():
    """``tensed=`` puts sigma on the facets it picks (here those of cell 0), the default being the
    heterotypic ones; the per-cell energies sum to the untensed energy; forces are minus the
    gradient of that energy."""
    from hitgeom.geometry import tessellate
    from hitgeom.sim import VoronoiObjective, cell_energies, energy_of, heterotypic

    points, box = data.random_points(40, seed=5)
    types = np.arange(40) % 2

    def of_cell0(t):
        return (t.facet_pairs == 0).any(axis=1)

    t = tessellate(points, box)
    e0, _ = energy_of(t, types, s0=5.5, kv=1.2)
    e1, w = energy_of(t, types, s0=5.5, sigma=1.5, kv=1.2, tensed=of_cell0)
    assert e0 == pytest.approx(cell_energies(t, s0=5.5, kv=1.2).sum(), rel=1e-12)
    assert e1 - e0 == pytest.approx(1.5 * t.areas[0], rel=1e-12)
    assert energy_of(t, types, s0=5.5, sigma=1.5, tensed=lambda tt: heterotypic(tt, types))[0] == \
        energy_of(t, types, s0=5.5, sigma=1.5)[0]
    np.testing.assert_array_equal(w[2] > 0, of_cell0(t))
    obj = VoronoiObjective(types, box, s0=5.5, sigma=1.5, kv=1.2, kinetic=False, tensed=of_cell0)
    _, f = obj(points)
    h = 1e-6
    for k, dim in [(0, 0), (0, 2), (int(t.facet_pairs[of_cell0(t)][0].max()), 1), (7, 1)]:
        p, m = points.copy(), points.copy()
        p[k, dim] += h
        m[k, dim] -= h
        fd = -(obj(p)[0] - obj(m)[0]) / (2 * h)
        assert f[k, dim] == pytest.approx(fd, abs=1e-6 * np.abs(f).max())
    with pytest.raises(ValueError, match="one bool per facet"):
        energy_of(t, types, s0=5.5, sigma=1.0, tensed=lambda tt: np.ones(3, bool))
