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
