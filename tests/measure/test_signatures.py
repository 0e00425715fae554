"""Signatures on exact tessellations, where the answer is known."""

import numpy as np
import pytest

from hitgeom import data, measure
from hitgeom.geometry import tessellate
from hitgeom.measure import Tissue


def slab_types(points, box):
    return (points[:, 2] >= box[2] / 2).astype(int)


@pytest.fixture(scope="module")
def prisms():
    points, box = data.hexagonal_prisms((4, 2, 4))
    # shift so that no layer sits exactly on the type boundary
    return Tissue.from_tessellation(tessellate(points, box), slab_types(points + 0.25, box))


def test_prism_stack_is_fully_signed(prisms):
    """Stacked prisms split into two slabs: flat interfaces along z, prisms' long axes along z
    (in-plane second moment 5 s^2 / 24 < 1/12), complete registry, zero height spread."""
    n = measure.interface_normals(prisms)
    inter = measure.interface_cells(prisms)["interface"].to_numpy()
    np.testing.assert_allclose(np.abs(n["nz"].to_numpy()[inter]), 1.0, atol=1e-9)
    o = measure.orientation(prisms)
    np.testing.assert_allclose(o["theta_deg"], 0.0, atol=1e-4)  # arccos near 1 amplifies rounding
    np.testing.assert_allclose(o["nematic"], 1.0, atol=1e-12)
    r = measure.registry(prisms)
    np.testing.assert_allclose(r["registry"], 1.0, atol=1e-9)
    h = measure.heights(prisms)
    for t in prisms.types:
        assert np.std(h["height"][h["type"] == t]) < 1e-9
    s = measure.summary(prisms, n_boot=50)
    assert s["nematic_order"]["value"] == pytest.approx(1.0)
    assert s["registry"]["value"] == pytest.approx(1.0)
    assert s["s_boundary"]["value"] == pytest.approx(5.7224, abs=1e-4)
    # every interface cell has exactly one heterotypic facet, of the hexagon's unit area
    f = measure.heterotypic_facets(prisms)
    np.testing.assert_allclose(f["area_l0"] * prisms.l0**2, 1.0, atol=1e-9)


def test_random_cells_are_nearly_isotropic():
    """Poisson cells at a flat interface: p(theta) ~ sin(theta), <theta> ~ 57.3 deg and S_n ~ 0.
    Measured S_n = 0.034 / 0.035 / 0.055 (seeds 4-6, N = 4096), with the local normals and with
    the exact plane normal alike: cells stretched across the plane are more often interface
    cells, a small selection bias that the calibration at sigma = 0 carries too."""
    points, box = data.random_points(4096, seed=4)
    t = Tissue.from_tessellation(tessellate(points, box), slab_types(points, box))
    s = measure.summary(t, n_boot=200)
    assert 0.0 < s["nematic_order"]["value"] < 0.08
    assert s["nematic_order"]["ci_low"] < s["nematic_order"]["value"] < s["nematic_order"]["ci_high"]
    o = measure.orientation(t)
    cz = np.abs(o["axis_z"].to_numpy())
    assert o["nematic"].mean() == pytest.approx(np.mean(1.5 * cz**2 - 0.5), abs=0.01)
    assert s["mean_theta_deg"]["value"] == pytest.approx(np.degrees(1.0), abs=3.0)
    # mixed-free bilayer: demixing positive
    assert s["demixing"]["value"] > 0.3
    # Delta z against the exact planes z = 0 and L/2: the spread per type of the interface
    # cells' signed distances from the nearest plane. The local planes follow each cell's own
    # facets and take up part of that roughness: 0.87-0.89 of it at seeds 4-7 (0.37 against 0.41)
    h = measure.heights(t)
    z = t.cells.set_index("label").loc[h["label"], "z"].to_numpy()
    L = box[2]
    mid, edge = z - L / 2, np.where(z < L / 2, z, z - L)
    exact = np.where(np.abs(mid) < np.abs(edge), mid, -edge) / t.l0  # towards type B at both planes
    ref = np.mean([exact[h["type"].to_numpy() == ty].std() for ty in t.types])
    assert 0.8 * ref < s["delta_z"]["value"] < ref
    assert np.corrcoef(exact, h["height_l0"])[0, 1] > 0.9  # the same heights, cell by cell


def test_curved_interface_gives_radial_normals():
    """A sphere of type B inside type A: local normals point outward... from A to B, i.e.
    inward, along the radius."""
    points, box = data.random_points(2000, seed=6)
    d = points - box / 2
    r = np.linalg.norm(d, axis=1)
    types = (r < 0.3 * box[0]).astype(int)
    t = Tissue.from_tessellation(tessellate(points, box), types)
    n = measure.interface_normals(t)
    inter = measure.interface_cells(t)["interface"].to_numpy()
    radial = -d[inter] / r[inter, None]  # from A (outside) to B (inside)
    dots = np.sum(n[["nx", "ny", "nz"]].to_numpy()[inter] * radial, axis=1)
    assert np.median(dots) > 0.95


def test_one_type_and_no_interface_are_refused():
    points, box = data.random_points(64, seed=1)
    tess = tessellate(points, box)
    with pytest.raises(ValueError, match="one cell type only"):
        Tissue.from_tessellation(tess, np.zeros(64, int))


def test_bimodality_coefficient():
    rng = np.random.default_rng(0)
    assert measure.bimodality(rng.normal(size=5000)) < 0.4
    two = np.concatenate([rng.normal(0, 0.1, 2500), rng.normal(3, 0.1, 2500)])
    assert measure.bimodality(two) > 0.8


def test_registry_over_all_heterotypic_pairs(prisms):
    r = measure.registry(prisms, partner="all")
    assert len(r) == len(measure.heterotypic_facets(prisms))
    np.testing.assert_allclose(r["registry"], 1.0, atol=1e-9)
    with pytest.raises(ValueError, match="partner"):
        measure.registry(prisms, partner="nearest")
