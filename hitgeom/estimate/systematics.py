"""Systematic errors for the estimate's error budget: of signatures measured on a label volume,
and of the tissue's unknown activity.

A segmentation rasterised from an exact tissue differs from it by the voxelisation alone; the
root-mean-square difference of each signature between the label path and the exact path on the
same tissues (``python benchmarks/label_systematics.py``, which writes
``hitgeom/data/files/label_systematics.json``) is added in quadrature to the sampling error of a
label-volume estimate. Entries are measured at several z anisotropies; the nearest one is used.

The activity (self-propulsion and polarity persistence) of a tissue is not known, and the
calibration runs at one; activity variants paired with calibration runs
(:mod:`hitgeom.calibrate.activity`) measure how much the signatures move with it, as a
covariance that :func:`activity_covariance` gives along the tension axis.
"""

from __future__ import annotations

import json

import numpy as np

from .. import data
from ..signatures_registry import to_u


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


def activity_covariance(names, u) -> np.ndarray | None:
    """The covariance of the activity systematic for signatures ``names`` along ``u`` =
    log10(sigma + 0.01): (len(u), K, K), or None when no measurement is bundled.

    ``hitgeom/data/files/activity_systematics.json`` (``python
    benchmarks/activity_systematics.py --write``, from :func:`hitgeom.calibrate.activity.activity_systematics`)
    holds it at the tensions where activity variants were run; in between it is interpolated
    linearly in u, entry by entry (a mixture of two covariances is one), and beyond them it is the
    nearest one's. A signature the file does not have gets no activity term.
    """
    try:
        doc = json.loads(data.path("activity_systematics.json").read_text())
    except (FileNotFoundError, ValueError):
        return None
    points = doc.get("points") or []
    if not points:
        return None
    have = list(doc["signatures"])
    idx = [have.index(k) if k in have else -1 for k in names]
    K = len(names)
    at = np.zeros((len(points), K, K))
    for m, p in enumerate(points):
        C = np.asarray(p["covariance"], float)
        for a, i in enumerate(idx):
            for b, j in enumerate(idx):
                if i >= 0 and j >= 0:
                    at[m, a, b] = C[i, j]
    pu = to_u(np.array([p["sigma"] for p in points], float))
    u = np.asarray(u, float)
    out = np.empty((len(u), K, K))
    for a in range(K):
        for b in range(K):
            out[:, a, b] = np.interp(u, pu, at[:, a, b])
    return out
