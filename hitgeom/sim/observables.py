"""Observables of a simulated tissue: demixing, shape index, displacement."""

from __future__ import annotations

import numpy as np

from ..geometry import Tessellation
from ..geometry.neighbours import demixing_of_pairs


def demixing(tess: Tessellation, types: np.ndarray) -> np.ndarray:
    """Per-cell demixing parameter (paper eq. 2) of a tessellation: :func:`demixing_of_pairs`
    over each cell's distinct neighbours (facets of non-zero area)."""
    off, nb = tess.neighbor_offsets, tess.neighbor_indices
    owner = np.repeat(np.arange(tess.n_cells), np.diff(off))
    return demixing_of_pairs(owner, nb, types, tess.n_cells)


def mean_square_displacement(unwrapped: np.ndarray, reference: np.ndarray) -> float:
    """Mean of |r(t) - r(0)|^2 over cells, from unwrapped positions."""
    d = unwrapped - reference
    return float(np.mean(np.einsum("ij,ij->i", d, d)))
