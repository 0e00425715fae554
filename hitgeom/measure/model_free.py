"""Model-free readings of interfacial tension.

A tense interface between two tissues shows some things whatever the mechanics that makes the
tension: the contact between the tissues is smooth rather than folded, the cells that line it
are deformed by it, the areas of their contacts across it split into large (whole faces) and
small (edges and corners), cells on its two sides sit opposite each other, and the cells along
it line up in a plane. These readings
need no calibration: each is dimensionless and reported with a bootstrap interval, so tissues
of one experiment can be ranked and compared by them even when the calibrated model does not
describe them (an estimate's verdict ``unlike_model``).
"""

from __future__ import annotations

import pandas as pd

#: name -> (what it is, how it moves as tension rises)
MODEL_FREE_READINGS = {
    "interface_flatness": ("heterotypic contact area projected onto the smooth interface (local planes at 2 l0) "
                           "over the contact area; 1 = flat", "rises"),
    "shape_index_excess": ("s_boundary - s_bulk: how much more surface per volume the interface cells have than "
                           "the cells away from it", "rises"),
    "facet_bimodality": ("Sarle's bimodality coefficient of the heterotypic facet areas (above 5/9: bimodal)",
                         "rises"),
    "registry": ("1 - (in-plane distance between partner centres across the interface) / l0", "rises"),
    "delta_z": ("spread of the interface cells' centres about the smooth interface, in l0: cells line up in a "
                "plane", "falls"),
}


def model_free_readings(summary: dict) -> pd.DataFrame:
    """The model-free readings of a tissue, from its :func:`~hitgeom.measure.summary`.

    Parameters
    ----------
    summary : dict
        The output of :func:`hitgeom.measure.summary` (values with bootstrap intervals).

    Returns
    -------
    pandas.DataFrame
        One row per reading of :data:`MODEL_FREE_READINGS`: ``reading``, ``value``, ``ci_low``,
        ``ci_high`` (the summary's confidence level), ``n`` (cells or facets it rests on),
        ``with_tension`` ("rises" or "falls": how it moves as tension rises) and ``definition``.
    """
    rows = []
    for name, (definition, direction) in MODEL_FREE_READINGS.items():
        entry = summary.get(name)
        if entry is None:
            raise KeyError(f"the summary has no {name!r}: measure it with hitgeom.measure.summary")
        rows.append({"reading": name, "value": entry["value"], "ci_low": entry["ci_low"],
                     "ci_high": entry["ci_high"], "n": entry["n"], "with_tension": direction,
                     "definition": definition})
    return pd.DataFrame(rows)


__all__ = ["MODEL_FREE_READINGS", "model_free_readings"]
