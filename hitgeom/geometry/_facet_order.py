"""Putting one tessellation's facets in another's order: facets are matched by their cells and
periodic shift, ``(i, j, shift)`` with ``i <= j``, which name a periodic facet uniquely."""

from __future__ import annotations

import numpy as np

#: shifts are encoded in 4 bits per axis: |shift| below this (points wrapped into the box have
#: shifts of -1, 0 or 1; the image shell of a small box reaches further)
SHIFT_LIMIT = 8


def facet_keys(pairs: np.ndarray, shifts: np.ndarray, n: int) -> np.ndarray | None:
    """One int64 key per facet from its cells (F, 2) and shift (F, 3); None where a shift is too
    large to encode (``SHIFT_LIMIT``) or the key would overflow (n above ~4e7)."""
    if n > 40_000_000 or (shifts.size and np.abs(shifts).max() >= SHIFT_LIMIT):
        return None
    s = shifts.astype(np.int64) + SHIFT_LIMIT
    return (((pairs[:, 0] * n + pairs[:, 1]) * 16 + s[:, 0]) * 16 + s[:, 1]) * 16 + s[:, 2]


def matching_order(keys_from: np.ndarray | None, keys_to: np.ndarray | None) -> np.ndarray | None:
    """``perm`` with ``keys_from[perm] == keys_to`` (the facets of one list in the order of
    another), or None where the two lists do not hold the same facets."""
    if keys_from is None or keys_to is None or keys_from.shape != keys_to.shape:
        return None
    a = np.argsort(keys_from, kind="stable")
    b = np.argsort(keys_to, kind="stable")
    if not np.array_equal(keys_from[a], keys_to[b]):
        return None
    perm = np.empty_like(a)
    perm[b] = a
    return perm


def permute_csr(ptr: np.ndarray, values: np.ndarray, perm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of a CSR list (``ptr`` offsets into ``values``) in the order ``perm``."""
    lengths = np.diff(ptr)[perm]
    new_ptr = np.zeros(len(perm) + 1, dtype=np.int64)
    np.cumsum(lengths, out=new_ptr[1:])
    gather = np.repeat(ptr[:-1][perm] - new_ptr[:-1], lengths) + np.arange(new_ptr[-1])
    return new_ptr, values[gather]
