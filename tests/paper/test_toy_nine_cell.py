"""The supplement's 2D nine-cell calculation: exact clipped Voronoi energies against an
independent engine (scipy's Qhull) and the paper's linear (cusp) coefficient gamma0 (sqrt 2 - 1)."""

import math

import numpy as np
import pytest
from scipy.spatial import Voronoi

from hitgeom.paper.toy.nine_cell import nine_cell_energy, paper_expansion, voronoi_cells_in_box


def _qhull(eps, gamma0, kA=1.0):
    """The same energy from scipy's Voronoi of a large lattice, the nine cells in its middle."""
    xs, ys = np.meshgrid(np.arange(-2.5, 5.6), np.arange(-2.5, 5.6))
    pts = np.stack([xs.ravel(), ys.ravel()], 1)
    block = [i for i, p in enumerate(pts) if 0 < p[0] < 3 and 0 < p[1] < 3]
    c = [i for i in block if np.allclose(pts[i], (1.5, 1.5))][0]
    pts[c, 0] += eps
    v = Voronoi(pts)
    e = 0.0
    for i in block:
        P = v.vertices[v.regions[v.point_region[i]]]
        P = P[np.argsort(np.arctan2(*(P - P.mean(0)).T[::-1]))]
        a = 0.5 * abs(np.dot(P[:, 0], np.roll(P[:, 1], -1)) - np.dot(P[:, 1], np.roll(P[:, 0], -1)))
        e += kA * (a - 1) ** 2 + (np.linalg.norm(np.roll(P, -1, 0) - P, axis=1).sum() - 4) ** 2
    het = sum(np.linalg.norm(v.vertices[rv[0]] - v.vertices[rv[1]]) for (i, j), rv in zip(v.ridge_points, v.ridge_vertices)
              if i in block and j in block and (pts[i, 1] > 2) != (pts[j, 1] > 2))
    return e + gamma0 * het


@pytest.mark.parametrize("eps", [1e-3, 1e-2, 0.1])
def test_energies_agree_with_an_independent_voronoi_engine(eps):
    assert nine_cell_energy(eps, 1.5)["energy"] == pytest.approx(_qhull(eps, 1.5), abs=1e-12)


def test_ground_state_and_the_cusp_coefficient_of_the_paper():
    for g in (0.5, 1.0, 3.0):
        r0 = nine_cell_energy(0.0, g)
        assert r0["energy"] == pytest.approx(3 * g, abs=1e-12) and r0["shape_energy"] == pytest.approx(0, abs=1e-24)
        eps = 1e-7
        slope = (nine_cell_energy(eps, g)["energy"] - 3 * g) / eps
        assert slope == pytest.approx(g * (math.sqrt(2) - 1), rel=1e-5)  # linear: a cusp
        # symmetric: pushed either way along the cable, the energy rises
        assert nine_cell_energy(-eps, g)["energy"] == pytest.approx(nine_cell_energy(eps, g)["energy"], rel=1e-12)
        assert (paper_expansion(eps, g) - 3 * g) / eps == pytest.approx(slope, rel=1e-5)


def test_area_term_is_half_kA_eps_squared_as_by_hand():
    """The bisectors with the left and right neighbours move by eps/2: those two cells change
    area by +-eps/2, the rest to higher order, so sum kA (a - 1)^2 = kA eps^2 / 2."""
    eps = 1e-4
    d = nine_cell_energy(eps, 0.0, kA=3.0)["shape_energy"] - nine_cell_energy(eps, 0.0, kA=0.0)["shape_energy"]
    assert d == pytest.approx(3.0 * eps**2 / 2, rel=1e-3)


def test_clipped_cells_tile_the_box():
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 3, (9, 2))
    cells = voronoi_cells_in_box(pts, 3.0)
    area = sum(0.5 * abs(np.dot(P[:, 0], np.roll(P[:, 1], -1)) - np.dot(P[:, 1], np.roll(P[:, 0], -1))) for P, _ in cells)
    assert area == pytest.approx(9.0, rel=1e-12)
    with pytest.raises(ValueError, match="direction"):
        nine_cell_energy(0.1, 1.0, direction="diagonal")
