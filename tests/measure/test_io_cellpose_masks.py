"""Cellpose's label TIFFs (``NAME_cp_masks.tif`` / ``_masks.tif``): 3D uint16 written by
tifffile, with no spacing, or written one plane at a time."""

import numpy as np
import pytest

from hitgeom import data, measure
from hitgeom.measure.io import read_labels


@pytest.fixture(scope="module")
def bilayer():
    """A small rasterised bilayer: uint16 labels (Cellpose's dtype) and its types."""
    points, box = data.random_points(64, seed=3)
    labels, spacing = data.rasterize(points, box, voxels_per_l0=6)
    types = {i + 1: "AB"[int(points[i, 2] > box[2] / 2)] for i in range(len(points))}
    return labels.astype(np.uint16), spacing, types


def test_cellpose_3d_masks_tif_reads_as_labels_without_spacing(tmp_path, bilayer):
    import tifffile

    labels, spacing, types = bilayer
    p = tmp_path / "embryo_cp_masks.tif"
    tifffile.imwrite(p, labels, compression="zlib")  # what cellpose.io.imsave writes for a 3D run
    arr, sp = read_labels(p)
    assert sp is None  # Cellpose records no voxel size: it is given (--spacing DZ DY DX)
    assert arr.dtype == np.uint16
    np.testing.assert_array_equal(arr, labels)
    tissue = measure.from_labels(arr, spacing, types=types)
    assert len(tissue.cells) == len(np.unique(labels[labels > 0]))


def test_masks_written_plane_by_plane_read_as_one_volume(tmp_path, bilayer):
    import tifffile

    labels = bilayer[0]
    p = tmp_path / "embryo_masks.tif"
    with tifffile.TiffWriter(p) as tw:  # one series per 2D plane
        for plane in labels:
            tw.write(plane)
    arr, sp = read_labels(p)
    assert sp is None
    np.testing.assert_array_equal(arr, labels)


def test_masks_tif_without_spacing_asks_for_it(tmp_path, bilayer, capsys):
    import tifffile

    from hitgeom.cli import main

    labels, _, types = bilayer
    p = tmp_path / "embryo_cp_masks.tif"
    tifffile.imwrite(p, labels)
    csv = tmp_path / "types.csv"
    csv.write_text("label,type\n" + "".join(f"{k},{v}\n" for k, v in types.items()))
    assert main(["measure", str(p), "--types", str(csv), "-o", str(tmp_path / "out")]) == 2
    assert "--spacing" in capsys.readouterr().err
