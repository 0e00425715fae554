"""The calibration seen through the label path: resolution, caching, orientation mixing."""

import json

import numpy as np
import pandas as pd
import pytest

from hitgeom import data, measure
from hitgeom.calibrate import CalibrationTable, default_table_path
from hitgeom.calibrate import label_path as lp


def _small_table():
    """Two runs of the shipped table (their snapshot states are shipped too)."""
    full = CalibrationTable.load(default_table_path())
    keep = ["s0-5.500_sigma-0.1000_r0", "s0-5.500_sigma-2.4000_r0"]
    runs = full.runs[full.runs.run_id.isin(keep)].reset_index(drop=True)
    snaps = full.snapshots[full.snapshots.run_id.isin(keep)].reset_index(drop=True)
    return CalibrationTable(snapshots=snaps, runs=runs, aggregate=full.aggregate.iloc[:0], meta=full.meta,
                            path=full.path)


def test_resolution_of_a_stack_is_unit_free():
    pts, box = data.random_points(216, seed=2)
    labels, sp = data.rasterize(pts, box, voxels_per_l0=9, z_factor=2.5)
    types = {i + 1: "AB"[int(p[2] > box[2] / 2)] for i, p in enumerate(pts)}
    a = lp.Resolution.of(measure.from_labels(labels, sp, types=types, unit="l0", smoothing=0))
    b = lp.Resolution.of(measure.from_labels(labels, sp * 7300, types=types, unit="nm", smoothing=0))
    assert a.voxels_per_l0 == pytest.approx(b.voxels_per_l0, rel=1e-12)
    assert a.z_factor == pytest.approx(2.5) and a.smoothing == 0
    # l0 of the whole cells is near the box's (mean volume 1): about 9 voxels
    assert 8.0 < a.voxels_per_l0 < 10.0


def test_rounding_ladder_and_refusal():
    r = lp.Resolution(12.3, 2.1, 1).rounded()
    assert (r.voxels_per_l0, r.z_factor, r.smoothing) == (12.0, 2.0, 1)
    assert lp.Resolution(6.2, 3.05).rounded().voxels_per_l0 == pytest.approx(12 * 2 ** (-1), rel=1e-3)
    assert not lp.Resolution(10, 1.1).anisotropic and lp.Resolution(10, 2).anisotropic
    lp.Resolution(6, 3).check()  # 2 z voxels per l0: measurable
    with pytest.raises(ValueError, match="1.5 in z per cell length"):
        lp.Resolution(6, 4).check()
    with pytest.raises(ValueError, match="1.0 voxels in x/y"):
        lp.Resolution(1.0, 1).check()


def test_mix_orientations_is_linear_per_snapshot():
    z = pd.DataFrame({"run_id": ["a", "a"], "snapshot": [0, 1], "orientation": "z", "registry": [0.2, 0.4],
                      "n_interface_cells": [100, 110]})
    x = z.assign(orientation="x", registry=[0.6, 0.8], n_interface_cells=[90, 80])
    both = pd.concat([z, x])
    np.testing.assert_allclose(lp.mix_orientations(both, {"z": 1.0})["registry"], [0.2, 0.4])
    np.testing.assert_allclose(lp.mix_orientations(both, {"z": 0.0, "x": 2.0})["registry"], [0.6, 0.8])
    m = lp.mix_orientations(both, {"z": 0.75, "x": 0.25})
    np.testing.assert_allclose(m["registry"], [0.3, 0.5])
    np.testing.assert_allclose(m["n_interface_cells"], [97.5, 102.5])
    assert "orientation" not in m.columns


def test_orientation_weights_follow_the_grid_symmetry():
    aniso, iso = lp.Resolution(12, 2), lp.Resolution(12, 1)
    flat = np.tile([0.0, 0.0, -1.0], (10, 1))
    assert lp.orientation_weights(flat, aniso)["z"] == 1.0
    side = np.tile([0.0, 1.0, 0.0], (10, 1))  # in-plane normal: the x view (x and y are equivalent)
    assert lp.orientation_weights(side, aniso)["x"] == 1.0
    assert lp.orientation_weights(side, iso)["z"] == 1.0  # with cubic voxels every axis is one view
    diag = np.tile([-1.0, 1.0, 1.0], (4, 1))
    assert lp.orientation_weights(diag, iso)["xyz"] == 1.0
    # random directions spread over every view
    rng = np.random.default_rng(1)
    w = lp.orientation_weights(rng.normal(size=(2000, 3)), aniso)
    assert set(w) == set(lp.ORIENTATIONS_TETRAGONAL) and abs(sum(w.values()) - 1) < 1e-12
    assert min(w.values()) > 0.05
    assert lp.orientation_weights(np.zeros((0, 3)), aniso) == {k: float(k == "z") for k in w}


def test_a_tilted_view_keeps_cells_whole_and_distinct():
    """A field of view at 45 degrees spans more than one period of the box: each image of a
    point is its own cell, and cell volumes stay those of the tissue."""
    with np.load(default_table_path() / "work" / "s0-5.500_sigma-0.6000_r0" / "snapshot_3.npz") as d:
        pts, box = d["positions"], d["box"]
    labels, sp, cells = data.rasterize_view(pts, box, normal=(1, 1, 1), voxels_per_l0=8)
    assert labels.max() == len(cells) > len(pts)
    t = measure.from_labels(labels, sp, types={i + 1: "AB"[c % 2] for i, c in enumerate(cells)}, unit="l0",
                            smoothing=0)
    assert t.l0 == pytest.approx(1.0, abs=0.04)
    whole = ~t.cells["cut"].to_numpy()
    from hitgeom.geometry import tessellate

    exact = tessellate(pts, box).volumes[cells[t.cells["label"].to_numpy()[whole] - 1]]
    np.testing.assert_allclose(t.cells["volume"].to_numpy()[whole], exact, rtol=0.12)
    assert np.median(np.abs(t.cells["volume"].to_numpy()[whole] / exact - 1)) < 0.02


@pytest.mark.slow
def test_label_path_table_is_measured_cached_and_resumed(tmp_path, monkeypatch):
    table = _small_table()
    res = lp.Resolution(8.0, 2.0, 1)
    snaps = lp.label_path_snapshots(table, table.path, res, progress=False, cache=tmp_path)
    assert len(snaps) == 2 * 4 * 5  # runs x snapshots x orientations
    # a row is what the label path measures on that snapshot
    row = snaps[(snaps.run_id == "s0-5.500_sigma-2.4000_r0") & (snaps.snapshot == 3) & (snaps.orientation == "xyz")]
    with np.load(table.path / "work" / "s0-5.500_sigma-2.4000_r0" / "snapshot_3.npz") as d:
        direct = lp.measure_rasterised(d["positions"], d["types"], d["box"], res, "xyz")
    assert row["registry"].item() == pytest.approx(direct["registry"])
    assert row["sigma"].item() == 2.4
    # cached: nothing is measured again ...
    monkeypatch.setattr(lp, "measure_rasterised", lambda *a, **k: (_ for _ in ()).throw(AssertionError("recomputed")))
    again = lp.label_path_snapshots(table, table.path, res, progress=False, cache=tmp_path)
    pd.testing.assert_frame_equal(again, snaps)
    # ... and a run whose file is gone (an interrupted computation) is the only one measured
    files = sorted(tmp_path.rglob("*.json"))
    assert len(files) == 2
    files[0].unlink()
    with pytest.raises(ValueError, match="AssertionError: recomputed"):
        lp.label_path_snapshots(table, table.path, res, progress=False, cache=tmp_path)
    monkeypatch.undo()
    lp.label_path_snapshots(table, table.path, res, progress=False, cache=tmp_path)
    assert json.loads(files[0].read_text())[0]["run_id"] in table.runs.run_id.tolist()
    # the voxelisation shows: at 8 voxels per l0 the label path misses facets the exact one sees
    mixed = lp.label_path_table(table, table.path, res, progress=False, cache=tmp_path)
    exact = table.snapshots.groupby("sigma")["facet_fraction_below_min"].mean()
    assert (mixed.aggregate.set_index("sigma")["facet_fraction_below_min_mean"] != exact).all()
    assert mixed.meta["label_path"]["voxels_per_l0"] == 8.0


def test_a_table_without_states_is_refused(tmp_path):
    table = _small_table()
    with pytest.raises(ValueError, match="keeps no snapshot states"):
        lp.label_path_snapshots(table, tmp_path, lp.Resolution(8.0), progress=False, cache=tmp_path)


@pytest.mark.slow
def test_the_estimate_of_a_stack_does_not_depend_on_its_unit():
    """The same stack in l0 and in micrometres (l0 = 7.3 um): the same resolution, the same
    calibration, the same estimate to rounding."""
    from hitgeom.estimate import estimate

    table = _small_table()
    with np.load(table.path / "work" / "s0-5.500_sigma-0.6000_r0" / "snapshot_2.npz") as d:
        pts, types, box = d["positions"], d["types"], d["box"]
    labels, sp, cells = data.rasterize_view(pts, box, voxels_per_l0=8, z_factor=2, centre=box / 2 + [0, 0, 2.0])
    tmap = {i + 1: "AB"[types[c]] for i, c in enumerate(cells)}
    a = estimate(measure.from_labels(labels, sp, types=tmap, unit="l0"), calibration=table, n_boot=200,
                 progress=False)
    b = estimate(measure.from_labels(labels, sp * 7.3, types=tmap, unit="um"), calibration=table, n_boot=200,
                 progress=False)
    assert a.calibration["label_path"] == b.calibration["label_path"]
    assert a.calibration["label_path"]["voxels_per_l0"] == pytest.approx(12 * 2 ** (-5 / 8), rel=1e-3)
    for key in ("median", "map"):
        assert b.sigma[key] == pytest.approx(a.sigma[key], rel=1e-9)
    assert b.sigma["ci95"] == pytest.approx(a.sigma["ci95"], rel=1e-9)
    assert b.s0["map"] == pytest.approx(a.s0["map"], rel=1e-12)


def test_a_stack_far_finer_than_a_cell_is_refused_with_the_downsampling(tmp_path):
    """24 voxels per l0: the calibration would take hours; the estimate says which downsampling
    brings the stack to ~12 (and does not start computing)."""
    from hitgeom.estimate import estimate

    with np.load(default_table_path() / "work" / "s0-5.500_sigma-0.6000_r0" / "snapshot_3.npz") as d:
        pts, types, box = d["positions"], d["types"], d["box"]
    labels, sp, cells = data.rasterize_view(pts, box, voxels_per_l0=24, z_factor=2,
                                            centre=box / 2 + [0, 0, box[2] / 4])
    tmap = {i + 1: "AB"[types[c]] for i, c in enumerate(cells)}
    tissue = measure.from_labels(labels, sp * 7.3, types=tmap, quality=False)
    with pytest.raises(ValueError, match=r"--downsample 1 2 2"):
        estimate(tissue, progress=False)
