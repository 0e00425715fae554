"""Signatures do not depend on the unit of the stack's spacing; l0 is the tissue's own."""

import numpy as np
import pandas as pd
import pytest

from hitgeom import data, measure
from hitgeom.measure.bootstrap import ESTIMATE_SIGNATURES, signature_samples


@pytest.fixture(scope="module")
def bilayer_stack():
    """A relaxed bilayer of the calibration (sigma = 1.2), its interfaces inside the stack."""
    from hitgeom.calibrate import default_table_path

    with np.load(default_table_path() / "work" / "s0-5.500_sigma-1.2000_r0" / "snapshot_3.npz") as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    pts = np.mod(pts + np.array([0.0, 0.0, 0.25]) * box, box)
    labels, spacing = data.rasterize(pts, box, voxels_per_l0=10, z_factor=2)
    tmap = pd.Series(np.array(["A", "B"])[types], index=np.arange(1, len(pts) + 1))
    return labels, spacing, tmap


@pytest.mark.parametrize("scale,unit", [(7.3, "um"), (7300.0, "nm"), (0.0073, "mm")])
def test_scaling_the_spacing_leaves_every_signature_unchanged(bilayer_stack, scale, unit):
    labels, spacing, tmap = bilayer_stack
    ref = measure.from_labels(labels, spacing, types=tmap, unit="l0")
    scaled = measure.from_labels(labels, spacing * scale, types=tmap, unit=unit)
    assert scaled.unit == unit and scaled.source == "labels"
    np.testing.assert_allclose(scaled.spacing, spacing * scale)
    assert scaled.l0 == pytest.approx(ref.l0 * scale, rel=1e-12)
    a = signature_samples(ref, n_boot=20, seed=3)
    b = signature_samples(scaled, n_boot=20, seed=3)
    for k in ESTIMATE_SIGNATURES:
        assert b[0][k] == pytest.approx(a[0][k], rel=1e-9, abs=1e-12), k
        np.testing.assert_allclose(b[1][k], a[1][k], rtol=1e-9, atol=1e-12)
    s_ref, s_scaled = measure.summary(ref, n_boot=0), measure.summary(scaled, n_boot=0)
    for k, v in s_ref.items():
        if not k.startswith("_"):
            assert s_scaled[k]["value"] == pytest.approx(v["value"], rel=1e-9, abs=1e-12, nan_ok=True), k


def test_delta_z_is_in_units_of_l0(bilayer_stack):
    """The spread of heights is the same number whatever the spacing's unit (it was returned in
    the stack's unit once, which read a micrometre stack 7.3 times too rough)."""
    labels, spacing, tmap = bilayer_stack
    t = measure.from_labels(labels, spacing * 7.3, types=tmap)
    h = measure.heights(t)
    np.testing.assert_allclose(h["height_l0"], h["height"] / t.l0)
    dz = measure.summary(t, n_boot=0)["delta_z"]["value"]
    spreads = [h.loc[h.type == ty, "height_l0"].std(ddof=0) for ty in t.types]
    assert dz == pytest.approx(np.mean(spreads))
    assert 0.01 < dz < 0.5  # a fraction of a cell length, not micrometres


def test_l0_counts_whole_cells_only(bilayer_stack):
    """A crop cuts the cells on its faces: l0 comes from the whole ones, so the crop's l0 is the
    stack's (to the scatter of cell volumes), not biased low by the partial cells."""
    labels, spacing, tmap = bilayer_stack
    full = measure.from_labels(labels, spacing, types=tmap, unit="l0")
    crop = measure.from_labels(data.crop(labels, keep=(1.0, 0.6, 0.6))[0], spacing, types=tmap, unit="l0")
    all_cells = float(np.mean(crop.cells["volume"])) ** (1 / 3)
    assert all_cells < 0.93 * full.l0  # the partial cells would bias it
    assert crop.l0 == pytest.approx(full.l0, rel=0.03)
