"""napari readers: label stacks that hitgeom reads, and hitgeom's measure output directories.

Stacks are read by :func:`hitgeom.measure.io.read_labels` (the same reader as the command
line: OME / ImageJ spacing with units, HDF5, zarr / OME-Zarr, .npy, Cellpose ``*_seg.npy`` and
``*_masks.tif``), returned with their voxel spacing as the layer's scale (z, y, x, um).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

#: what the stack reader accepts (hitgeom.measure.io's formats)
STACK_SUFFIXES = (".tif", ".tiff", ".h5", ".hdf5", ".zarr", ".npy", ".npz")
#: files of a measure output directory that the directory reader uses
OUTPUT_FILES = ("cells.csv", "cells.ome.tif", "signatures.json")


def get_reader(path):
    """The reader for ``path`` (npe2 ``napari_get_reader``), or None when it is not for hitgeom."""
    if isinstance(path, (list, tuple)):
        if len(path) != 1:
            return None
        path = path[0]
    p = Path(path)
    if p.is_dir() and p.suffix.lower() != ".zarr":
        return read_output if is_output_dir(p) else None
    if p.suffix.lower() in STACK_SUFFIXES:
        return read_stack
    return None


def is_output_dir(path) -> bool:
    """True for a directory ``hitgeom measure`` wrote (cells.csv or cells.ome.tif in it)."""
    p = Path(path)
    return p.is_dir() and ((p / "cells.csv").exists() or (p / "cells.ome.tif").exists())


def layer_name(path) -> str:
    """``stack`` for ``stack.ome.tif``, ``stack.tif``, ``stack.zarr`` ..."""
    name = Path(path).name.rstrip("/")
    for ext in (".ome.tiff", ".ome.tif", ".ome.zarr"):
        if name.lower().endswith(ext):
            return name[: -len(ext)]
    return Path(name).stem


def _ome_channel_names(path) -> list:
    import tifffile

    try:
        with tifffile.TiffFile(path) as tf:
            meta = tf.ome_metadata if tf.is_ome else None
    except Exception:
        return []
    return re.findall(r'<Channel\b[^>]*\bName="([^"]*)"', meta or "")


def _stack_layers(path, data, spacing, *, name=None, features=None):
    name = name or layer_name(path)
    meta = {"source_path": str(path), "spacing_recorded": spacing is not None}
    dtype = np.dtype(data.dtype)
    if np.issubdtype(dtype, np.integer) and data.ndim in (2, 3):
        kw = {"name": name, "metadata": meta}
        if spacing is not None:
            kw["scale"] = tuple(float(v) for v in np.asarray(spacing)[-data.ndim:])
        if features is not None:
            kw["features"] = features
        return [(data, kw, "labels")]
    # not a label image: an image (a per-cell value image CZYX, one channel per column)
    kw = {"metadata": meta}
    if spacing is not None:
        kw["scale"] = tuple(float(v) for v in np.asarray(spacing)[-3:])
    if data.ndim == 4:
        names = _ome_channel_names(path) if str(path).lower().endswith((".tif", ".tiff")) else []
        if len(names) != data.shape[0]:
            names = [f"{name} [{c}]" for c in range(data.shape[0])]
        kw.update({"channel_axis": 0, "name": names, "colormap": "viridis",
                   "visible": [c == 0 for c in range(data.shape[0])]})
    else:
        kw["name"] = name
    return [(data, kw, "image")]


def read_stack(path):
    """Layers of a label stack: a Labels layer (an Image layer for non-integer data), its scale
    the spacing the file records (none when it records none: give the spacing in the widget)."""
    from ..measure.io import read_labels

    p = Path(path[0] if isinstance(path, (list, tuple)) else path)
    data, spacing = read_labels(p)
    return _stack_layers(p, data, spacing)


def _find_stack(out: Path, stack):
    """The stack a measure output was computed from (signatures.json ``_meta.stack``): as
    recorded, or relative to the output directory and its parent."""
    if not stack:
        return None
    s = Path(stack)
    for cand in ((s,) if s.is_absolute() else (s, out / s, out.parent / s, out.parent / s.name)):
        if cand.exists():
            return cand
    return None


def read_output(path):
    """Layers of a ``hitgeom measure`` output directory: the measured stack as a Labels layer
    with cells.csv as its features (one row per label: hover a cell to read its values), and
    the channels of cells.ome.tif (one per per-cell column) as Image layers when it is there."""
    import pandas as pd

    from ..measure.io import read_labels

    out = Path(path[0] if isinstance(path, (list, tuple)) else path)
    record = {}
    if (out / "signatures.json").exists():
        record = json.loads((out / "signatures.json").read_text()).get("_meta", {})
    layers = []
    stack = _find_stack(out, record.get("stack"))
    if stack is not None and (out / "cells.csv").exists():
        data, spacing = read_labels(stack, dataset=record.get("dataset"))
        if record.get("spacing_zyx"):
            spacing = np.asarray(record["spacing_zyx"], float)
        cells = pd.read_csv(out / "cells.csv")
        features = cells.assign(index=cells["label"].astype(np.int64))
        layers += _stack_layers(stack, data, spacing, features=features)
    image = out / "cells.ome.tif"
    if image.exists():
        data, spacing = read_labels(image)
        if spacing is None and record.get("spacing_zyx"):
            spacing = np.asarray(record["spacing_zyx"], float)
        layers += _stack_layers(image, data, spacing)
    if not layers:
        where = f"its stack {record['stack']!r} is not found" if record.get("stack") else "no stack is recorded"
        raise ValueError(f"{out} holds no cells.ome.tif and {where}: open the stack itself, or write the per-cell "
                         "image with hitgeom measure --cell-image")
    return layers
