"""Systematic errors of signatures measured on a label volume, for the estimate's error budget.

A segmentation rasterised from an exact tissue differs from it by the voxelisation alone; the
root-mean-square difference of each signature between the label path and the exact path on the
same tissues (``python benchmarks/label_systematics.py``, which writes
``hitgeom/data/files/label_systematics.json``) is added in quadrature to the sampling error of a
label-volume estimate. Entries are measured at several z anisotropies; the nearest one is used.
"""

from __future__ import annotations

import json

import numpy as np

from .. import data


def label_systematics(spacing) -> dict | None:
    """Per-signature systematic sd for a label volume with voxel ``spacing`` (dz, dy, dx), or
    None when no measurement is bundled."""
    try:
        table = json.loads(data.path("label_systematics.json").read_text())
    except (FileNotFoundError, ValueError):
        return None
    if spacing is None:
        return None
    sp = np.asarray(spacing, float)
    z = float(sp[0] / np.sqrt(sp[1] * sp[2]))
    best = min(table["entries"], key=lambda e: abs(np.log(e["z_factor"] / z)))
    return {k: float(v) for k, v in best["rms"].items()}
