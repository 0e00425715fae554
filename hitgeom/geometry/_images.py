"""Periodic images: the shell of image points around the box that the Delaunay build needs."""

from __future__ import annotations

import itertools

import numpy as np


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
    n = points.shape[0]
    layers = np.ceil(width / box).astype(int)
    lo = -np.full(3, width)
    hi = box + width
    blocks = [points]
    idx_blocks = [np.arange(n, dtype=np.int64)]
    shift_blocks = [np.zeros((n, 3), dtype=np.int64)]
    # per axis and per shift value, which points have that image coordinate inside [lo, hi)
    allowed = []
    for d in range(3):
        per = {}
        for s in range(-layers[d], layers[d] + 1):
            x = points[:, d] + s * box[d]
            m = (x >= lo[d]) & (x < hi[d])
            if m.any():
                per[s] = m
        allowed.append(per)
    for sx, sy, sz in itertools.product(allowed[0], allowed[1], allowed[2]):
        if sx == 0 and sy == 0 and sz == 0:
            continue
        sel = np.flatnonzero(allowed[0][sx] & allowed[1][sy] & allowed[2][sz])
        if sel.size == 0:
            continue
        s = np.array([sx, sy, sz], dtype=np.int64)
        blocks.append(points[sel] + box * s)
        idx_blocks.append(sel.astype(np.int64))
        shift_blocks.append(np.broadcast_to(s, (sel.size, 3)))
    P = np.ascontiguousarray(np.concatenate(blocks))
    idx = np.concatenate(idx_blocks)
    shifts = np.ascontiguousarray(np.concatenate(shift_blocks))
    return P, idx, shifts, lo, hi
