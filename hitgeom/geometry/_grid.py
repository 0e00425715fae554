"""Points wrapped into a periodic box and binned on a grid of cells (numba): the search
structure of the empty-circumsphere checks."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def wrap_points(X, box):
    """The points (N, 3) wrapped into ``[0, box)`` and the whole boxes taken off each coordinate:
    ``X == xw + box * w``, with ``xw`` (N, 3) float64 and ``w`` (N, 3) int64."""
    n = X.shape[0]
    xw = np.empty((n, 3))
    w = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        for d in range(3):
            c = np.floor(X[i, d] / box[d])
            w[i, d] = int(c)
            xw[i, d] = X[i, d] - c * box[d]
            if xw[i, d] >= box[d]:  # a point just below 0 rounds onto the upper face
                xw[i, d] -= box[d]
                w[i, d] += 1
    return xw, w


@njit(cache=True)
def bin_points(X, box, nc):
    """Counting sort of points in ``[0, box)`` into an ``nc[0] x nc[1] x nc[2]`` grid (CSR):
    the points of cell ``c = (g0 nc[1] + g1) nc[2] + g2`` are ``order[counts[c]:counts[c + 1]]``."""
    n = X.shape[0]
    ncell = nc[0] * nc[1] * nc[2]
    cell = np.empty(n, dtype=np.int64)
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        g0 = min(int(X[i, 0] / box[0] * nc[0]), nc[0] - 1)
        g1 = min(int(X[i, 1] / box[1] * nc[1]), nc[1] - 1)
        g2 = min(int(X[i, 2] / box[2] * nc[2]), nc[2] - 1)
        c = (g0 * nc[1] + g1) * nc[2] + g2
        cell[i] = c
        counts[c + 1] += 1
    for c in range(ncell):
        counts[c + 1] += counts[c]
    order = np.empty(n, dtype=np.int64)
    fill = counts[:-1].copy()
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return counts, order
