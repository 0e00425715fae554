"""Label volumes and their spacing from TIFF, HDF5, zarr and numpy files."""

import numpy as np
import pytest

from hitgeom.measure.io import read_labels

LAB = (np.arange(4 * 5 * 6).reshape(4, 5, 6) % 7).astype(np.uint16)


def test_imagej_tiff_spacing(tmp_path):
    import tifffile

    p = tmp_path / "a.tif"
    tifffile.imwrite(p, LAB, imagej=True, resolution=(1 / 0.2, 1 / 0.25), metadata={"spacing": 0.7, "axes": "ZYX"})
    arr, sp = read_labels(p)
    np.testing.assert_array_equal(np.asarray(arr), LAB)
    np.testing.assert_allclose(sp, [0.7, 0.25, 0.2], rtol=1e-6)


def test_ome_tiff_uint32_spacing(tmp_path):
    import tifffile

    p = tmp_path / "a.ome.tif"
    tifffile.imwrite(p, LAB.astype(np.uint32), ome=True,
                     metadata={"axes": "ZYX", "PhysicalSizeZ": 0.5, "PhysicalSizeY": 0.1, "PhysicalSizeX": 0.12})
    arr, sp = read_labels(p)
    assert np.asarray(arr).dtype == np.uint32
    np.testing.assert_allclose(sp, [0.5, 0.1, 0.12])


def test_plain_tiff_has_no_spacing(tmp_path):
    import tifffile

    p = tmp_path / "a.tiff"
    tifffile.imwrite(p, LAB, photometric="minisblack")
    assert read_labels(p)[1] is None


def test_hdf5_plantseg_convention(tmp_path):
    import h5py

    p = tmp_path / "a.h5"
    with h5py.File(p, "w") as f:
        d = f.create_dataset("segmentation", data=LAB)
        d.attrs["element_size_um"] = (0.3, 0.1, 0.1)
    arr, sp = read_labels(p)
    np.testing.assert_array_equal(arr[:], LAB)
    np.testing.assert_allclose(sp, [0.3, 0.1, 0.1])
    with pytest.raises(ValueError, match="no dataset raw.*holds: segmentation"):
        read_labels(p, dataset="raw")


def test_zarr_and_ome_zarr(tmp_path):
    import zarr

    p = tmp_path / "a.zarr"
    z = zarr.open(str(p), mode="w", shape=LAB.shape, dtype=LAB.dtype, chunks=(2, 5, 6))
    z[:] = LAB
    z.attrs["element_size_um"] = [1.0, 0.5, 0.5]
    arr, sp = read_labels(p)
    np.testing.assert_array_equal(arr[:], LAB)
    np.testing.assert_allclose(sp, [1.0, 0.5, 0.5])
    g = zarr.open_group(str(tmp_path / "b.zarr"), mode="w")
    g.create_array("0", data=LAB, chunks=(2, 5, 6))
    g.attrs["multiscales"] = [{"datasets": [{"path": "0", "coordinateTransformations": [
        {"type": "scale", "scale": [2.0, 0.2, 0.2]}]}]}]
    arr, sp = read_labels(tmp_path / "b.zarr")
    np.testing.assert_allclose(sp, [2.0, 0.2, 0.2])


def test_numpy_files(tmp_path):
    np.save(tmp_path / "a.npy", LAB)
    arr, sp = read_labels(tmp_path / "a.npy")
    assert sp is None and np.array_equal(arr, LAB)
    np.savez(tmp_path / "b.npz", labels=LAB, spacing=[1.0, 2.0, 3.0])
    arr, sp = read_labels(tmp_path / "b.npz")
    np.testing.assert_allclose(sp, [1, 2, 3])


def test_wrong_files(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_labels(tmp_path / "none.tif")
    (tmp_path / "x.png").write_bytes(b"not an image")
    with pytest.raises(ValueError, match="unsupported file type .png"):
        read_labels(tmp_path / "x.png")
    (tmp_path / "bad.h5").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="cannot read"):
        read_labels(tmp_path / "bad.h5")


@pytest.mark.parametrize("unit,factor", [("nm", 1e-3), ("µm", 1.0), ("mm", 1e3)])
def test_ome_tiff_units_are_converted_to_micrometres(tmp_path, unit, factor):
    import tifffile

    p = tmp_path / "a.ome.tif"
    tifffile.imwrite(p, LAB.astype(np.uint32), ome=True,
                     metadata={"axes": "ZYX", "PhysicalSizeZ": 500, "PhysicalSizeZUnit": unit,
                               "PhysicalSizeY": 100, "PhysicalSizeYUnit": unit,
                               "PhysicalSizeX": 120, "PhysicalSizeXUnit": unit})
    np.testing.assert_allclose(read_labels(p)[1], np.array([500, 100, 120]) * factor)


@pytest.mark.parametrize("unit,factor", [("nm", 1e-3), ("micron", 1.0), ("\\u00B5m", 1.0), ("mm", 1e3)])
def test_imagej_units_are_converted_to_micrometres(tmp_path, unit, factor):
    import tifffile

    p = tmp_path / "a.tif"
    tifffile.imwrite(p, LAB, imagej=True, resolution=(1 / 200, 1 / 250),
                     metadata={"spacing": 700, "unit": unit, "axes": "ZYX"})
    np.testing.assert_allclose(read_labels(p)[1], np.array([700, 250, 200]) * factor, rtol=1e-6)


def test_imagej_uncalibrated_pixels_have_no_spacing(tmp_path):
    import tifffile

    p = tmp_path / "a.tif"
    tifffile.imwrite(p, LAB, imagej=True, metadata={"spacing": 1.0, "unit": "pixel", "axes": "ZYX"})
    assert read_labels(p)[1] is None


def test_ome_zarr_axes_units_and_ngff_labels(tmp_path):
    """The NGFF layout napari and ome-zarr write: an image with its segmentation under
    labels/NAME/0, the scale given per axis (t, c, z, y, x) with UDUNITS names."""
    import zarr

    root = zarr.open_group(str(tmp_path / "img.zarr"), mode="w")
    root.create_array("0", data=np.zeros((1, 4, 5, 6), np.uint8))
    lab = root.create_group("labels")
    lab.attrs["labels"] = ["cells"]
    cells = lab.create_group("cells")
    cells.create_array("0", data=LAB, chunks=(2, 5, 6))
    cells.attrs["multiscales"] = [{
        "axes": [{"name": "z", "type": "space", "unit": "nanometer"},
                 {"name": "y", "type": "space", "unit": "micrometer"},
                 {"name": "x", "type": "space", "unit": "micrometer"}],
        "datasets": [{"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [1500.0, 0.3, 0.3]}]}]}]
    arr, sp = read_labels(tmp_path / "img.zarr")
    np.testing.assert_array_equal(arr[:], LAB)
    np.testing.assert_allclose(sp, [1.5, 0.3, 0.3])


def test_unknown_unit_is_a_clear_error(tmp_path):
    import tifffile

    p = tmp_path / "a.ome.tif"
    tifffile.imwrite(p, LAB.astype(np.uint32), ome=True,
                     metadata={"axes": "ZYX", "PhysicalSizeZ": 1, "PhysicalSizeZUnit": "parsec",
                               "PhysicalSizeY": 1, "PhysicalSizeX": 1})
    with pytest.raises(ValueError, match="'parsec'.*--spacing"):
        read_labels(p)


def test_cellpose_seg_npy(tmp_path):
    p = tmp_path / "img_seg.npy"
    np.save(p, {"masks": LAB, "outlines": LAB * 0, "filename": "img.tif"}, allow_pickle=True)
    arr, sp = read_labels(p)
    np.testing.assert_array_equal(arr, LAB)
    assert sp is None
    np.save(tmp_path / "x_seg.npy", {"flows": 1}, allow_pickle=True)
    with pytest.raises(ValueError, match="not a Cellpose segmentation"):
        read_labels(tmp_path / "x_seg.npy")


def test_truncated_compressed_tiff_is_a_clear_error(tmp_path):
    import tifffile

    p = tmp_path / "a.ome.tif"
    big = np.random.default_rng(0).integers(0, 50000, (8, 64, 64)).astype(np.uint16)
    tifffile.imwrite(p, big, ome=True, compression="zlib", metadata={"axes": "ZYX"})
    data = p.read_bytes()
    cut = tmp_path / "cut.ome.tif"
    cut.write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(ValueError, match="truncated or corrupt"):
        read_labels(cut)
