"""Every per-cell signature in one table (``cells.csv`` of ``hitgeom measure``)."""

from __future__ import annotations

import pandas as pd

from . import signatures as sig
from .tissue import Tissue


def cell_table(tissue: Tissue, *, normals: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per cell: the tissue's cell table (measurements, quality flags) joined on ``label``
    with the per-cell signatures: ``interface`` / ``bulk`` / ``excluded``, ``shape_index`` and
    ``surface_reliable``; for interface cells the orientation to the local interface normal
    (``theta_deg``, ``nematic`` = (3 cos^2 - 1) / 2, ``elongation``), ``registry`` and
    ``height_l0``. NaN where a signature does not apply (bulk and excluded cells).

    Parameters
    ----------
    tissue : Tissue
    normals : DataFrame, optional
        :func:`~hitgeom.measure.interface_normals` of the tissue, if already computed.
    """
    normals = sig.interface_normals(tissue) if normals is None else normals
    shape = sig.shape_index(tissue)
    cols = [c for c in ("label", "interface", "bulk", "excluded", "shape_index", "surface_reliable")
            if c in shape.columns]
    table = tissue.cells.merge(shape[cols], on="label", how="left")
    parts = (sig.orientation(tissue, normals=normals)[["label", "theta_deg", "nematic", "elongation"]],
             sig.registry(tissue, normals=normals)[["label", "registry"]],
             sig.heights(tissue, normals=normals)[["label", "height_l0"]])
    for part in parts:
        table = table.merge(part.drop_duplicates("label"), on="label", how="left")
    return table


__all__ = ["cell_table"]
