"""Observables of a simulated tissue: demixing, shape index, displacement."""

from __future__ import annotations

import numpy as np

from ..geometry import Tessellation


def demixing(tess: Tessellation, types: np.ndarray) -> np.ndarray:
    """Per-cell demixing parameter (paper eq. 2): ``DP_i = 2 (N_s / N_t - 1/2)``, with N_t the
    cell's distinct neighbours (facets of non-zero area) and N_s those of its own type.
    Mixed tissue gives ~0, a fully sorted one approaches 1."""
    off, nb = tess.neighbor_offsets, tess.neighbor_indices
    counts = np.diff(off)
    owner = np.repeat(np.arange(tess.n_cells), counts)
    same = np.bincount(owner, weights=(types[nb] == types[owner]).astype(float), minlength=tess.n_cells)
    return 2.0 * (same / np.maximum(counts, 1) - 0.5)


def mean_square_displacement(unwrapped: np.ndarray, reference: np.ndarray) -> float:
    """Mean of |r(t) - r(0)|^2 over cells, from unwrapped positions."""
    d = unwrapped - reference
    return float(np.mean(np.einsum("ij,ij->i", d, d)))
