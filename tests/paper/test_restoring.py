"""Restoring forces: Hookean and cusp-like minima of exact lattices, read the paper's way."""

import numpy as np
import pandas as pd
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate
from hitgeom.paper.restoring import epsilon_scaling, restoring_forces
from hitgeom.sim.energy import energy_and_forces

EPS = np.geomspace(1e-6, 1e-2, 5)


def _prisms():
    p, box = data.hexagonal_prisms((3, 2, 4))
    return p, (p[:, 2] >= box[2] / 2).astype(int), box, float(tessellate(p, box).shape_indices.mean())


def test_prisms_without_tension_are_hookean():
    p, t, box, s_lattice = _prisms()
    fr = restoring_forces(p, t, box, s0=s_lattice, sigma=0.0, n_cells=2, epsilons=EPS)
    sc = epsilon_scaling(fr)
    assert (sc["kind"] == "hookean").all()
    assert sc["slope"].to_numpy() == pytest.approx(1.0, abs=0.05)


def test_prisms_with_tension_are_cusp_like_with_a_force_linear_in_sigma():
    """A parallel push opens new heterotypic facets with areas linear in epsilon (the paper's
    hexagonal-prism argument): the restoring force is constant, and proportional to sigma."""
    p, t, box, s_lattice = _prisms()
    f = {}
    for sigma in (0.5, 1.0):
        fr = restoring_forces(p, t, box, s0=s_lattice, sigma=sigma, cells=[29], epsilons=EPS, seed=1)
        sc = epsilon_scaling(fr).iloc[0]
        assert sc["kind"] == "cusp" and abs(sc["slope"]) < 0.05
        f[sigma] = sc["force_small"]
    assert f[1.0] == pytest.approx(2.0 * f[0.5], rel=1e-3)


def test_stiffness_equals_the_energy_curvature():
    p, box = data.bcc(3)
    t = (p[:, 2] >= box[2] / 2).astype(int)
    d = np.array([0.6, 0.8, 0.0])  # in the (001) interface plane
    fr = restoring_forces(p, t, box, s0=5.3147, sigma=0.3, cells=[27], directions=[d], epsilons=[1e-4])
    e = []
    for s in (-1.0, 0.0, 1.0):
        q = p.copy()
        q[27] += s * 1e-4 * d
        e.append(energy_and_forces(q, t, box, s0=5.3147, sigma=0.3)[0])
    k_energy = (e[0] + e[2] - 2 * e[1]) / 1e-8
    assert fr["force"].iloc[0] / 1e-4 == pytest.approx(k_energy, rel=1e-3)


def test_epsilon_scaling_on_synthetic_forces():
    e = np.geomspace(1e-6, 1e-2, 9)
    rows = [pd.DataFrame({"cell": 0, "epsilon": e, "force": 3.0 * e}),
            pd.DataFrame({"cell": 1, "epsilon": e, "force": 0.2 + 0 * e}),
            pd.DataFrame({"cell": 2, "epsilon": e, "force": -0.1 + 0 * e})]
    sc = epsilon_scaling(pd.concat(rows)).set_index("cell")
    assert sc.loc[0, "kind"] == "hookean" and sc.loc[0, "stiffness"] == pytest.approx(3.0)
    assert sc.loc[1, "kind"] == "cusp" and sc.loc[1, "force_small"] == pytest.approx(0.2)
    assert sc.loc[2, "kind"] == "unstable"
