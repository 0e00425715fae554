"""Segmentation quality control on rasterised relaxed tissues with planted defects.

The stacks are shipped calibration snapshots (N = 512, relaxed at a given s0 and sigma),
rasterised at 12 voxels per l0 with z spacing 2x and at 8 voxels per l0, and cropped to the
central 0.75 along every axis (a finite field of view with no cell wrapping around the periodic
box). Defects come from :mod:`hitgeom.data.defects`, each kind on its own copy, with boundary
noise on top; a defect counts as found when its flag is raised, and the false-positive rate is
taken over the cells clear of the image border that no defect touched.
"""

import doctest
import functools
import importlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hitgeom import data
from hitgeom.measure import quality
from hitgeom.measure.quality import segmentation_quality

CALIBRATION = Path(data.__file__).parent / "calibration" / "work"
SNAPSHOTS = ["s0-5.300_sigma-0.0000_r0", "s0-5.500_sigma-1.2000_r0", "s0-5.700_sigma-4.0000_r0"]
RESOLUTIONS = {"12vox-z2": (12, 2.0), "8vox": (8, 1.0)}
KEEP = (0.75, 0.75, 0.75)
KINDS = ("split", "merge", "reuse")


@functools.lru_cache(maxsize=None)
def _stack(run, resolution):
    """Cropped clean label stack, spacing, type map and the clean stack's quality table, of a
    calibration snapshot or (``run = "poisson-SEED"``) of 512 Poisson points."""
    vpl, zf = RESOLUTIONS[resolution]
    if run.startswith("poisson-"):
        points, box = data.random_points(512, seed=int(run.removeprefix("poisson-")))
        snap = {"positions": points, "box": box, "types": (points[:, 2] > box[2] / 2).astype(int)}
    else:
        snap = np.load(CALIBRATION / run / "snapshot_3.npz")
    labels, spacing = data.rasterize(snap["positions"], snap["box"], voxels_per_l0=vpl, z_factor=zf)
    labels, _ = data.crop(labels, KEEP)
    types = {i + 1: int(t) for i, t in enumerate(snap["types"])}
    cells, report = segmentation_quality(labels, spacing)
    return labels, spacing, types, cells.set_index("label"), report


def _plant(labels, types, kind, seed, cell_voxels):
    """Labels with one kind of defect, the scored defects as (flag, labels that must carry it)
    and every label the defect touched; ``cell_voxels`` is the median whole cell's."""
    if kind == "split":
        out, rec = data.split_cells(labels, 0.1, seed=seed)
        return out, [("flag_split", (a, b)) for a, b in zip(rec["label"], rec["new_label"])], \
            set(rec["label"]) | set(rec["new_label"])
    if kind == "merge":
        out, rec = data.merge_cells(labels, 0.03, types=types, seed=seed)
        return out, [("flag_merged", (a,)) for a in rec["label"]], set(rec["label"]) | set(rec["removed"])
    out, rec = data.reuse_labels(labels, 0.05, seed=seed)
    # a collision with a sliver of a cell cut by the image border is below what the test resolves
    big = np.minimum(rec["voxels_label"], rec["voxels_removed"]) >= 0.1 * cell_voxels
    return out, [("flag_pieces", (a,)) for a in rec["label"][big]], set(rec["label"]) | set(rec["removed"])


def _score(run, resolution, kind, noise, seed=0):
    """(found, planted, false positives, clean cells) for one stack."""
    labels, spacing, types, clean, _ = _stack(run, resolution)
    cell_voxels = clean.loc[~clean["cut"], "n_voxels"].median()
    planted, defects, touched = _plant(labels, types, kind, seed, cell_voxels)
    if noise:
        planted, _ = data.boundary_noise(planted, noise, seed=seed + 7)
    cells, _ = segmentation_quality(planted, spacing)
    cells = cells.set_index("label")
    found = n = 0
    for flag, labs in defects:
        # a defect is scored where its cells are whole (cut ones are judged by pieces only)
        if flag != "flag_pieces" and not all(lab in cells.index and not cells.at[lab, "cut"] for lab in labs):
            continue
        n += 1
        found += all(lab in cells.index and cells.at[lab, flag] for lab in labs)
    ok = cells.index.isin(clean.index[~clean["cut"]]) & ~cells["cut"] & ~cells.index.isin(list(touched))
    return found, n, int(cells["flagged"][ok].sum()), int(ok.sum())


def detection_rates(runs=SNAPSHOTS, resolutions=tuple(RESOLUTIONS), noises=(0.0, 0.1, 0.3), seed=0):
    """Pooled detection and false-positive rates per resolution and noise level, one row each::

        python -c "from tests.measure.test_quality import detection_rates as d; print(d())"
    """
    rows = []
    for res in resolutions:
        for noise in noises:
            row = {"resolution": res, "noise": noise, "fp": 0, "clean": 0}
            for kind in KINDS:
                row[f"{kind}_found"] = row[f"{kind}_planted"] = 0
                for run in runs:
                    f, n, fp, cl = _score(run, res, kind, noise, seed)
                    row[f"{kind}_found"] += f
                    row[f"{kind}_planted"] += n
                    row["fp"] += fp
                    row["clean"] += cl
            rows.append(row)
    t = pd.DataFrame(rows)
    for kind in KINDS:
        t[f"{kind}_rate"] = t[f"{kind}_found"] / t[f"{kind}_planted"]
    t["fp_rate"] = t["fp"] / t["clean"]
    return t


def _check_rates(t):
    for kind in KINDS:
        assert (t[f"{kind}_planted"] >= 5).all(), t
        assert (t[f"{kind}_rate"] >= 0.9).all(), t
    assert (t["fp_rate"] < 0.02).all(), t


# ---------------------------------------------------------------------------- clean stacks
@pytest.mark.parametrize("resolution", list(RESOLUTIONS))
def test_a_clean_relaxed_stack_has_no_flag_and_no_roughness(resolution):
    """Rasterised Voronoi cells are convex and whole: nothing flagged, solidity 1 (the hull is
    of the core voxels, so slightly above), roughness exactly 0."""
    _, _, _, cells, report = _stack(SNAPSHOTS[1], resolution)
    assert report["n_flagged"] == 0, cells[cells["flagged"]]
    assert report["roughness"] == pytest.approx(0.0, abs=1e-12) and not report["rough"]
    whole = cells[~cells["cut"]]
    assert len(whole) > 60
    assert whole["solidity"].between(0.99, 1.1).all()
    assert whole["volume_ratio"].between(0.85, 1.15).all()
    assert (cells["flag_reason"] == "").all()
    assert report["volume_spread"] < 0.1
    assert not report["warnings"]


# ---------------------------------------------------------------------------- planted defects
@pytest.mark.parametrize("resolution", list(RESOLUTIONS))
def test_planted_defects_are_found_on_a_noisy_stack(resolution):
    """One snapshot, 10 % boundary noise: >= 90 % of planted splits, merges and label
    collisions found, < 2 % of clean cells flagged."""
    _check_rates(detection_rates(runs=SNAPSHOTS[1:2], resolutions=(resolution,), noises=(0.1,)))


@pytest.mark.slow
def test_planted_defects_are_found_on_three_snapshots_at_every_noise_level():
    """Three snapshots (s0 5.3 / 5.5 / 5.7, sigma 0 / 1.2 / 4), both resolutions, boundary
    noise 0, 10 and 30 %."""
    t = detection_rates()
    print(t.to_string())
    _check_rates(t)


def test_flags_name_their_reason():
    labels, spacing, types, _, _ = _stack(SNAPSHOTS[0], "8vox")
    split, rec = data.split_cells(labels, 0.1, seed=3)
    cells, report = segmentation_quality(split, spacing)
    flagged = cells[cells["flag_split"]]
    assert len(flagged) >= 4
    assert flagged["flag_reason"].str.startswith("split: volume 0.").all()
    # each flagged half names its other half
    halves = dict(zip(rec["label"], rec["new_label"])) | dict(zip(rec["new_label"], rec["label"]))
    assert all(halves[a] == b for a, b in zip(flagged["label"], flagged["split_partner"]))
    assert report["counts"]["split"] == len(flagged)
    assert any("split" in w for w in report["warnings"])


def test_cells_cut_by_the_border_are_judged_by_pieces_only():
    labels, spacing, _, clean, _ = _stack(SNAPSHOTS[0], "8vox")
    cut = clean.index[clean["cut"]].to_numpy()
    # partial cells are small, some far below the median: not slivers
    assert (clean.loc[cut, "volume_ratio"] < quality.SLIVER_VOLUME).sum() > 20
    assert not clean.loc[cut, "flagged"].any()
    assert clean.loc[cut, "solidity"].isna().all()
    split, _ = data.split_cells(labels, 0.15, seed=1)
    cells, _ = segmentation_quality(split, spacing)
    cells = cells.set_index("label")
    assert cells["flag_split"].sum() > 5
    assert not cells.loc[cells["cut"], ["flag_split", "flag_merged"]].any().any()
    # two cut cells under one label: two pieces, flagged though both are partial
    big = clean.loc[cut].sort_values("n_voxels").index[-2:]
    joined = np.where(labels == big[1], big[0], labels)
    cells, _ = segmentation_quality(joined, spacing)
    row = cells.set_index("label").loc[big[0]]
    assert row["cut"] and row["flag_pieces"] and row["pieces"] == 2


def test_background_or_bulk_labelled_as_a_cell():
    labels, spacing, _, _, _ = _stack(SNAPSHOTS[2], "8vox")
    bulk = labels.copy()
    bulk[:, :, :10] = 9999  # a bulk region along one face of the stack
    cells, report = segmentation_quality(bulk, spacing)
    row = cells.set_index("label").loc[9999]
    assert row["flag_background_like"] and row["cut"] and "background-like" in row["flag_reason"]
    assert report["counts"]["background_like"] == 1
    # a background given the wrong label is measured as a cell, and flagged
    empty = labels.copy()
    empty[:, :12] = 0
    cells, _ = segmentation_quality(empty, spacing, background=-1)
    assert cells.set_index("label").loc[0, "flag_background_like"]
    cells, _ = segmentation_quality(empty, spacing)
    assert 0 not in set(cells["label"]) and cells["background"].any()


def test_too_few_whole_cells_only_pieces_are_judged():
    """The bundled PlantSeg ovule: every cell touches the image box, so there is no reference
    volume; its curved walls are not rough."""
    h5py = pytest.importorskip("h5py")
    with h5py.File(data.path("plantseg_sample_ovule.h5")) as f:
        cells, report = segmentation_quality(f["label"], (0.235, 0.15, 0.15), slab=8)
    assert report["n_cut"] == report["n_labels"] == 50
    assert np.isnan(report["median_volume"]) and cells["volume_ratio"].isna().all()
    assert report["counts"] == {"pieces": 0, "merged": 0, "split": 0, "background_like": 0}
    assert report["roughness"] < quality.ROUGH and not report["rough"]
    assert any("cannot be judged" in w for w in report["warnings"])


# ---------------------------------------------------------------------------- roughness
@pytest.mark.parametrize("resolution", list(RESOLUTIONS))
def test_boundary_noise_is_reported_rough(resolution):
    labels, spacing, _, _, clean_report = _stack(SNAPSHOTS[0], resolution)
    assert not clean_report["rough"]
    excess = []
    for noise in (0.1, 0.3):
        noisy, rec = data.boundary_noise(labels, noise, seed=2)
        _, report = segmentation_quality(noisy, spacing)
        assert report["rough"] and report["roughness"] > 0.05
        assert any("rough" in w for w in report["warnings"])
        assert report["n_flagged"] <= 0.02 * report["n_labels"]
        excess.append(report["roughness"])
    assert excess[1] > 2.5 * excess[0]
    # merged cells make contacts fold, a little
    merged, _ = data.merge_cells(labels, 0.03, seed=0)
    _, report = segmentation_quality(merged, spacing)
    assert 0 < report["roughness"] < quality.ROUGH


# ---------------------------------------------------------------------------- lazy arrays
def test_a_zarr_volume_read_slab_by_slab_gives_the_same_table(tmp_path):
    zarr = pytest.importorskip("zarr")
    labels, spacing, types, _, _ = _stack(SNAPSHOTS[1], "12vox-z2")
    bad, _ = data.reuse_labels(data.merge_cells(labels, 0.03, seed=1)[0], 0.05, seed=2)
    bad, _ = data.boundary_noise(data.split_cells(bad, 0.05, seed=3)[0], 0.1, seed=4)
    z = zarr.open_array(str(tmp_path / "labels.zarr"), mode="w", shape=bad.shape, chunks=(5, 40, 40),
                        dtype=bad.dtype)
    z[:] = bad
    ref, ref_report = segmentation_quality(bad, spacing, slab=64)
    for src, slab in ((z, 5), (bad, 3), (bad, 7)):
        cells, report = segmentation_quality(src, spacing, slab=slab)
        pd.testing.assert_frame_equal(cells, ref, check_exact=False, rtol=1e-12)
        for key in ("n_labels", "n_cut", "n_flagged", "counts", "rough", "warnings", "median_volume"):
            assert report[key] == ref_report[key], key
        assert report["roughness"] == pytest.approx(ref_report["roughness"], rel=1e-12)
    assert ref_report["counts"]["pieces"] > 0 and ref_report["counts"]["merged"] > 0


def test_pieces_are_joined_across_slab_faces():
    """A U-shaped label is one piece although every slab sees two; two blocks are two."""
    a = np.zeros((12, 6, 9), np.int32)
    a[:, 1:5, 1:3] = 1
    a[:, 1:5, 6:8] = 1
    a[:, 1:5, 3:6] = 2
    a[10:, 1:5, 1:8] = 1  # the bottom of the U, in the last slab
    a[:3, 1:5, 1:8] = 3
    for slab in (2, 5, 12):
        cells, _ = segmentation_quality(a, (1, 1, 1), slab=slab)
        assert dict(zip(cells["label"], cells["pieces"])) == {1: 1, 2: 1, 3: 1}
    a[10:, 1:5, 3:6] = 2  # cut the U's bottom: two pieces
    cells, _ = segmentation_quality(a, (1, 1, 1), slab=4)
    assert dict(zip(cells["label"], cells["pieces"]))[1] == 2


# ---------------------------------------------------------------------------- the defects
def test_defects_are_deterministic_and_say_what_they_planted():
    labels, _, types, _, _ = _stack(SNAPSHOTS[0], "8vox")
    before = labels.copy()
    a, ra = data.split_cells(labels, 0.1, seed=5)
    b, rb = data.split_cells(labels, 0.1, seed=5)
    assert np.array_equal(a, b) and ra.equals(rb)
    assert np.array_equal(labels, before)  # the input is left alone
    assert ra["new_label"].min() == labels.max() + 1
    counts = dict(zip(*np.unique(a, return_counts=True)))
    assert all(counts[n] == v for n, v in zip(ra["new_label"], ra["voxels_new"]))
    assert (ra["voxels_new"] / (ra["voxels_new"] + ra["voxels_kept"])).between(0.3, 0.7).all()

    m, rm = data.merge_cells(labels, 0.05, types=types, seed=5)
    assert len(rm) > 5 and not set(rm["removed"]) & set(np.unique(m))
    assert all(types[i] == types[j] for i, j in zip(rm["label"], rm["removed"]))
    assert len(set(rm["label"]) | set(rm["removed"])) == 2 * len(rm)
    pairs = set(map(tuple, data.touching_pairs(labels).tolist()))
    assert all((i, j) in pairs for i, j in zip(rm["label"], rm["removed"]))

    r, rr = data.reuse_labels(labels, 0.05, seed=5)
    assert not any((i, j) in pairs for i, j in zip(rr["label"], rr["removed"]))
    assert not set(rr["removed"]) & set(np.unique(r))

    n, rn = data.boundary_noise(labels, 0.2, seed=5)
    changed = n != labels
    assert rn.attrs["voxels_changed"] == changed.sum() == rn["lost"].sum() == rn["gained"].sum()
    # only boundary voxels change, each to a face neighbour's label
    inner = np.ones_like(changed)
    for axis in range(3):
        for step in (1, -1):
            inner &= np.roll(labels, step, axis=axis) == labels
    assert not (changed & inner).any()
    assert 0.15 < changed.sum() / (~inner).sum() < 0.25

    c, rc = data.crop(np.arange(4 * 8 * 8).reshape(4, 8, 8), (0.5, 0.5, 1.0), offset=(1, 2, 0))
    assert c.shape == rc["shape"] == (2, 4, 8) and c[0, 0, 0] == 1 * 64 + 2 * 8


def test_docstring_examples():
    for name in ("hitgeom.data.defects", "hitgeom.measure.quality"):
        result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
        assert result.attempted > 0 and result.failed == 0, name


def test_bad_input_is_refused_with_a_reason():
    good = np.ones((4, 4, 4), np.int32)
    with pytest.raises(ValueError, match="astype"):
        segmentation_quality(good.astype(float), (1, 1, 1))
    with pytest.raises(ValueError, match="3D"):
        segmentation_quality(good[0], (1, 1, 1))
    with pytest.raises(ValueError, match="spacing"):
        segmentation_quality(good, (1, 0, 1))
    with pytest.raises(ValueError, match="all background"):
        segmentation_quality(good * 0, (1, 1, 1))
    with pytest.raises(ValueError, match="fraction"):
        data.split_cells(good, 1.5)


def test_neighbours_of_merged_cells_leave_the_shape_index():
    """A merged label's contacts with its neighbours are not planar, and directional face counts
    read them ~3 % small: the neighbours' shape indices read low (s_bulk -0.07 to -0.11 at 3 %
    of same-type pairs merged). They are left out of s_boundary and s_bulk; with too few left,
    the two signatures are not measured at all."""
    from hitgeom import measure
    from hitgeom.calibrate import default_table_path
    from hitgeom.measure.bootstrap import signature_samples

    with np.load(default_table_path() / "work" / "s0-5.600_sigma-1.7000_r0" / "snapshot_3.npz") as d:
        pts, types, box = d["positions"], d["types"], d["box"]
    labels, sp, cells = data.rasterize_view(pts, box, voxels_per_l0=10, z_factor=2,
                                            centre=box / 2 + [0, 0, box[2] / 4])
    tmap = {i + 1: "AB"[types[c]] for i, c in enumerate(cells)}
    clean = measure.from_labels(labels, sp, types=tmap, unit="l0")
    ref, boots, _ = signature_samples(clean, n_boot=200)
    for fraction, measurable in ((0.002, True), (0.03, False)):
        merged, _ = data.merge_cells(labels, fraction, types=tmap, seed=4)
        t = measure.from_labels(merged, sp, types=tmap, unit="l0")
        s = measure.shape_index(t)
        flagged = t.cells["flag_merged"].to_numpy()
        assert flagged.any()
        fi, fj = t.facet_index
        touching = np.zeros(len(s), bool)
        touching[fi[flagged[fj]]] = touching[fj[flagged[fi]]] = True
        np.testing.assert_array_equal(s["surface_reliable"].to_numpy(), ~touching)
        v = signature_samples(t, n_boot=1)[0]
        if measurable:
            assert abs(v["s_bulk"] - ref["s_bulk"]) < 3 * boots["s_bulk"].std()
            assert abs(v["s_boundary"] - ref["s_boundary"]) < 3 * boots["s_boundary"].std()
        else:
            assert np.isnan(v["s_bulk"]) and np.isnan(v["s_boundary"])
            assert np.isfinite(v["registry"]) and np.isfinite(v["elongation"])
