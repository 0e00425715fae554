"""A majority filter for label volumes: segmentation boundaries denoised by a local vote.

A segmentation's boundaries are uncertain by about a voxel: isolated voxels or thin slivers
that took a neighbour's label make surfaces rough, which inflates cell surface areas (and the
shape index) and breaks facets into fragments. One pass of the filter gives every boundary
voxel the label most frequent in its 3 x 3 x 3 neighbourhood (its own label wins ties);
interior voxels keep theirs. The image is extended by edge replication.

The filter also rounds a cell's edges and corners by about a voxel, so hitgeom compares a
filtered stack with calibration snapshots rasterised and filtered the same way
(:mod:`hitgeom.calibrate.label_path`).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _majority_pass(padded, out):
    """``out[k, j, i]`` = the majority label of ``padded[k:k+3, j:j+3, i:i+3]`` (the voxel's own
    label on ties); ``padded`` has one voxel of padding on every side."""
    nz, ny, nx = out.shape
    votes = np.empty(27, dtype=padded.dtype)
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                own = padded[k + 1, j + 1, i + 1]
                m = 0
                mixed = False
                for a in range(3):
                    for b in range(3):
                        for c in range(3):
                            v = padded[k + a, j + b, i + c]
                            votes[m] = v
                            m += 1
                            if v != own:
                                mixed = True
                if not mixed:
                    out[k, j, i] = own
                    continue
                best = own
                best_n = 0
                for q in range(27):
                    if votes[q] == own:
                        best_n += 1
                for p in range(27):
                    v = votes[p]
                    if v == own or v == best:
                        continue
                    seen = False
                    for q in range(p):
                        if votes[q] == v:
                            seen = True
                            break
                    if seen:
                        continue
                    n = 0
                    for q in range(p, 27):
                        if votes[q] == v:
                            n += 1
                    if n > best_n:
                        best, best_n = v, n
                out[k, j, i] = best


def majority_pass(block, *, pad_low: bool = True, pad_high: bool = True) -> np.ndarray:
    """One pass of the majority filter over a (Z, Y, X) block.

    Parameters
    ----------
    block : (Z, Y, X) integer ndarray
    pad_low, pad_high : bool
        Whether the block's first / last z slice is the image's own edge (extended by edge
        replication, so the block keeps its z extent on that side); otherwise that slice is a
        halo and the result is one slice shorter there.

    Returns
    -------
    (Z', Y, X) ndarray
        Z' = Z - 2 + pad_low + pad_high.
    """
    b = np.asarray(block)
    widths = ((1 if pad_low else 0, 1 if pad_high else 0), (1, 1), (1, 1))
    padded = np.pad(b, widths, mode="edge")
    out = np.empty((padded.shape[0] - 2, b.shape[1], b.shape[2]), dtype=b.dtype)
    if out.shape[0] > 0:
        _majority_pass(np.ascontiguousarray(padded), out)
    return out


def majority_filter(labels, passes: int = 1) -> np.ndarray:
    """``passes`` passes of the majority filter over a whole (Z, Y, X) label volume."""
    out = np.asarray(labels)
    for _ in range(int(passes)):
        out = majority_pass(out)
    return out


def smoothed_slab(labels, z0: int, z1: int, passes: int) -> np.ndarray:
    """Slices ``z0 .. z1 - 1`` of ``majority_filter(labels, passes)``, read from ``labels``
    (numpy, zarr or h5py) with ``passes`` slices of halo on each side only."""
    nz = labels.shape[0]
    a, b = max(0, z0 - passes), min(nz, z1 + passes)
    block = np.asarray(labels[a:b])
    for _ in range(passes):
        low, high = a == 0, b == nz
        block = majority_pass(block, pad_low=low, pad_high=high)
        a, b = (a if low else a + 1), (b if high else b - 1)
    return block[z0 - a : z1 - a]
