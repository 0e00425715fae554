"""Per-cell values as a label-aligned image: each voxel holds the value of its cell.

A result where biologists look: the channels open in Fiji or napari on top of the segmentation
they came from, one channel per per-cell signature (``cells.ome.tif`` of ``hitgeom measure
--cell-image``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: the per-cell signature columns of ``cells.csv`` that become channels by default
SIGNATURE_COLUMNS = ("shape_index", "theta_deg", "nematic", "elongation", "registry", "height_l0")

#: the OME name of a length unit hitgeom reports (``Tissue.unit``)
_OME_UNIT = {"um": "µm", "µm": "µm", "nm": "nm", "mm": "mm", "m": "m"}


def _columns(cells, columns):
    if columns is None:
        columns = [c for c in SIGNATURE_COLUMNS if c in cells.columns]
    columns = list(columns)
    missing = [c for c in columns if c not in cells.columns]
    if missing:
        raise ValueError(f"the cell table has no column {', '.join(map(repr, missing))}; it has: "
                         f"{', '.join(map(str, cells.columns))}")
    if "label" not in cells.columns:
        raise ValueError("the cell table needs a 'label' column (the label of each cell in the image)")
    if not columns:
        raise ValueError("no columns to make channels of")
    return columns


def _table(cells, columns):
    """Sorted labels (K,) int64 and their values (K + 1, C) float32, the last row NaN (any
    voxel whose label is not a cell: background, unknown labels)."""
    keys = cells["label"].to_numpy().astype(np.int64)
    order = np.argsort(keys, kind="stable")
    keys = keys[order]
    if keys.size > 1 and np.any(keys[1:] == keys[:-1]):
        raise ValueError("the cell table lists a label twice: one row per cell")
    vals = np.full((keys.size + 1, len(columns)), np.nan, dtype=np.float32)
    for j, c in enumerate(columns):
        try:
            v = pd.to_numeric(cells[c].astype(float) if cells[c].dtype == bool else cells[c], errors="raise")
        except (ValueError, TypeError):
            raise ValueError(f"column {c!r} is not numeric: only numbers (or booleans) make a channel") from None
        vals[:-1, j] = v.to_numpy(dtype=np.float64, na_value=np.nan)[order]
    return keys, vals


class _Rows:
    """Label -> row of the value table, vectorised: a lookup table indexed by label when the labels
    are compact, a sorted search otherwise (no table is sized by a large label value)."""

    def __init__(self, keys):
        self.keys = keys
        self.missing = keys.size  # the NaN row
        self.lut = None
        if keys.size and keys[0] >= 0 and keys[-1] < 4 * keys.size + 4096:
            self.lut = np.full(int(keys[-1]) + 2, self.missing, dtype=np.int64)  # last entry: beyond the largest
            self.lut[keys] = np.arange(keys.size)

    def __call__(self, block) -> np.ndarray:
        block = np.asarray(block).astype(np.int64, copy=False)
        if self.keys.size == 0:
            return np.full(block.shape, self.missing, dtype=np.int64)
        if self.lut is not None:
            return self.lut[np.clip(block, -1, self.lut.size - 1)]  # negative and too large: the NaN row
        idx = np.clip(np.searchsorted(self.keys, block), 0, self.keys.size - 1)
        return np.where(self.keys[idx] == block, idx, self.missing)


def _prepared(labels, cells, columns):
    """(columns, value table, label -> row lookup, volume shape), checked."""
    columns = _columns(cells, columns)
    keys, vals = _table(cells, columns)
    shape = tuple(labels.shape)
    if len(shape) != 3:
        raise ValueError(f"labels must be a (Z, Y, X) volume; got shape {shape}")
    return columns, vals, _Rows(keys), shape


def cell_values_image(labels, cells, columns=None) -> np.ndarray:
    """The per-cell values of ``cells`` painted onto the voxels of their labels.

    Parameters
    ----------
    labels : (Z, Y, X) integer array-like
        The segmentation (numpy, HDF5 or zarr; read one plane at a time).
    cells : pandas.DataFrame
        One row per cell with a ``label`` column (``cells.csv`` of ``hitgeom measure``).
    columns : sequence of str, optional
        The columns to paint, one channel each (default: the per-cell signatures the table has,
        :data:`SIGNATURE_COLUMNS`).

    Returns
    -------
    (C, Z, Y, X) float32 ndarray
        Channel ``c`` holds ``cells[columns[c]]`` of the voxel's label; NaN on background, on
        labels the table does not list and where a cell has no value (booleans become 0 / 1).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> labels = np.array([[[0, 1, 2], [2, 2, 7]]])
    >>> cells = pd.DataFrame({"label": [1, 2, 7], "shape_index": [5.5, 5.8, np.nan]})
    >>> cell_values_image(labels, cells, ["shape_index"])[0, 0]
    array([[nan, 5.5, 5.8],
           [5.8, 5.8, nan]], dtype=float32)
    """
    columns, vals, rows, shape = _prepared(labels, cells, columns)
    out = np.empty((len(columns), *shape), dtype=np.float32)
    for z in range(shape[0]):
        r = rows(labels[z])
        for j in range(len(columns)):
            out[j, z] = vals[r, j]
    return out


def write_cell_image(path, labels, cells, columns=None, *, spacing, unit: str = "um") -> list:
    """Write :func:`cell_values_image` as an OME-TIFF (axes CZYX, float32, zlib), one plane at a
    time, with the voxel spacing and unit in its OME metadata and the column names as channel
    names. Returns the channel names.

    Parameters
    ----------
    path : path
        The file to write (``.ome.tif``).
    labels, cells, columns
        As for :func:`cell_values_image`.
    spacing : (3,) float
        (dz, dy, dx) of the stack, in ``unit``.
    unit : str
        The length unit of ``spacing`` (``um`` is written as OME's ``µm``).
    """
    import tifffile

    columns, vals, rows, shape = _prepared(labels, cells, columns)
    spacing = [float(v) for v in np.asarray(spacing, float).ravel()]
    if len(spacing) != 3:
        raise ValueError(f"spacing must be (dz, dy, dx); got {spacing}")
    u = _OME_UNIT.get(str(unit), str(unit))

    if np.prod(shape) <= 2**28:  # the row of every voxel, computed once (4 bytes a voxel)
        table = np.empty(shape, dtype=np.int32)
        for z in range(shape[0]):
            table[z] = rows(labels[z])
        row_of = table.__getitem__
    else:  # a very large stack: look each plane up again for each channel rather than hold them
        def row_of(z):
            return rows(labels[z])

    def planes():
        for j in range(len(columns)):
            for z in range(shape[0]):
                yield vals[row_of(z), j]

    meta = {"axes": "CZYX", "Channel": {"Name": list(columns)},
            "PhysicalSizeZ": spacing[0], "PhysicalSizeY": spacing[1], "PhysicalSizeX": spacing[2],
            "PhysicalSizeZUnit": u, "PhysicalSizeYUnit": u, "PhysicalSizeXUnit": u}
    tifffile.imwrite(path, planes(), shape=(len(columns), *shape), dtype=np.float32, ome=True,
                     compression="zlib", metadata=meta)
    return columns
