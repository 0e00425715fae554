"""Voronoi facets as rings of Delaunay tetrahedra around the edges from original points (numba).

Arrays as in :mod:`hitgeom.geometry._simplex`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._simplex import _EDGE_A, _EDGE_B, off_edge_vertex, walk_ring


@njit(cache=True)
def _is_canonical(u, v, N, idx, shifts):
    """Orient the extended edge (u, v) as (a, b) with ``a`` original, if it represents its
    periodic facet; return (-1, -1) for the other edges of the same facet class."""
    if u < N and v < N:
        if u < v:
            return u, v
        return v, u
    if u < N:
        a = u
        b = v
    elif v < N:
        a = v
        b = u
    else:
        return -1, -1
    j = idx[b]
    if j > a:
        return a, b
    if j == a:
        for d in range(3):
            if shifts[b, d] > 0:
                return a, b
            if shifts[b, d] < 0:
                return -1, -1
    return -1, -1


@njit(cache=True)
def facet_rings(S, NB, N, idx, shifts):
    """Enumerate each periodic Voronoi facet once with its ring of tetrahedra in cyclic order.

    The ring of the Delaunay edge (a, b) is walked through face adjacency, so the cyclic order
    is combinatorial and exact (no angular sort, which is ill-posed where vertices coincide).

    Returns
    -------
    fa, fb : (F,) extended indices of the two cells (``fa`` original).
    ptr : (F + 1,) offsets into ``ring``.
    ring : (sum,) tetrahedra around each facet.
    n_open : number of rings that hit the hull (the image shell was too thin).
    """
    K = S.shape[0]
    visited = np.zeros((K, 6), dtype=np.bool_)
    fa = np.empty(2 * K, dtype=np.int64)
    fb = np.empty(2 * K, dtype=np.int64)
    ptr = np.empty(2 * K + 1, dtype=np.int64)
    ptr[0] = 0
    ring = np.empty(6 * K, dtype=np.int64)
    F = 0
    nr = 0
    n_open = 0
    for t in range(K):
        if S[t, 0] >= N and S[t, 1] >= N and S[t, 2] >= N and S[t, 3] >= N:
            continue  # no original vertex: no canonical edge
        for e in range(6):
            if visited[t, e]:
                continue
            pu = _EDGE_A[e]
            pv = _EDGE_B[e]
            u = S[t, pu]
            v = S[t, pv]
            a, b = _is_canonical(u, v, N, idx, shifts)
            if a < 0:
                continue
            nr, ok = walk_ring(S, NB, t, u, v, S[t, off_edge_vertex(pu, pv)], ring, nr, visited, True, K)
            if not ok:
                n_open += 1
                continue
            fa[F] = a
            fb[F] = b
            F += 1
            ptr[F] = nr
    return fa[:F], fb[:F], ptr[: F + 1], ring[:nr], n_open
