"""Reading segmented label volumes and their voxel spacing from files.

Formats: TIFF (tifffile; spacing from OME or ImageJ metadata, in their units; Cellpose's
``*_masks.tif``, which record no spacing, and stacks written one 2D plane at a time), HDF5 (PlantSeg's
convention: dataset ``label`` or ``segmentation``, attribute ``element_size_um``), zarr /
OME-Zarr (the NGFF ``labels/NAME`` layout included), .npy (Cellpose's ``*_seg.npy`` too) and
.npz (arrays ``labels`` and optionally ``spacing``). Spacing is returned in micrometres. Arrays on disk (HDF5, zarr, .npy) are
returned lazily so that large volumes are read slab by slab.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SUPPORTED = ".tif, .tiff, .h5, .hdf5, .zarr, .npy, .npz"
_NAMES = ("label", "labels", "segmentation")


#: micrometres per unit, for the unit names OME, OME-Zarr (UDUNITS) and ImageJ write
_UM_PER_UNIT = {
    "nm": 1e-3, "nanometer": 1e-3, "nanometre": 1e-3,
    "um": 1.0, "\u00b5m": 1.0, "\u03bcm": 1.0, "micron": 1.0, "microns": 1.0, "micrometer": 1.0,
    "micrometre": 1.0, "\\u00b5m": 1.0,
    "mm": 1e3, "millimeter": 1e3, "millimetre": 1e3,
    "cm": 1e4, "centimeter": 1e4, "m": 1e6, "meter": 1e6, "metre": 1e6,
    "\u00e5": 1e-4, "a": 1e-4, "angstrom": 1e-4, "pm": 1e-6, "picometer": 1e-6,
}


def um_per_unit(unit) -> float:
    """Micrometres in one ``unit`` (a length unit name as OME, OME-Zarr or ImageJ write it).

    Raises
    ------
    ValueError
        For a unit that is not a length (``pixel`` means the file is not calibrated).
    """
    key = str(unit).strip().lower()
    if key in _UM_PER_UNIT:
        return _UM_PER_UNIT[key]
    raise ValueError(f"the file gives its voxel size in {unit!r}, which is not a length unit hitgeom knows; "
                     "give the spacing in micrometres with --spacing DZ DY DX")


def _spacing_or_none(values):
    if values is None:
        return None
    s = np.asarray(values, dtype=float).ravel()
    return s[-3:] if s.size >= 3 else None


def _plane_stack(tf):
    """Page keys that read a stack written one 2D plane at a time (each page its own series, as a
    plain ``TiffWriter.write`` per plane gives: Cellpose-style ``*_masks.tif`` exports, per-plane
    label writers) as one (Z, Y, X) volume; None (the first series) otherwise."""
    series = tf.series
    if len(series) < 2 or tf.is_ome or tf.is_imagej or len(series[0].shape) != 2:
        return None
    first = series[0]
    if all(tuple(s.shape) == tuple(first.shape) and s.dtype == first.dtype and len(s.pages) == 1 for s in series):
        return range(len(tf.pages))
    return None


def _tiff(path: Path):
    import tifffile

    with tifffile.TiffFile(path) as tf:
        try:
            arr = tf.asarray(key=_plane_stack(tf))
        except Exception as exc:  # zlib.error, struct.error, ...: a truncated or corrupt file
            raise ValueError(f"cannot decode {path.name} ({type(exc).__name__}: {exc}): the file is truncated "
                             "or corrupt; copy or export it again") from None
        spacing = None
        if tf.is_ome and tf.ome_metadata:
            import re

            meta = tf.ome_metadata
            got = {}
            for ax in "ZYX":
                m = re.search(rf'PhysicalSize{ax}="([0-9.eE+-]+)"', meta)
                if m:
                    u = re.search(rf'PhysicalSize{ax}Unit="([^"]+)"', meta)
                    # OME's default unit is the micrometre
                    got[ax] = float(m.group(1)) * (um_per_unit(u.group(1)) if u else 1.0)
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
                unit = ij.get("unit", "micron")
                if dx and dy and str(unit).strip().lower() not in ("pixel", "pixels", ""):
                    spacing = np.array([float(ij["spacing"]), dy, dx]) * um_per_unit(unit)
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


def _ome_zarr_spacing(multiscales):
    """(dz, dy, dx) in micrometres from OME-Zarr ``multiscales`` metadata (the first dataset's
    scale, its spatial axes picked by name and converted from their unit), or None."""
    if not multiscales:
        return None
    ms = multiscales[0]
    scale = None
    for tr in [*ms.get("coordinateTransformations", []), *ms["datasets"][0].get("coordinateTransformations", [])]:
        if tr.get("type") == "scale":
            scale = np.asarray(tr["scale"], float) * (scale if scale is not None else 1.0)
    if scale is None:
        return None
    axes = ms.get("axes")
    if not axes:
        return _spacing_or_none(scale)
    named = [a if isinstance(a, dict) else {"name": a} for a in axes]
    got = {}
    for a, v in zip(named, scale):
        name = str(a.get("name", "")).lower()
        if name in ("z", "y", "x"):
            got[name] = v * (um_per_unit(a["unit"]) if a.get("unit") else 1.0)
    return np.array([got["z"], got["y"], got["x"]]) if len(got) == 3 else None


def _zarr(path: Path, dataset):
    import zarr

    node = zarr.open(str(path), mode="r")
    if dataset:
        if dataset not in node:
            raise ValueError(f"{path} has no {dataset!r}; name the label array or group with --dataset")
        node = node[dataset]
    elif not hasattr(node, "shape") and "labels" in node and not hasattr(node["labels"], "shape"):
        # the NGFF layout: an image with its segmentation(s) under labels/NAME/
        names = list(node["labels"].attrs.get("labels") or []) or sorted(node["labels"].group_keys())
        if len(names) > 1:
            raise ValueError(f"{path} holds {len(names)} label images ({', '.join(names)}): name one with "
                             f"--dataset labels/{names[0]}")
        if names:
            node = node["labels"][names[0]]
    spacing = None
    if hasattr(node, "shape"):
        arr = node
    else:
        ms = node.attrs.get("multiscales")
        if ms:  # OME-Zarr: the full-resolution dataset and its scale
            arr = node[ms[0]["datasets"][0]["path"]]
            spacing = _ome_zarr_spacing(ms)
        else:
            names = [n for n in (*_NAMES, "0") if n in node and hasattr(node[n], "shape")]
            if not names:
                raise ValueError(f"{path} holds no label array ({', '.join(_NAMES)}, 0); name one with --dataset")
            arr = node[names[0]]
    if spacing is None:
        spacing = _spacing_or_none(arr.attrs.get("element_size_um"))
    return arr, spacing


def _cellpose(path: Path):
    """The ``masks`` of a Cellpose ``*_seg.npy`` (a pickled dict: read only because the name
    says it is Cellpose's; Cellpose records no voxel spacing)."""
    d = np.load(path, allow_pickle=True)
    if d.dtype == object and d.shape == ():
        d = d.item()
    if not isinstance(d, dict) or "masks" not in d:
        raise ValueError(f"{path.name} is not a Cellpose segmentation (no 'masks' in it)")
    return np.asarray(d["masks"])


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
            if path.name.endswith("_seg.npy"):
                return _cellpose(path), None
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
