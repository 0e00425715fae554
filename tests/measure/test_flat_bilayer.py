"""The paper's heights and registry (planes z = const) on tissues where the answer is known, and
against the local-plane definitions where the two must agree."""

import dataclasses

import numpy as np
import pytest

from hitgeom import data, measure
from hitgeom.geometry import tessellate
from hitgeom.measure import NotFlatBilayer, Tissue


def prism_types(points, box):
    return ((points[:, 2] + 0.25) >= box[2] / 2).astype(int)  # no layer on the type boundary


@pytest.fixture(scope="module")
def prisms():
    """Eight layers of unit prisms, four of each type: the interfaces are 4 l0 apart, so each
    cell's local plane (heterotypic facets within NORMAL_RADIUS = 2 l0) sees its own interface
    only. (With four layers, planes 2 l0 apart, the local plane point averages both interfaces
    and the local heights read +-0.237 for +-0.5.)"""
    points, box = data.hexagonal_prisms((4, 2, 8))
    return Tissue.from_tessellation(tessellate(points, box), prism_types(points, box))


def at_generators(tess, types):
    """A tissue whose cell centres are the Voronoi generators (known positions)."""
    t = Tissue.from_tessellation(tess, types)
    p = tess.points
    return dataclasses.replace(t, cells=t.cells.assign(x=p[:, 0], y=p[:, 1], z=p[:, 2]))


def test_prisms_in_perfect_registry(prisms):
    """Stacked prisms split into two slabs: planes at the layer bisectors z = 3.5 and 7.5, no tilt,
    registry 1 and Delta z 0, heights +-0.5 and equal to the local-plane ones."""
    planes = measure.bilayer_planes(prisms)
    np.testing.assert_allclose(planes["z"], [3.5, 7.5], atol=1e-12)
    assert list(planes["orientation"]) == [1, -1]  # B above z = 3.5, below z = 7.5
    np.testing.assert_allclose(planes[["rms_tilt_deg", "z_spread"]], 0.0, atol=1e-6)
    np.testing.assert_allclose(measure.registry_paper(prisms)["registry"], 1.0, atol=1e-12)
    np.testing.assert_allclose(measure.registry_paper(prisms, partner="all")["registry"], 1.0, atol=1e-12)
    assert measure.delta_z_paper(prisms) == pytest.approx(0.0, abs=1e-12)
    h, hl = measure.heights_paper(prisms), measure.heights(prisms)
    np.testing.assert_allclose(h["height"], hl["height"], atol=1e-12)
    np.testing.assert_allclose(np.abs(h["height"]), 0.5, atol=1e-12)
    s = measure.summary(prisms, n_boot=20)
    assert s["registry_paper"]["value"] == pytest.approx(1.0)
    assert s["delta_z_paper"]["value"] == pytest.approx(0.0, abs=1e-12)
    assert s["_meta"]["paper_definitions"].startswith("measured")


@pytest.mark.parametrize("delta", [0.1, 0.2, 0.3, 0.45])
def test_a_known_lateral_shift_gives_its_registry(delta):
    """The upper slab of prisms slid by delta along x: every cell's partner sits delta away in
    the plane, R = 1 - delta exactly. The local planes tilt with the sheared facets (R = 0.962 at
    delta = 0.1, 0.867 at 0.2); only at delta = 0.3 does their tilt cancel."""
    points, box = data.hexagonal_prisms((4, 2, 4))
    types = prism_types(points, box)
    p = points.copy()
    p[types == 1, 0] += delta
    t = at_generators(tessellate(np.mod(p, box), box), types)
    assert t.l0 == pytest.approx(1.0)
    np.testing.assert_allclose(measure.registry_paper(t)["registry"], 1.0 - delta, atol=1e-12)
    local = measure.registry(t)["registry"].to_numpy()
    if delta in (0.1, 0.2):
        assert np.all(local > 1.0 - delta + 0.05)


def test_a_known_height_spread_and_the_local_planes_agree(prisms):
    """Half the A interface cells raised by eps and half lowered: Delta z is eps for A and 0 for
    B, eps / 2 over the types, and the facets (so the local planes) are unchanged, so the local
    heights are the same cell by cell."""
    eps = 0.07
    inter = measure.interface_cells(prisms)
    a = np.flatnonzero(inter["interface"].to_numpy() & (inter["type"].to_numpy() == "A"))
    dz = np.zeros(len(prisms.cells))
    dz[a[::2]], dz[a[1::2]] = eps, -eps
    t = dataclasses.replace(prisms, cells=prisms.cells.assign(z=prisms.cells["z"] + dz))
    assert measure.delta_z_paper(t) == pytest.approx(eps / 2, rel=1e-12)
    h = measure.heights_paper(t)
    assert np.std(h.loc[h["type"] == "A", "height"]) == pytest.approx(eps, rel=1e-12)
    np.testing.assert_allclose(h["height"], measure.heights(t)["height"], atol=1e-12)
    s = measure.summary(t, n_boot=0)
    assert s["delta_z_paper"]["value"] == pytest.approx(s["delta_z"]["value"], rel=1e-12)


def test_poisson_bilayer_reads_the_exact_planes():
    """Poisson points split at z = L / 2: the planes are found at z = 0 and L / 2 (to 0.02 l0), the
    paper's heights are the signed distances from them (to 0.02 l0 cell by cell), and its
    Delta z is that of the exact planes; the local planes take up part of the roughness (0.37
    against 0.41), the registry hardly changes."""
    points, box = data.random_points(4096, seed=4)
    t = Tissue.from_tessellation(tessellate(points, box), (points[:, 2] >= box[2] / 2).astype(int))
    planes = measure.bilayer_planes(t)
    L = box[2]
    np.testing.assert_allclose(np.abs(((planes["z"] + 0.25 * L) % (L / 2)) - 0.25 * L), 0.0, atol=0.02)
    assert (planes["rms_tilt_deg"] < 10).all()
    h = measure.heights_paper(t)
    z = t.cells.set_index("label").loc[h["label"], "z"].to_numpy()
    mid, edge = z - L / 2, np.where(z < L / 2, z, z - L)
    exact = np.where(np.abs(mid) < np.abs(edge), mid, -edge) / t.l0  # towards type B at both planes
    np.testing.assert_allclose(h["height_l0"], exact, atol=0.02)
    ref = np.mean([exact[h["type"].to_numpy() == ty].std() for ty in t.types])
    s = measure.summary(t, n_boot=0)
    assert s["delta_z_paper"]["value"] == pytest.approx(ref, rel=0.01)
    assert s["delta_z"]["value"] < 0.95 * s["delta_z_paper"]["value"]
    assert s["registry_paper"]["value"] == pytest.approx(s["registry"]["value"], abs=0.03)


def test_what_is_not_a_flat_periodic_bilayer_is_refused():
    points, box = data.random_points(2000, seed=6)
    tess = tessellate(points, box)
    r = np.linalg.norm(points - box / 2, axis=1)
    sphere = Tissue.from_tessellation(tess, (r < 0.3 * box[0]).astype(int))
    with pytest.raises(NotFlatBilayer, match="not normal to z.*62 deg"):
        measure.bilayer_planes(sphere)
    with pytest.raises(NotFlatBilayer, match="not normal to z"):
        measure.registry_paper(Tissue.from_tessellation(tess, (points[:, 0] >= box[0] / 2).astype(int)))
    slab = Tissue.from_tessellation(tess, (points[:, 2] >= box[2] / 2).astype(int))
    with pytest.raises(NotFlatBilayer, match="periodic"):
        measure.delta_z_paper(dataclasses.replace(slab, box=None))
    assert issubclass(NotFlatBilayer, ValueError)
    s = measure.summary(sphere, n_boot=0)  # the summary stays whole: NaN, and why
    assert np.isnan(s["delta_z_paper"]["value"]) and s["registry_paper"]["n"] == 0
    assert s["_meta"]["paper_definitions"].startswith("not measured: the interface is not normal to z")
    assert np.isfinite(s["delta_z"]["value"])


def test_orientation_axes(prisms):
    """Unit prisms: the long axis (smallest moment of inertia) is along z, the short one (largest
    moment) in the plane; a tensor of one's own is read the same way."""
    assert measure.ORIENTATION_AXES == ("long", "short")
    np.testing.assert_allclose(measure.orientation(prisms)["theta_deg"], 0.0, atol=1e-4)
    np.testing.assert_allclose(measure.orientation(prisms, axis="short")["theta_deg"], 90.0, atol=1e-4)
    flat = np.tile(np.diag([1.0, 1.0, 0.1]), (len(prisms.cells), 1, 1))  # oblate along z
    np.testing.assert_allclose(measure.orientation(prisms, tensors=flat)["nematic"], -0.5, atol=1e-12)
    with pytest.raises(ValueError, match="axis must be"):
        measure.orientation(prisms, axis="major")
    with pytest.raises(ValueError, match="shape"):
        measure.orientation(prisms, tensors=flat[:3])
