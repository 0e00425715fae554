"""Observables of a typed neighbour graph, shared by the simulator's logs and the measurement."""

from __future__ import annotations

import numpy as np


def demixing_of_pairs(cell, other, types, n_cells: int) -> np.ndarray:
    """Per-cell demixing parameter (paper eq. 2), ``DP_i = 2 (N_s / N_t - 1/2)``, from the
    neighbour pairs: N_t the pairs of cell i (each distinct neighbour once), N_s those whose
    other cell has i's type. Mixed tissue gives ~0, a fully sorted one approaches 1; a cell
    without neighbours -1.

    Parameters
    ----------
    cell, other : (P,) int ndarray
        The two cells of every (directed) neighbour pair, indices into ``types``.
    types : (n_cells,) ndarray
        Cell types (any comparable values).
    n_cells : int
    """
    cell, other = np.asarray(cell), np.asarray(other)
    types = np.asarray(types)
    total = np.bincount(cell, minlength=n_cells)
    same = np.bincount(cell, weights=(types[cell] == types[other]).astype(float), minlength=n_cells)
    return 2.0 * (same / np.maximum(total, 1) - 0.5)


def neighbour_csr(facet_pairs, zero_area, n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Distinct neighbours of every cell through facets of non-zero area, in CSR form.

    Parameters
    ----------
    facet_pairs : (F, 2) int array
        The two cells of every facet.
    zero_area : (F,) bool array
        Facets that carry no neighbour relation.
    n_cells : int

    Returns
    -------
    offsets : (n_cells + 1,) int64 ndarray
    indices : int64 ndarray
        The neighbours of cell i, sorted, are ``indices[offsets[i]:offsets[i + 1]]``; a cell that
        touches its own periodic image lists itself.
    """
    keep = ~np.asarray(zero_area, bool)
    i, j = facet_pairs[keep, 0], facet_pairs[keep, 1]
    key = np.unique(np.concatenate([i, j]) * n_cells + np.concatenate([j, i]))
    rows, cols = np.divmod(key, n_cells)
    offsets = np.zeros(n_cells + 1, dtype=np.int64)
    np.add.at(offsets, rows + 1, 1)
    return np.cumsum(offsets), cols

