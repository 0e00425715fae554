"""Periodic images: the shell of image points around the box that the Delaunay build needs."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _shell_kernel(points, box, layers, lo, hi):
    """Two passes over points x image shifts: count, then fill (originals first)."""
    n = points.shape[0]
    total = n
    for rep in range(2):
        if rep == 1:
            P = np.empty((total, 3))
            idx = np.empty(total, dtype=np.int64)
            shifts = np.zeros((total, 3), dtype=np.int64)
            for i in range(n):
                P[i, 0] = points[i, 0]
                P[i, 1] = points[i, 1]
                P[i, 2] = points[i, 2]
                idx[i] = i
        m = n
        for sx in range(-layers[0], layers[0] + 1):
            for sy in range(-layers[1], layers[1] + 1):
                for sz in range(-layers[2], layers[2] + 1):
                    if sx == 0 and sy == 0 and sz == 0:
                        continue
                    for i in range(n):
                        x = points[i, 0] + sx * box[0]
                        y = points[i, 1] + sy * box[1]
                        z = points[i, 2] + sz * box[2]
                        if lo[0] <= x < hi[0] and lo[1] <= y < hi[1] and lo[2] <= z < hi[2]:
                            if rep == 1:
                                P[m, 0] = x
                                P[m, 1] = y
                                P[m, 2] = z
                                idx[m] = i
                                shifts[m, 0] = sx
                                shifts[m, 1] = sy
                                shifts[m, 2] = sz
                            m += 1
        total = m
    return P, idx, shifts


def image_shell(points: np.ndarray, box: np.ndarray, width: float):
    """Points plus every periodic image that lies within ``width`` of the box.

    Parameters
    ----------
    points : (N, 3) float ndarray
        Wrapped points, in [0, L).
    box : (3,) float ndarray
        Box side lengths.
    width : float
        Thickness of the padding around the box (same units as the points). May exceed the box
        size: as many image layers are made as needed (small N).

    Returns
    -------
    P : (M, 3) float ndarray
        The originals first (rows 0 .. N-1), then their images.
    idx : (M,) int64 ndarray
        Original index of every row of ``P``.
    shifts : (M, 3) int64 ndarray
        Image shift of every row: ``P[m] = points[idx[m]] + box * shifts[m]``.
    lo, hi : (3,) float ndarrays
        The padded region ``[lo, hi)`` that holds exactly the points of ``P``.
    """
    layers = np.ceil(width / box).astype(np.int64)
    lo = -np.full(3, width)
    hi = box + width
    P, idx, shifts = _shell_kernel(np.ascontiguousarray(points, dtype=np.float64), box, layers, lo, hi)
    return P, idx, shifts, lo, hi
