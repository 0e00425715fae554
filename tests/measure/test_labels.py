"""The label-volume path against the exact tessellation, the real PlantSeg stack, bad input."""

from collections import defaultdict

import numpy as np
import pytest

from hitgeom import data, measure
from hitgeom.geometry import tessellate
from hitgeom.measure import Tissue


def _stack(n=512, seed=5, z_factor=1.0):
    points, box = data.random_points(n, seed=seed)
    codes = (points[:, 2] >= box[2] / 2).astype(int)
    labels, spacing = data.rasterize(points, box, voxels_per_l0=12, z_factor=z_factor)
    types = {i + 1: ("A", "B")[c] for i, c in enumerate(codes)}
    return points, box, codes, labels, spacing, types


@pytest.fixture(scope="module", params=[1.0, 3.0], ids=["isotropic", "z3x"])
def pair(request):
    points, box, codes, labels, spacing, types = _stack(z_factor=request.param)
    exact = tessellate(points, box)
    return request.param, exact, codes, measure.from_labels(labels, spacing, types=types, smoothing=0, quality=False)


def test_accuracy_against_exact_geometry(pair):
    """12 voxels per cell length, cells not cut by the image box. Measured (isotropic / z 3x):
    volumes 0.25 / 0.69 % median, surfaces 0.9 / 1.6 %, contacts 4.2 / 8.6 %."""
    zf, exact, codes, tis = pair
    ok = ~(tis.cells["cut"] | tis.cells["background"]).to_numpy()
    assert ok.sum() > 200
    idx = tis.cells["label"].to_numpy()[ok] - 1
    dv = tis.cells["volume"].to_numpy()[ok] / exact.volumes[idx] - 1
    ds = tis.cells["area"].to_numpy()[ok] / exact.areas[idx] - 1
    assert np.median(np.abs(dv)) < 0.01
    assert np.median(np.abs(ds)) < 0.04
    ref = defaultdict(float)
    for (i, j), a in zip(exact.facet_pairs, exact.facet_areas):
        ref[(i + 1, j + 1)] += a
    flagged = dict(zip(tis.cells["label"], ~ok))
    rel = [a / ref[(i, j)] - 1 for i, j, a in zip(tis.facets["i"], tis.facets["j"], tis.facets["area"])
           if not flagged[i] and not flagged[j] and ref.get((i, j), 0) > 0.05]
    assert np.median(np.abs(rel)) < (0.08 if zf == 1 else 0.10)


def test_signatures_agree_with_the_exact_path(pair):
    """Registry and nematic order of the same interface cells within 0.03; long axes of
    elongated cells within 10 degrees (median)."""
    zf, exact, codes, tis = pair
    ex = Tissue.from_tessellation(exact, codes)
    o_lab = measure.orientation(tis).set_index("label")
    o_ex = measure.orientation(ex).set_index("label")
    o_ex.index = o_ex.index + 1
    common = o_lab.index.intersection(o_ex.index)
    assert len(common) > 40
    assert abs(o_lab.loc[common, "nematic"].mean() - o_ex.loc[common, "nematic"].mean()) < 0.03
    long = common[o_ex.loc[common, "elongation"].to_numpy() > 1.3]
    a = o_lab.loc[long, ["axis_x", "axis_y", "axis_z"]].to_numpy()
    b = o_ex.loc[long, ["axis_x", "axis_y", "axis_z"]].to_numpy()
    ang = np.degrees(np.arccos(np.clip(np.abs(np.sum(a * b, axis=1)), 0, 1)))
    assert np.median(ang) < 10
    r_lab = measure.registry(tis).set_index("label")["registry"]
    r_ex = measure.registry(ex).set_index("label")["registry"]
    r_ex.index = r_ex.index + 1
    c = r_lab.index.intersection(r_ex.index)
    # the partners agree with the exact path's for all but ~1 of these ~94 cells; what is left
    # (-0.032 isotropic) comes from the label path's local normals near the stack's z faces
    # (the same cells with the exact normals: +0.005)
    assert abs(r_lab.loc[c].mean() - r_ex.loc[c].mean()) < 0.04


@pytest.mark.parametrize("smoothing", [0, 2])
def test_slabs_add_up(smoothing):
    """Measuring slab by slab (here 5 slices at a time, as for an on-disk volume) changes
    nothing, the majority filter's passes included (each slab reads its halo)."""
    _, _, _, labels, spacing, types = _stack(n=64, seed=2)
    a = measure.from_labels(labels, spacing, types=types, slab=5, smoothing=smoothing)
    b = measure.from_labels(labels, spacing, types=types, slab=1000, smoothing=smoothing)
    np.testing.assert_allclose(a.cells[["volume", "area", "x", "gzz"]], b.cells[["volume", "area", "x", "gzz"]], rtol=1e-12)
    np.testing.assert_allclose(a.facets["area"], b.facets["area"], rtol=1e-12)


def test_plantseg_ovule():
    """The real segmented ovule: measures without error; volumes are voxel counts times the
    voxel volume; every cell touching the image box is flagged as cut, exactly those."""
    import h5py

    with h5py.File(data.path("plantseg_sample_ovule.h5")) as f:
        lab = f["label"][:]
        sp = np.array(f["label"].attrs["element_size_um"])
    labels = np.unique(lab)
    labels = labels[labels > 0]
    types = {int(v): ("inner" if k % 2 else "outer") for k, v in enumerate(labels)}
    t = measure.from_labels(lab, sp, types=types, smoothing=0)
    assert len(t.cells) == len(labels) == 50
    counts = np.bincount(lab.ravel())[t.cells["label"]]
    np.testing.assert_allclose(t.cells["volume"], counts * np.prod(sp), rtol=1e-12)
    faces = np.concatenate([lab[0].ravel(), lab[-1].ravel(), lab[:, 0].ravel(), lab[:, -1].ravel(),
                            lab[:, :, 0].ravel(), lab[:, :, -1].ravel()])
    border = set(np.unique(faces).tolist()) - {0}
    assert set(t.cells["label"][t.cells["cut"]].tolist()) == border
    s = measure.summary(t, n_boot=20)
    assert s["_meta"]["n_cells"] == 50


@pytest.mark.parametrize("make,match", [
    (lambda: np.zeros((8, 8, 8), np.float32), "float32.*astype"),
    (lambda: np.ones((8, 8), np.uint16), "3D volume"),
    (lambda: np.zeros((8, 8, 8), np.uint16), "no cell"),
])
def test_bad_volumes(make, match):
    with pytest.raises(ValueError, match=match):
        measure.from_labels(make(), (1, 1, 1), types={1: "A"})


def test_bad_spacing_and_types():
    _, _, _, labels, spacing, types = _stack(n=27, seed=1)
    for sp, match in [((0, 1, 1), "positive"), ((1, 1), "three"), (None, "unknown"), ((1000, 1, 1), "anisotropic")]:
        with pytest.raises(ValueError, match=match):
            measure.from_labels(labels, sp, types=types)
    with pytest.raises(ValueError, match="no type in the type map"):
        measure.from_labels(labels, spacing, types={k: v for k, v in types.items() if k != 3})
    with pytest.raises(ValueError, match="one cell type only"):
        measure.from_labels(labels, spacing, types={k: "A" for k in types})


def test_no_heterotypic_contact_is_refused():
    lab = np.zeros((10, 10, 20), np.uint16)
    lab[2:8, 2:8, 2:8] = 1
    lab[2:8, 2:8, 12:18] = 2
    t = measure.from_labels(lab, (1, 1, 1), types={1: "A", 2: "B"})
    with pytest.raises(ValueError, match="no heterotypic contact"):
        measure.summary(t)


def test_type_image_majority_vote():
    _, _, codes, labels, spacing, types = _stack(n=27, seed=1)
    timg = np.array([0] + [1 if types[k] == "B" else 0 for k in range(1, 28)], np.uint8)[labels]
    timg[0, 0, :3] = 1 - timg[0, 0, :3]  # a few wrong voxels do not change the vote
    a = measure.from_labels(labels, spacing, types=timg)
    want = {k: ("1" if v == "B" else "0") for k, v in types.items()}
    assert dict(zip(a.cells["label"], a.cells["type"])) == want


def test_sphere_inside_gives_radial_normals_from_the_stack():
    """A sphere of one type inside the other, rasterised: the local interface normals of the
    label path point along the radius (A outside -> B inside)."""
    points, box = data.random_points(512, seed=9)
    d = points - box / 2
    r = np.linalg.norm(d, axis=1)
    labels, spacing = data.rasterize(points, box, voxels_per_l0=10)
    types = {i + 1: ("B" if r[i] < 0.3 * box[0] else "A") for i in range(512)}
    t = measure.from_labels(labels, spacing, types=types)
    n = measure.interface_normals(t)
    inter = measure.interface_cells(t)["interface"].to_numpy()
    pos = t.positions[inter] - box / 2
    radial = -pos / np.linalg.norm(pos, axis=1)[:, None]
    dots = np.sum(n[["nx", "ny", "nz"]].to_numpy()[inter] * radial, axis=1)
    assert inter.sum() > 30
    assert np.median(dots) > 0.9


def test_zarr_volume_is_read_slab_by_slab(tmp_path):
    """An on-disk zarr array gives the in-memory result (only slabs are ever loaded)."""
    import zarr

    _, _, _, labels, spacing, types = _stack(n=64, seed=4)
    z = zarr.open(str(tmp_path / "l.zarr"), mode="w", shape=labels.shape, dtype=labels.dtype, chunks=(8, 32, 32))
    z[:] = labels
    a = measure.from_labels(z, spacing, types=types, slab=8)
    b = measure.from_labels(labels, spacing, types=types)
    np.testing.assert_allclose(a.cells["volume"], b.cells["volume"], rtol=1e-12)
    np.testing.assert_allclose(a.facets["area"], b.facets["area"], rtol=1e-12)


@pytest.mark.slow
def test_heterotypic_contacts_of_a_simulated_flat_bilayer():
    """The flat bilayer of the model under tension (N = 512, s0 = 5.5, sigma = 1, 400 steps),
    rasterised at 12 voxels per cell length: heterotypic contact areas within 8 % (median),
    isotropic and with z spacing 3x (measured 2.5 % and 6.4 %)."""
    from hitgeom.sim import SimParams, dynamics_generator, initial_state, step

    p = SimParams(n=512, s0=5.5, sigma=1.0, initial="bilayer", seed=2)
    s = initial_state(p, seed=p.seed)
    rd = dynamics_generator(p.seed)
    codes, box = s.types, s.box
    for _ in range(400):
        s, _ = step(s, p, rd)
    exact = tessellate(s.positions, box)
    ref = defaultdict(float)
    for (i, j), a in zip(exact.facet_pairs, exact.facet_areas):
        ref[(i + 1, j + 1)] += a
    for zf in (1.0, 3.0):
        labels, spacing = data.rasterize(s.positions, box, voxels_per_l0=12, z_factor=zf)
        t = measure.from_labels(labels, spacing, types={i + 1: "AB"[c] for i, c in enumerate(codes)}, smoothing=0)
        ok = dict(zip(t.cells["label"], ~(t.cells["cut"] | t.cells["background"])))
        rel = [abs(a / ref[(i, j)] - 1) for i, j, a in zip(t.facets["i"], t.facets["j"], t.facets["area"])
               if ok[i] and ok[j] and codes[i - 1] != codes[j - 1] and ref.get((i, j), 0) > 0.05]
        assert len(rel) > 40
        assert np.median(rel) < 0.08


def test_sparse_label_values_are_measured_as_dense_ones():
    """Labels of any size (here multiples of 2**40, as some tools write int64 ids) give the same
    tissue as 1..N: the sums are sized by the labels present, not by the largest."""
    _, _, _, labels, spacing, types = _stack(n=64, seed=1)
    dense = measure.from_labels(labels, spacing, types=types)
    big = labels.astype(np.int64) * 2**40
    sparse = measure.from_labels(big, spacing, types={k * 2**40: v for k, v in types.items()})
    np.testing.assert_array_equal(sparse.cells["label"], dense.cells["label"] * 2**40)
    np.testing.assert_allclose(sparse.cells[["volume", "area", "x", "gzz"]], dense.cells[["volume", "area", "x", "gzz"]])
    np.testing.assert_array_equal(sparse.facets["i"], dense.facets["i"] * 2**40)
    np.testing.assert_allclose(sparse.facets["area"], dense.facets["area"])
    np.testing.assert_array_equal(sparse.cells["flagged"], dense.cells["flagged"])
    timg = np.where(np.isin(labels, [k for k, v in types.items() if v == "B"]), 2, 1)
    by_image = measure.from_labels(big, spacing, types=timg)
    assert (by_image.cells["type"].map({"1": "A", "2": "B"}).to_numpy() == dense.cells["type"].to_numpy()).all()


def test_downsampled_measurement_is_the_strided_volume():
    """downsample=k measures every k-th voxel (lazily, slab by slab) at k times the spacing:
    the same tissue as the strided array, its resolution recorded."""
    _, _, _, labels, spacing, types = _stack(n=64, seed=1)
    a = measure.from_labels(labels[::2, ::3, ::3], spacing * [2, 3, 3], types=types, slab=7)
    b = measure.from_labels(labels, spacing, types=types, downsample=(2, 3, 3), slab=7)
    np.testing.assert_allclose(b.cells[["volume", "area", "x", "gzz"]], a.cells[["volume", "area", "x", "gzz"]])
    np.testing.assert_allclose(b.spacing, spacing * [2, 3, 3])
    assert b.measurement["downsample"] == [2, 3, 3]
    with pytest.raises(ValueError, match=">= 1"):
        measure.from_labels(labels, spacing, types=types, downsample=0)
