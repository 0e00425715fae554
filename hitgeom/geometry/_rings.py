"""Voronoi facets as rings of Delaunay tetrahedra around the edges from original points (numba).

Arrays as in :mod:`hitgeom.geometry._simplex`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._simplex import _EDGE_A, _EDGE_B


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
            # one of the two other local positions of t: where the walk starts
            oth0 = 0
            while oth0 == pu or oth0 == pv:
                oth0 += 1
            cur = t
            back = S[t, oth0]
            start = nr
            ok = True
            uv = u + v
            while True:
                # record cur and mark its copy of the edge; local positions without branches
                ring[nr] = cur
                nr += 1
                lu = _position(S, cur, u)
                lv = _position(S, cur, v)
                lb = _position(S, cur, back)
                visited[cur, _local_edge(min(lu, lv), max(lu, lv))] = True
                # forward vertex: the fourth one (the vertex sums differ by it)
                fwd = S[cur, 0] + S[cur, 1] + S[cur, 2] + S[cur, 3] - uv - back
                nxt = NB[cur, lb]
                if nxt < 0:
                    ok = False
                    break
                back = fwd
                cur = nxt
                if cur == t:
                    break
                if nr - start > K:
                    ok = False
                    break
            if not ok:
                n_open += 1
                nr = start
                continue
            fa[F] = a
            fb[F] = b
            F += 1
            ptr[F] = nr
    return fa[:F], fb[:F], ptr[: F + 1], ring[:nr], n_open


@njit(cache=True, inline="always")
def _position(S, t, x):
    """Local index of vertex ``x`` in tetrahedron ``t`` (which has it), without branches."""
    return (S[t, 1] == x) * 1 + (S[t, 2] == x) * 2 + (S[t, 3] == x) * 3


@njit(cache=True, inline="always")
def _local_edge(p, q):
    # p < q
    if p == 0:
        return q - 1
    if p == 1:
        return q + 1
    return 5
