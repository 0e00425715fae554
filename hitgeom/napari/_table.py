"""Per-cell tables and label-aligned value images (no napari or Qt here)."""

from __future__ import annotations

import numpy as np
import pandas as pd

#: per-cell columns offered for colouring, in this order (those the table has)
COLOUR_COLUMNS = ("shape_index", "nematic", "theta_deg", "elongation", "registry", "height_l0", "volume", "area",
                  "solidity", "volume_ratio", "pieces", "interface", "bulk", "excluded", "flagged")


def cell_table(tissue) -> pd.DataFrame:
    """The per-cell table of ``tissue`` (:func:`hitgeom.measure.cell_table`, ``cells.csv`` of
    ``hitgeom measure``)."""
    from ..measure import cell_table as table

    return table(tissue)


def colour_columns(table: pd.DataFrame) -> list:
    """The columns of ``table`` that cells can be coloured by (numeric or boolean, at least one
    finite value), the signatures first."""
    def usable(c):
        v = table[c]
        if v.dtype == bool:
            return True
        return np.issubdtype(v.dtype, np.number) and np.isfinite(v.to_numpy(float)).any()

    return [c for c in COLOUR_COLUMNS if c in table.columns and usable(c)]


def lookup_image(labels, keys, values) -> np.ndarray:
    """A float32 image of ``labels``' shape holding ``values[i]`` on the voxels of label
    ``keys[i]`` and NaN elsewhere (background, labels not in ``keys``): one channel of
    :func:`hitgeom.measure.cell_values_image`, for a (Z, Y, X) or (Y, X) label array.

    Parameters
    ----------
    labels : (Z, Y, X) or (Y, X) integer array-like
    keys : (K,) integer array-like
        Label values.
    values : (K,) float array-like
        The value of each label (booleans become 0 / 1).
    """
    from ..measure import cell_values_image

    keys, vals = np.asarray(keys), np.asarray(values)
    if keys.shape != vals.shape or keys.ndim != 1:
        raise ValueError(f"keys and values must be two 1D arrays of one length; got {keys.shape} and {vals.shape}")
    planar = len(labels.shape) == 2
    image = cell_values_image(np.asarray(labels)[None] if planar else labels,
                              pd.DataFrame({"label": keys, "value": vals.astype(float)}), ["value"])[0]
    return image[0] if planar else image
