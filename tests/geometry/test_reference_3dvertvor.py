"""Geometry against the paper's own model code (3DVertVor): volumes, areas, faces, facets."""

from pathlib import Path

import numpy as np
import pytest

from hitgeom.geometry import tessellate

DATA = Path(__file__).parents[1] / "data" / "reference_3dvertvor"
CASES = [1, 2, 3, 5]


def load(case):
    return dict(np.load(DATA / f"case{case}.npz"))


@pytest.mark.parametrize("method", ["auto", "qhull"])
@pytest.mark.parametrize("case", CASES)
def test_cells_match(case, method):
    d = load(case)
    t = tessellate(d["positions"], float(d["box_L"]), method=method)
    np.testing.assert_allclose(t.volumes, d["volumes"], rtol=1e-9, atol=0)
    np.testing.assert_allclose(t.areas, d["areas"], rtol=1e-9, atol=0)
    np.testing.assert_array_equal(t.n_faces, d["nfaces"])


@pytest.mark.parametrize("method", ["auto", "qhull"])
@pytest.mark.parametrize("case", CASES)
def test_facets_match_with_shifts(case, method):
    """Every facet, keyed by (i, j, periodic shift), including those that do not join nearest
    periodic images (two in the L = 4 cases)."""
    d = load(case)
    L = float(d["box_L"])
    p = d["positions"]
    t = tessellate(p, L, method=method)
    # the reference shifts refer to the unwrapped input positions; ours to wrapped ones
    wrap_shift = np.floor(p / L).astype(int)
    ref = {}
    for (i, j), s, a in zip(d["facet_cells"], d["facet_shift"], d["facet_area"]):
        key = (int(i), int(j), tuple(int(v) for v in s + wrap_shift[j] - wrap_shift[i]))
        ref[key] = float(a)
    ours = {
        (int(i), int(j), tuple(int(v) for v in s)): float(a)
        for (i, j), s, a in zip(t.facet_pairs, t.facet_shifts, t.facet_areas)
    }
    assert set(ours) == set(ref)
    diff = max(abs(ours[k] - ref[k]) / max(ref[k], 1e-3) for k in ref)
    assert diff < 1e-9
    # the facets that do not join minimum images are there
    pi, pj = t.facet_pairs[:, 0], t.facet_pairs[:, 1]
    sep = p[pj] % L + L * t.facet_shifts - p[pi] % L
    not_min = np.any(np.abs(sep) > L / 2, axis=1)
    expected = 2 if case in (1, 2, 3) else 0
    assert int(not_min.sum()) >= expected


@pytest.mark.parametrize("case", CASES)
def test_energy_and_forces_match(case):
    """The paper's energy and its analytic forces, assembled from our sparse gradients."""
    d = load(case)
    t = tessellate(d["positions"], float(d["box_L"]), gradients=True)
    types = d["types"]
    kv, s0, sigma = float(d["kv"]), float(d["s0"]), float(d["sigma"])
    het = types[t.facet_pairs[:, 0]] != types[t.facet_pairs[:, 1]]
    energy = np.sum(kv * (t.volumes - 1) ** 2 + (t.areas - s0) ** 2) + sigma * t.facet_areas[het].sum()
    forces = -t.gradient(2 * kv * (t.volumes - 1), 2 * (t.areas - s0), sigma * het)
    assert energy == pytest.approx(float(d["energy"]), rel=1e-9)
    scale = np.abs(d["forces"]).max()
    np.testing.assert_allclose(forces, d["forces"], rtol=0, atol=1e-9 * scale)
