"""Gradients of volumes, facet areas and weighted sums of them with respect to the points (numba).

Chain rule through the Voronoi vertices: ``U`` are the circumcentre Jacobian vectors of
:func:`._simplex.circumcentres`. The kernels take the triangulation and the facets as the
:class:`._arrays.Mesh` and :class:`._arrays.Facets` of :mod:`._arrays`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._simplex import _cross


@njit(cache=True, inline="always")
def _vertex_chain(P, H, U, S, T, g0, g1, g2, out):
    """A gradient g with respect to the Voronoi vertex (circumcentre) of tetrahedron T, taken to
    its four points: ``out[k] = g dh/dp_k``, with ``dh/dp_k = U_k (p_k - h)^T`` (k = 1..3) and
    ``dh/dp_0 = I - sum_k dh/dp_k``."""
    out[0, 0] = g0
    out[0, 1] = g1
    out[0, 2] = g2
    for q in range(1, 4):
        coef = U[T, q - 1, 0] * g0 + U[T, q - 1, 1] * g1 + U[T, q - 1, 2] * g2
        pk = S[T, q]
        for x in range(3):
            c = coef * (P[pk, x] - H[T, x])
            out[q, x] = c
            out[0, x] -= c


@njit(cache=True)
def facet_area_gradient(mesh, facets, zero_tol):
    """Sparse gradient of every facet area with respect to every original point.

    Chain rule through the ring's circumcentres: ``da/dh_t = (h_{t+1} - h_{t-1}) x A_hat / 2``,
    then ``dh/dp_k = U_k (p_k - h)^T`` (k = 1..3) and ``dh/dp_0 = I - sum_k dh/dp_k``. Images
    are folded onto their originals. Facets of zero area (non-differentiable) get no entries.

    Returns COO arrays ``rows`` (facet), ``cols`` (original point), ``vals`` (nnz, 3).
    ``mesh`` and ``facets`` as in :mod:`._arrays`.
    """
    P, H, U, S, src, idx = mesh.P, mesh.H, mesh.U, mesh.S, mesh.src, mesh.idx
    ptr, ring, avec, area = facets.ptr, facets.ring, facets.avec, facets.area
    F = ptr.shape[0] - 1
    cap = 4 * ring.shape[0]
    rows = np.empty(cap, dtype=np.int64)
    cols = np.empty(cap, dtype=np.int64)
    vals = np.empty((cap, 3))
    nnz = 0
    maxL = 0
    for f in range(F):
        maxL = max(maxL, ptr[f + 1] - ptr[f])
    loc_id = np.empty(4 * maxL, dtype=np.int64)
    loc_v = np.empty((4 * maxL, 3))
    out = np.empty((4, 3))
    for f in range(F):
        a = area[f]
        if a <= zero_tol:
            continue
        n0 = avec[f, 0] / a
        n1 = avec[f, 1] / a
        n2 = avec[f, 2] / a
        s0 = ptr[f]
        L = ptr[f + 1] - s0
        nloc = 0
        for k in range(L):
            T = src[ring[s0 + k]]
            hn = src[ring[s0 + (k + 1) % L]]
            hp = src[ring[s0 + (k - 1 + L) % L]]
            g0, g1, g2 = _cross(0.5 * (H[hn, 0] - H[hp, 0]), 0.5 * (H[hn, 1] - H[hp, 1]),
                                0.5 * (H[hn, 2] - H[hp, 2]), n0, n1, n2)
            _vertex_chain(P, H, U, S, T, g0, g1, g2, out)
            for q in range(4):
                nloc = _accumulate(loc_id, loc_v, nloc, idx[S[T, q]], out[q, 0], out[q, 1], out[q, 2])
        for q in range(nloc):
            rows[nnz] = f
            cols[nnz] = loc_id[q]
            vals[nnz, 0] = loc_v[q, 0]
            vals[nnz, 1] = loc_v[q, 1]
            vals[nnz, 2] = loc_v[q, 2]
            nnz += 1
    return rows[:nnz].copy(), cols[:nnz].copy(), vals[:nnz].copy()


@njit(cache=True, inline="always")
def _accumulate(loc_id, loc_v, nloc, j, c0, c1, c2):
    for q in range(nloc):
        if loc_id[q] == j:
            loc_v[q, 0] += c0
            loc_v[q, 1] += c1
            loc_v[q, 2] += c2
            return nloc
    loc_id[nloc] = j
    loc_v[nloc, 0] = c0
    loc_v[nloc, 1] = c1
    loc_v[nloc, 2] = c2
    return nloc + 1


@njit(cache=True, inline="always")
def _area_per_distance(P, fa, fb, area, f):
    """Facet f's area over the distance between its two cells' centres (``a_ij / |r_j - r_i|``)."""
    d = 0.0
    for x in range(3):
        d += (P[fb[f], x] - P[fa[f], x]) ** 2
    return area[f] / np.sqrt(d)


@njit(cache=True)
def volume_gradient(mesh, facets):
    """Closed-form volume gradients, four COO entries per facet.

    ``dv_i/dr_j = a_ij (r_j - c_ij) / |r_j - r_i|`` and ``dv_i/dr_i = -dv_i/dr_j`` per facet, for
    both cells of the facet (positions in one common frame).
    """
    P, idx = mesh.P, mesh.idx
    fa, fb, area, cen = facets.fa, facets.fb, facets.area, facets.cen
    F = fa.shape[0]
    rows = np.empty(4 * F, dtype=np.int64)
    cols = np.empty(4 * F, dtype=np.int64)
    vals = np.empty((4 * F, 3))
    for f in range(F):
        i = idx[fa[f]]
        j = idx[fb[f]]
        w = _area_per_distance(P, fa, fb, area, f)
        for x in range(3):
            gij = w * (P[fb[f], x] - cen[f, x])  # dv_i / dr_j
            gji = w * (P[fa[f], x] - cen[f, x])  # dv_j / dr_i
            vals[4 * f, x] = gij
            vals[4 * f + 1, x] = -gij
            vals[4 * f + 2, x] = gji
            vals[4 * f + 3, x] = -gji
        rows[4 * f] = i
        cols[4 * f] = j
        rows[4 * f + 1] = i
        cols[4 * f + 1] = i
        rows[4 * f + 2] = j
        cols[4 * f + 2] = i
        rows[4 * f + 3] = j
        cols[4 * f + 3] = j
    return rows, cols, vals


@njit(cache=True)
def weighted_gradient(mesh, facets, zero_tol, wv, ws, wf, N):
    """Gradient (N, 3) of ``sum_i wv_i v_i + sum_i ws_i s_i + sum_f wf_f a_f``, accumulated
    straight from the geometry (no sparse matrices).

    The same chain rule as :func:`volume_gradient` and :func:`facet_area_gradient`, with each
    facet entering with ``c_f = wf_f + ws_i + ws_j``; the facet-area part first sums
    ``c_f da_f/dh`` on every Voronoi vertex h, then takes each vertex through ``dh/dp`` once.
    """
    P, H, U, S, src, idx = mesh.P, mesh.H, mesh.U, mesh.S, mesh.src, mesh.idx
    fa, fb, ptr, ring, avec, area, cen = facets
    g = np.zeros((N, 3))
    gh = np.zeros((H.shape[0], 3))
    out = np.empty((4, 3))
    F = fa.shape[0]
    for f in range(F):
        i = idx[fa[f]]
        j = idx[fb[f]]
        # volumes: dv_i/dr_j = a (r_j - c) / |r_j - r_i| = -dv_i/dr_i, and the same for v_j
        w = _area_per_distance(P, fa, fb, area, f)
        wi = wv[i] * w
        wj = wv[j] * w
        for x in range(3):
            gij = wi * (P[fb[f], x] - cen[f, x])
            gji = wj * (P[fa[f], x] - cen[f, x])
            g[j, x] += gij - gji
            g[i, x] += gji - gij
        # facet area: da/dh_t = (h_{t+1} - h_{t-1}) x A_hat / 2 on every ring vertex
        a = area[f]
        c = wf[f] + ws[i] + ws[j]
        if a <= zero_tol or c == 0.0:
            continue
        n0 = 0.5 * c * avec[f, 0] / a
        n1 = 0.5 * c * avec[f, 1] / a
        n2 = 0.5 * c * avec[f, 2] / a
        s0 = ptr[f]
        L = ptr[f + 1] - s0
        hp = src[ring[s0 + L - 1]]
        T = src[ring[s0]]
        for k in range(L):
            # the ring vertex T between hp and hn (rolled along: no modulo)
            hn = src[ring[s0 + k + 1]] if k + 1 < L else src[ring[s0]]
            g0, g1, g2 = _cross(H[hn, 0] - H[hp, 0], H[hn, 1] - H[hp, 1], H[hn, 2] - H[hp, 2], n0, n1, n2)
            gh[T, 0] += g0
            gh[T, 1] += g1
            gh[T, 2] += g2
            hp = T
            T = hn
    # dh/dp_k = U_k (p_k - h)^T (k = 1..3), dh/dp_0 = I - sum_k dh/dp_k; images fold onto originals
    for T in range(H.shape[0]):
        g0 = gh[T, 0]
        g1 = gh[T, 1]
        g2 = gh[T, 2]
        if g0 == 0.0 and g1 == 0.0 and g2 == 0.0:
            continue
        _vertex_chain(P, H, U, S, T, g0, g1, g2, out)
        for q in range(4):
            o = idx[S[T, q]]
            g[o, 0] += out[q, 0]
            g[o, 1] += out[q, 1]
            g[o, 2] += out[q, 2]
    return g
