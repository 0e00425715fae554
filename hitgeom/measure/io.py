"""Reading segmented label volumes and their voxel spacing from files.

Formats: TIFF (tifffile; spacing from OME or ImageJ metadata), HDF5 (PlantSeg's convention:
dataset ``label`` or ``segmentation``, attribute ``element_size_um``), zarr / OME-Zarr, .npy and
.npz (arrays ``labels`` and optionally ``spacing``). Arrays on disk (HDF5, zarr, .npy) are
returned lazily so that large volumes are read slab by slab.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SUPPORTED = ".tif, .tiff, .h5, .hdf5, .zarr, .npy, .npz"
_NAMES = ("label", "labels", "segmentation")


def _spacing_or_none(values):
    if values is None:
        return None
    s = np.asarray(values, dtype=float).ravel()
    return s[-3:] if s.size >= 3 else None


def _tiff(path: Path):
    import tifffile

    with tifffile.TiffFile(path) as tf:
        arr = tf.asarray()
        spacing = None
        if tf.is_ome and tf.ome_metadata:
            import re

            meta = tf.ome_metadata
            got = {}
            for ax in "ZYX":
                m = re.search(rf'PhysicalSize{ax}="([0-9.eE+-]+)"', meta)
                if m:
                    got[ax] = float(m.group(1))
            if len(got) == 3:
                spacing = np.array([got["Z"], got["Y"], got["X"]])
        if spacing is None and tf.is_imagej and tf.imagej_metadata:
            ij = tf.imagej_metadata
            page = tf.pages[0]
            tags = page.tags
            if "spacing" in ij and "XResolution" in tags and "YResolution" in tags:
                xr = tags["XResolution"].value
                yr = tags["YResolution"].value
                dx = xr[1] / xr[0] if xr[0] else None
                dy = yr[1] / yr[0] if yr[0] else None
                if dx and dy:
                    spacing = np.array([float(ij["spacing"]), dy, dx])
    return arr, spacing


def _hdf5(path: Path, dataset):
    import h5py

    f = h5py.File(path, "r")
    names = [dataset] if dataset else [n for n in _NAMES if n in f]
    if not names or names[0] not in f:
        have = ", ".join(f.keys())
        f.close()
        raise ValueError(
            f"{path} has no dataset {names[0] if dataset else ' / '.join(_NAMES)}; it holds: {have}; "
            "name the labels with --dataset"
        )
    ds = f[names[0]]
    spacing = _spacing_or_none(ds.attrs.get("element_size_um", f.attrs.get("element_size_um")))
    return ds, spacing


def _zarr(path: Path, dataset):
    import zarr

    node = zarr.open(str(path), mode="r")
    spacing = None
    if hasattr(node, "shape"):
        arr = node
    else:
        names = [dataset] if dataset else [n for n in (*_NAMES, "0") if n in node]
        if not names:
            raise ValueError(f"{path} holds no label array ({', '.join(_NAMES)}, 0); name one with --dataset")
        arr = node[names[0]]
        ms = node.attrs.get("multiscales")
        if ms:  # OME-Zarr: the first dataset's scale transform
            for tr in ms[0]["datasets"][0].get("coordinateTransformations", []):
                if tr.get("type") == "scale":
                    spacing = _spacing_or_none(tr["scale"])
    if spacing is None:
        spacing = _spacing_or_none(arr.attrs.get("element_size_um"))
    return arr, spacing


def read_labels(path, *, dataset: str | None = None):
    """Read a label volume and the voxel spacing stored with it.

    Returns
    -------
    labels : array-like (Z, Y, X)
    spacing : (3,) ndarray or None
        (dz, dy, dx) when the file records it.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such file: {path}")
    suffix = path.suffix.lower()
    try:
        if suffix in (".tif", ".tiff"):
            return _tiff(path)
        if suffix in (".h5", ".hdf5"):
            return _hdf5(path, dataset)
        if suffix == ".zarr":
            return _zarr(path, dataset)
        if suffix == ".npy":
            return np.load(path, mmap_mode="r"), None
        if suffix == ".npz":
            with np.load(path) as d:
                keys = [k for k in (dataset, *_NAMES) if k and k in d]
                if not keys:
                    if len(d.files) != 1:
                        raise ValueError(f"{path} holds {d.files}: name the labels with --dataset")
                    keys = d.files
                return d[keys[0]], _spacing_or_none(d["spacing"]) if "spacing" in d else None
    except (OSError, KeyError) as exc:
        raise ValueError(f"cannot read {path} as a label volume: {exc}") from None
    raise ValueError(f"{path.name}: unsupported file type {suffix or '(none)'}; supported: {SUPPORTED}")
