"""The model-free readings of the calibration's untensed tissues.

A model-free reading (:data:`hitgeom.measure.MODEL_FREE_READINGS`) needs no calibration to rank
tissues, but to say that a tissue *is* tense one needs to know what an interface without tension
reads. The calibration's own sigma = 0 runs answer that for the model: their interface cells
mix across the interface, which is about as rough as a contact between two tissues gets
(interface flatness 0.58 +- 0.02, registry 0.30 +- 0.04 on the shipped table). An estimate uses
these values to refuse "below detection" for a tissue whose interface the model-free readings
show tense (:mod:`hitgeom.estimate`).

The values are computed once per table from the exact tessellations of its sigma = 0 snapshots
and stored beside it as ``model_free_sigma0.json`` (the shipped table carries it).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._atomic import write_text_atomic

#: the file, in the table's directory
FILE = "model_free_sigma0.json"


def no_tension_readings(table_dir) -> dict:
    """The model-free readings of the untensed (sigma = 0) snapshots of a calibration table.

    Parameters
    ----------
    table_dir : path
        A calibration table directory whose ``work/RUN_ID/snapshot_*.npz`` hold the snapshots.

    Returns
    -------
    dict
        Reading -> ``{"mean", "sd", "min", "max", "n"}`` over the snapshots (dimensionless or in l0). Read from
        ``model_free_sigma0.json`` when present; computed (seconds) and written there
        otherwise, when the directory is writable.

    Raises
    ------
    ValueError
        When the table keeps no sigma = 0 snapshot.
    """
    from ..geometry import tessellate
    from ..measure import MODEL_FREE_READINGS, Tissue, summary

    table_dir = Path(table_dir)
    cached = table_dir / FILE
    if cached.exists():
        stored = json.loads(cached.read_text())["readings"]
        if set(stored) == set(MODEL_FREE_READINGS):
            return stored
    states = sorted(table_dir.glob("work/*_sigma-0.0000_r*/snapshot_*.npz"))
    if not states:
        raise ValueError(f"{table_dir}: the calibration table keeps no sigma = 0 snapshot to read an untensed "
                         "interface from")
    values = {k: [] for k in MODEL_FREE_READINGS}
    for state in states:
        with np.load(state) as d:
            tissue = Tissue.from_tessellation(tessellate(d["positions"], d["box"]), d["types"].astype(int))
        s = summary(tissue, n_boot=0)
        for k in values:
            values[k].append(s[k]["value"])
    out = {k: {"mean": float(np.nanmean(v)), "sd": float(np.nanstd(v, ddof=1)), "min": float(np.nanmin(v)),
               "max": float(np.nanmax(v)), "n": int(np.isfinite(v).sum())} for k, v in values.items()}
    try:
        write_text_atomic(cached, json.dumps({"snapshots": len(states), "readings": out}, indent=1))
    except OSError:
        pass  # a read-only table: computed again next time
    return out


__all__ = ["FILE", "no_tension_readings"]
