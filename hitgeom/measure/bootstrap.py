"""Joint sampling distribution of the scalar signatures: a bootstrap over interface cells.

:func:`summary` gives each signature its own interval; an estimate that combines signatures
needs their joint covariance, because they rest on the same cells (a prism-like cell is
elongated, nematically ordered and in registry at once). Here every resample draws interface
cells with replacement (and, separately, bulk cells for ``s_bulk``); a heterotypic facet comes
with its types[0] cell, so facet signatures are resampled with the cells that own them (a
cluster bootstrap). All statistics are weighted sums, evaluated for every resample at once.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..signatures_registry import ESTIMATE_SIGNATURES
from . import signatures as sig
from .tissue import Tissue

# ESTIMATE_SIGNATURES (the signatures an estimate combines by default) is defined in
# hitgeom.signatures_registry and re-exported here, where it was public first


#: when some cells have no reliable surface (:func:`~hitgeom.measure.shape_index`), the fewest
#: of the others that give s_boundary or s_bulk, in number and as a fraction of the group:
#: fewer leave the signature unmeasured (they would be a few, and not a random few: the cells
#: with no merged neighbour)
MIN_SHAPE_CELLS = 10
MIN_SHAPE_FRACTION = 0.5


def representative(ok) -> bool:
    """Whether the cells marked ``ok`` stand for their group: all of it, or at least
    ``MIN_SHAPE_CELLS`` and ``MIN_SHAPE_FRACTION`` of it."""
    return bool(ok.all()) or ok.sum() >= max(MIN_SHAPE_CELLS, MIN_SHAPE_FRACTION * len(ok))


def _wmean(w, x):
    tot = w.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (w @ x) / tot


def signature_samples(tissue: Tissue, *, names=ESTIMATE_SIGNATURES, n_boot: int = 1000, seed: int = 0,
                      a_min: float = sig.A_MIN, radius: float = sig.NORMAL_RADIUS):
    """The signatures of a tissue and their joint bootstrap distribution.

    Parameters
    ----------
    tissue : Tissue
    names : sequence of str
        Signatures (keys of :func:`~hitgeom.measure.summary`): any of ``ESTIMATE_SIGNATURES``
        and ``mean_theta_deg``.
    n_boot : int
        Resamples.
    seed : int

    Returns
    -------
    values : pandas.Series
        The signatures of the tissue itself.
    samples : pandas.DataFrame
        (n_boot, len(names)): the signatures of each resample; ``samples.cov()`` is their
        sampling covariance.
    counts : dict
        ``n_interface_cells``, ``n_bulk_cells``, ``n_heterotypic_facets``.
    """
    known = set(ESTIMATE_SIGNATURES) | {"mean_theta_deg"}
    bad = [n for n in names if n not in known]
    if bad:
        raise ValueError(f"unknown signature(s) {', '.join(bad)}; known: {', '.join(sorted(known))}")
    normals = sig.interface_normals(tissue, radius=radius)
    flags = sig.interface_cells(tissue)
    labels = tissue.cells["label"].to_numpy()
    inter = np.flatnonzero(flags["interface"].to_numpy())
    bulk = np.flatnonzero(flags["bulk"].to_numpy())
    slot = pd.Series(np.arange(len(inter)), index=labels[inter])  # label -> interface column
    si = sig.shape_index(tissue)
    s = si["shape_index"].to_numpy()
    ok_i, ok_b = si["surface_reliable"].to_numpy()[inter], si["surface_reliable"].to_numpy()[bulk]
    o = sig.orientation(tissue, normals=normals)
    r = sig.registry(tissue, normals=normals)
    h = sig.heights(tissue, normals=normals)
    f = sig.heterotypic_facets(tissue, a_min=a_min)
    codes = tissue.type_codes
    row_of = pd.Series(np.arange(len(labels)), index=labels)
    fi, fj = row_of.loc[f["i"].to_numpy()].to_numpy(), row_of.loc[f["j"].to_numpy()].to_numpy()
    owner = np.where(codes[fi] == 0, fi, fj)
    f_slot = slot.loc[labels[owner]].to_numpy() if len(f) else np.zeros(0, dtype=np.int64)

    rng = np.random.default_rng(seed)
    ni, nb = len(inter), len(bulk)
    # row 0: the tissue itself (every cell once); rows 1..: resamples
    wi = np.vstack([np.ones((1, ni)), rng.multinomial(ni, np.full(ni, 1.0 / ni), size=n_boot)]) if ni \
        else np.zeros((n_boot + 1, 0))
    wb = np.vstack([np.ones((1, nb)), rng.multinomial(nb, np.full(nb, 1.0 / nb), size=n_boot)]) if nb \
        else np.zeros((n_boot + 1, 0))

    def per_cell(table, col):
        return wi[:, slot.loc[table["label"].to_numpy()].to_numpy()], table[col].to_numpy(float)

    out = {}
    nan = np.full(n_boot + 1, np.nan)
    for name in names:
        if name == "s_boundary":
            out[name] = _wmean(wi[:, ok_i], s[inter][ok_i]) if representative(ok_i) else nan
        elif name == "s_bulk":
            out[name] = _wmean(wb[:, ok_b], s[bulk][ok_b]) if representative(ok_b) else nan
        elif name in ("nematic_order", "elongation", "mean_theta_deg"):
            col = {"nematic_order": "nematic", "elongation": "elongation", "mean_theta_deg": "theta_deg"}[name]
            out[name] = _wmean(*per_cell(o, col))
        elif name == "registry":
            out[name] = _wmean(*per_cell(r, "registry"))
        elif name == "delta_z":
            w, x = per_cell(h, "height_l0")
            t = h["type"].astype(str).to_numpy()
            spreads = []
            for ty in tissue.types:
                m = t == ty
                if m.sum() > 1:
                    mu = _wmean(w[:, m], x[m])
                    var = _wmean(w[:, m], x[m] ** 2) - mu**2
                    spreads.append(np.sqrt(np.maximum(var, 0.0)))
            out[name] = np.mean(spreads, axis=0) if spreads else np.full(n_boot + 1, np.nan)
        elif name == "facet_fraction_below_min":
            out[name] = _wmean(wi[:, f_slot], (~f["observable"].to_numpy()).astype(float))
        elif name == "facet_mean_observable_area_l0":
            obs = f["observable"].to_numpy()
            out[name] = _wmean(wi[:, f_slot[obs]], f["area_l0"].to_numpy(float)[obs])
    table = pd.DataFrame(out, columns=list(names))
    counts = {"n_interface_cells": int(ni), "n_bulk_cells": int(nb), "n_heterotypic_facets": int(len(f))}
    return table.iloc[0], table.iloc[1:].reset_index(drop=True), counts
