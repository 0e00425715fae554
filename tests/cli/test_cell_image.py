"""measure --cell-image: the per-cell signatures as a float32 OME-TIFF aligned with the labels."""

import numpy as np
import pandas as pd
import pytest
import tifffile

from hitgeom import measure
from hitgeom.cli import main
from hitgeom.measure.cell_image import SIGNATURE_COLUMNS, cell_values_image

from .conftest import measure_args, one_line, write_stack


def test_the_value_at_a_voxel_is_the_cells_csv_value_of_its_label(tmp_path, capsys):
    path, types, spacing, labels = write_stack(tmp_path, background_slab=3, z_factor=2.0)
    out = tmp_path / "out"
    assert main(measure_args(path, types, out, "--no-figure", "--cell-image")) == 0
    cells = pd.read_csv(out / "cells.csv")
    with tifffile.TiffFile(out / "cells.ome.tif") as tf:
        img = tf.asarray()
        assert tf.series[0].axes == "CZYX" and img.dtype == np.float32
        pixels = tifffile.xml2dict(tf.ome_metadata)["OME"]["Image"]["Pixels"]
    channels = pixels["Channel"] if isinstance(pixels["Channel"], list) else [pixels["Channel"]]
    names = [c["Name"] for c in channels]
    assert names == [c for c in SIGNATURE_COLUMNS if c in cells.columns] and len(names) >= 5
    got = [pixels[f"PhysicalSize{a}"] for a in "ZYX"]
    np.testing.assert_allclose(got, spacing, rtol=1e-9)
    assert spacing[0] == 2 * spacing[1]
    assert {pixels[f"PhysicalSize{a}Unit"] for a in "ZYX"} == {"µm"}
    assert img.shape == (len(names), *labels.shape)
    table = cells.set_index("label")
    for c, name in enumerate(names):
        expect = table[name].reindex(labels.ravel()).to_numpy(np.float32).reshape(labels.shape)  # NaN: background
        np.testing.assert_array_equal(img[c], expect)
    assert np.isnan(img[:, :, :, :3]).all()  # the background slab
    # cells without a value (bulk cells for the interface signatures) are NaN, the others are not
    theta = img[names.index("theta_deg")]
    assert np.isfinite(theta).any() and np.isnan(theta[labels > 0]).any()
    # hitgeom reads its spacing back
    from hitgeom.measure.io import read_labels

    _, sp = read_labels(out / "cells.ome.tif")
    np.testing.assert_allclose(sp, spacing, rtol=1e-9)


def test_cell_values_image_is_a_lookup_by_label():
    labels = np.array([[[0, 1, 2, 9], [2, 2, 7, -3]]], dtype=np.int64)
    cells = pd.DataFrame({"label": [7, 1, 2], "v": [np.nan, 1.5, 2.5], "flag": [True, False, True]})
    img = measure.cell_values_image(labels, cells, ["v", "flag"])
    nan = np.nan
    np.testing.assert_array_equal(img[0, 0], [[nan, 1.5, 2.5, nan], [2.5, 2.5, nan, nan]])
    np.testing.assert_array_equal(img[1, 0], [[nan, 0, 1, nan], [1, 1, 1, nan]])
    # labels far beyond any table size (2**40) map the same way, without a table of that size
    big = cell_values_image(labels * 2**40, cells.assign(label=cells["label"] * 2**40), ["v", "flag"])
    np.testing.assert_array_equal(big, img)
    with pytest.raises(ValueError, match="no column 'nope'"):
        cell_values_image(labels, cells, ["nope"])
    with pytest.raises(ValueError, match="not numeric"):
        cell_values_image(labels, cells.assign(t="A"), ["t"])


def test_cell_image_of_a_simulated_tissue_is_a_one_line_error(tmp_path, capsys):
    from hitgeom import data

    pts, box = data.random_points(64, seed=1)
    np.savez(tmp_path / "t.npz", positions=pts, types=np.arange(64) % 2, box=box)
    assert main(["measure", str(tmp_path / "t.npz"), "-o", str(tmp_path / "o"), "--cell-image", "--n-boot", "10"]) == 2
    assert "label stack" in one_line(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()
