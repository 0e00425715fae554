"""Voronoi facets of a periodic triangulation (numba): the persistent edge table, facet
geometry and cell volumes summed over Delaunay faces, the gradient of a weighted sum of volumes,
surfaces and facet areas, and (for the cell moments) facet rings walked on the periodic
structure.

Arrays of the triangulation as in :mod:`._periodic_build` (``X``, ``box``, ``V``, ``O``, ``NB``,
``NF``, ``H`` the circumcentres in each tetrahedron's frame). The rings feed the integrals of
:mod:`._moments` as this module lays them out: every ring's Voronoi vertices in the frame of the
facet's cell ``a`` (``Hr``), and every facet's two centres (``P2``: ``X[a]`` at row 2 f, the
image ``X[b] + box * shift`` at row 2 f + 1).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._periodic_build import tet_positions, translation
from ._simplex import _EDGE_A, _EDGE_B, _cross, local_edge, local_index, off_edge_vertex, walk_ring


@njit(cache=True)
def facet_rings(X, box, V, O, NB, H, K, N):
    """Every periodic Voronoi facet once, with its ring of tetrahedra in cyclic order.

    The facet of the periodic Delaunay edge between ``a`` and the image of ``b`` at
    ``X[b] + box * shift`` (``a < b``: a tetrahedron never holds a point twice) is walked through
    face adjacency from the first tetrahedron that has the edge; each tetrahedron of the ring
    is marked on that edge so that no facet is listed twice. The ring's Voronoi vertices are
    written in the frame of cell ``a``: ``H[t] - box * (offset of a in t)``.

    Returns
    -------
    fa, fb : (F,) int64 ndarrays
        The two cells of every facet (``fa < fb``).
    fs : (F, 3) int64 ndarray
        The facet separates cell ``fa`` from the image of ``fb`` at ``X[fb] + box * fs``.
    ptr : (F + 1,) int64 ndarray
        Offsets into ``ring``.
    ring : (R,) int64 ndarray
        The tetrahedra around every facet.
    Hr : (R, 3) float64 ndarray
        Their circumcentres in the frame of cell ``fa``.
    P2 : (2 F, 3) float64 ndarray
        ``X[fa]`` (row 2 f) and ``X[fb] + box * fs`` (row 2 f + 1).
    n_open : int
        Rings that did not close (a broken structure: 0 for a valid triangulation).
    """
    visited = np.zeros((K, 6), dtype=np.bool_)
    cap_f = K + N + 8  # the Euler characteristic of the torus: E = N + K
    fa = np.empty(cap_f, dtype=np.int64)
    fb = np.empty(cap_f, dtype=np.int64)
    fs = np.empty((cap_f, 3), dtype=np.int64)
    ptr = np.empty(cap_f + 1, dtype=np.int64)
    ptr[0] = 0
    ring = np.empty(6 * K, dtype=np.int64)
    Hr = np.empty((6 * K, 3))
    F = 0
    nr = 0
    n_open = 0
    for t in range(K):
        for e in range(6):
            if visited[t, e]:
                continue
            pu = _EDGE_A[e]
            pv = _EDGE_B[e]
            a = V[t, pu]
            b = V[t, pv]
            if b < a:
                a, b = b, a
            if F == cap_f:
                return fa[:F], fb[:F], fs[:F], ptr[: F + 1], ring[:nr], Hr[:nr], np.empty((0, 3)), n_open + 1
            la0 = local_index(V, t, a)
            lb0 = local_index(V, t, b)
            s0 = O[t, lb0, 0] - O[t, la0, 0]
            s1 = O[t, lb0, 1] - O[t, la0, 1]
            s2 = O[t, lb0, 2] - O[t, la0, 2]
            start = nr
            nr, ok = walk_ring(V, NB, t, a, b, V[t, off_edge_vertex(pu, pv)], ring, nr, visited, True, K)
            if not ok:
                n_open += 1
                continue
            for r in range(start, nr):
                # the ring's circumcentres in the frame of cell a
                cur = ring[r]
                la = local_index(V, cur, a)
                Hr[r, 0] = H[cur, 0] - O[cur, la, 0] * box[0]
                Hr[r, 1] = H[cur, 1] - O[cur, la, 1] * box[1]
                Hr[r, 2] = H[cur, 2] - O[cur, la, 2] * box[2]
            fa[F] = a
            fb[F] = b
            fs[F, 0] = s0
            fs[F, 1] = s1
            fs[F, 2] = s2
            F += 1
            ptr[F] = nr
    P2 = np.empty((2 * F, 3))
    for f in range(F):
        a = fa[f]
        b = fb[f]
        for d in range(3):
            P2[2 * f, d] = X[a, d]
            P2[2 * f + 1, d] = X[b, d] + fs[f, d] * box[d]
    return fa[:F].copy(), fb[:F].copy(), fs[:F].copy(), ptr[: F + 1].copy(), ring[:nr].copy(), Hr[:nr].copy(), P2, \
        n_open


# ---------------------------------------------------------------------------------------------
# The facets as a persistent edge table, and their geometry summed over Delaunay faces.
#
# Every periodic Delaunay edge is a Voronoi facet with a slot f: ``FE[f] = (a, b, s0, s1, s2)``
# (a < b, the facet between cell a and the image of b at X[b] + box * s; a = -1 for a free slot)
# and ``E[t, e]`` is the slot of the local edge e of tetrahedron t (numbering of ._simplex). On the
# torus there are always N + K edges, so N + cap slots never run out. Flips keep the table
# (._periodic_flips), so a step needs no ring walk: each Delaunay face is a Voronoi edge between
# the circumcentres of its two tetrahedra, and contributes to the three facets of its three edges.
# ---------------------------------------------------------------------------------------------


@njit(cache=True)
def edge_table(V, O, NB, K, N, cap):
    """Number the periodic edges of the triangulation by walking their rings once.

    Returns ``E`` (cap, 6) int64 (rows ``0 .. K-1`` filled), ``FE`` (N + cap + 8, 5) int64 (rows
    ``0 .. F-1`` filled, the rest free: -1), and F; F is -1 if a ring did not close.
    """
    E = np.full((cap, 6), -1, dtype=np.int64)
    FE = np.full((N + cap + 8, 5), -1, dtype=np.int64)
    scratch = np.empty(K + 2, dtype=np.int64)
    F = 0
    for t in range(K):
        for e in range(6):
            if E[t, e] >= 0:
                continue
            pu = _EDGE_A[e]
            pv = _EDGE_B[e]
            a = V[t, pu]
            b = V[t, pv]
            if b < a:
                a, b = b, a
            la0 = local_index(V, t, a)
            lb0 = local_index(V, t, b)
            FE[F, 0] = a
            FE[F, 1] = b
            for d in range(3):
                FE[F, 2 + d] = O[t, lb0, d] - O[t, la0, d]
            _, ok = walk_ring(V, NB, t, a, b, V[t, off_edge_vertex(pu, pv)], scratch, 0, E, F, K)
            if not ok:
                return E, FE, -1
            F += 1
    return E, FE, F


@njit(cache=True, inline="always")
def _parity(p, q, r, s):
    """+1 for an even permutation (p, q, r, s) of (0, 1, 2, 3), -1 for an odd one."""
    inv = (p > q) + (p > r) + (p > s) + (q > r) + (q > s) + (r > s)
    return 1 - 2 * (inv & 1)


@njit(cache=True, inline="always")
def _face_edge(V, t, k, j):
    """Edge j (0, 1, 2) of the face opposite k of t: the local positions (lu, lv) with
    V[t, lu] < V[t, lv], and the orientation: +1 when the circumcentre of t follows that of its
    neighbour across the face counterclockwise about u -> v (``(u, v, x3, k)``, x3 the face's
    third vertex, is an even permutation of t's positive order), -1 otherwise."""
    xa = 1 if k == 0 else 0
    xb = 2 if k <= 1 else 1
    xc = 6 - k - xa - xb
    if j == 0:
        x1, x2, x3 = xa, xb, xc
    elif j == 1:
        x1, x2, x3 = xb, xc, xa
    else:
        x1, x2, x3 = xc, xa, xb
    if V[t, x2] < V[t, x1]:
        x1, x2 = x2, x1
    return x1, x2, _parity(x1, x2, x3, k)


@njit(cache=True, inline="always")
def _neighbour_centre(box, V, O, NB, NF, H, t, k):
    """The circumcentre of t's neighbour across the face opposite k, in the frame of t."""
    n = NB[t, k]
    d0, d1, d2 = translation(V, O, NB, NF, t, k)
    return H[n, 0] + d0 * box[0], H[n, 1] + d1 * box[1], H[n, 2] + d2 * box[2]


@njit(cache=True)
def face_geometry(X, box, V, O, NB, NF, H, E, FE, K, N):
    """Facet area vectors, centroids and cell volumes, summed over the Delaunay faces.

    The face between t and its neighbour n is the Voronoi edge from ``h_n`` to ``h_t`` (n's
    circumcentre brought into t's frame). For each of the face's edges u -> v (u < v) it adds
    the triangle (m, h_1, h_2), m the midpoint of u and v (on the facet's plane), in the order
    counterclockwise about u -> v: area vector ``A = (h_1 - m) x (h_2 - m) / 2``, centroid
    weight ``w = A . (x_v - x_u)`` with centroid ``(m + h_1 + h_2) / 3``, and the volume
    ``w / 6`` of the pyramid over it to each of the two cells.

    Returns ``avec`` (Fcap, 3) the area vectors (pointing from a to b), ``cnum`` (Fcap, 3) and
    ``wsum`` (Fcap,) the centroid's weighted sum (frame of cell a) and weight, and ``vol`` (N,).
    Free facet slots stay zero.
    """
    Fcap = FE.shape[0]
    avec = np.zeros((Fcap, 3))
    cnum = np.zeros((Fcap, 3))
    wsum = np.zeros(Fcap)
    vol = np.zeros(N)
    P = np.empty((4, 3))
    for t in range(K):
        tet_positions(X, box, V, O, t, P)
        for k in range(4):
            n = NB[t, k]
            if n < t or (n == t and NF[t, k] < k):
                continue  # each face once, from the tetrahedron of larger index
            hn0, hn1, hn2 = _neighbour_centre(box, V, O, NB, NF, H, t, k)
            for j in range(3):
                lu, lv, sg = _face_edge(V, t, k, j)
                f = E[t, local_edge(min(lu, lv), max(lu, lv))]
                m0 = 0.5 * (P[lu, 0] + P[lv, 0])
                m1 = 0.5 * (P[lu, 1] + P[lv, 1])
                m2 = 0.5 * (P[lu, 2] + P[lv, 2])
                if sg > 0:  # counterclockwise: h_n then h_t
                    a0, a1, a2 = hn0 - m0, hn1 - m1, hn2 - m2
                    b0, b1, b2 = H[t, 0] - m0, H[t, 1] - m1, H[t, 2] - m2
                else:
                    a0, a1, a2 = H[t, 0] - m0, H[t, 1] - m1, H[t, 2] - m2
                    b0, b1, b2 = hn0 - m0, hn1 - m1, hn2 - m2
                c0, c1, c2 = _cross(a0, a1, a2, b0, b1, b2)
                c0 *= 0.5
                c1 *= 0.5
                c2 *= 0.5
                e0 = P[lv, 0] - P[lu, 0]
                e1 = P[lv, 1] - P[lu, 1]
                e2 = P[lv, 2] - P[lu, 2]
                w = c0 * e0 + c1 * e1 + c2 * e2
                avec[f, 0] += c0
                avec[f, 1] += c1
                avec[f, 2] += c2
                wsum[f] += w
                # centroid (m + h_1 + h_2) / 3 = m + (a + b) / 3, in the frame of cell u
                cnum[f, 0] += w * (m0 - O[t, lu, 0] * box[0] + (a0 + b0) / 3.0)
                cnum[f, 1] += w * (m1 - O[t, lu, 1] * box[1] + (a1 + b1) / 3.0)
                cnum[f, 2] += w * (m2 - O[t, lu, 2] * box[2] + (a2 + b2) / 3.0)
                vol[V[t, lu]] += w / 6.0
                vol[V[t, lv]] += w / 6.0
    return avec, cnum, wsum, vol


@njit(cache=True)
def facet_table(X, box, FE, avec, cnum, wsum, zero_tol, N):
    """The live facets, compacted: pairs, shifts, areas, centroids, unit normals, and the cell
    surfaces and face counts.

    A facet's centroid is its weighted sum over its weight; where the weight is not positive
    (a facet of zero area) it is the midpoint between the two centres. Normals point from a to b
    (along the edge for a facet of zero area). Returns ``slot`` (F,) (the slot of every facet),
    ``pairs`` (F, 2), ``shifts`` (F, 3), ``area`` (F,), ``cen`` (F, 3), ``nrm`` (F, 3), ``surf``
    (N,), ``nf`` (N,).
    """
    Fcap = FE.shape[0]
    F = 0
    for f in range(Fcap):
        if FE[f, 0] >= 0:
            F += 1
    slot = np.empty(F, dtype=np.int64)
    pairs = np.empty((F, 2), dtype=np.int64)
    shifts = np.empty((F, 3), dtype=np.int64)
    area = np.empty(F)
    cen = np.empty((F, 3))
    nrm = np.empty((F, 3))
    surf = np.zeros(N)
    nf = np.zeros(N, dtype=np.int64)
    q = 0
    for f in range(Fcap):
        a = FE[f, 0]
        if a < 0:
            continue
        b = FE[f, 1]
        slot[q] = f
        pairs[q, 0] = a
        pairs[q, 1] = b
        e0 = X[b, 0] + FE[f, 2] * box[0] - X[a, 0]
        e1 = X[b, 1] + FE[f, 3] * box[1] - X[a, 1]
        e2 = X[b, 2] + FE[f, 4] * box[2] - X[a, 2]
        for d in range(3):
            shifts[q, d] = FE[f, 2 + d]
        ar = np.sqrt(avec[f, 0] ** 2 + avec[f, 1] ** 2 + avec[f, 2] ** 2)
        area[q] = ar
        if wsum[f] > 0.0:
            for d in range(3):
                cen[q, d] = cnum[f, d] / wsum[f]
        else:
            cen[q, 0] = X[a, 0] + 0.5 * e0
            cen[q, 1] = X[a, 1] + 0.5 * e1
            cen[q, 2] = X[a, 2] + 0.5 * e2
        if ar > 0.0:
            n0, n1, n2 = avec[f, 0] / ar, avec[f, 1] / ar, avec[f, 2] / ar
        else:
            el = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            n0, n1, n2 = e0 / el, e1 / el, e2 / el
        if n0 * e0 + n1 * e1 + n2 * e2 < 0.0:
            n0, n1, n2 = -n0, -n1, -n2
        nrm[q, 0] = n0
        nrm[q, 1] = n1
        nrm[q, 2] = n2
        surf[a] += ar
        surf[b] += ar
        if ar > zero_tol:
            nf[a] += 1
            nf[b] += 1
        q += 1
    return slot, pairs, shifts, area, cen, nrm, surf, nf


@njit(cache=True)
def face_gradient(tets, table, zero_tol, wv, ws, wf, N):
    """Gradient (N, 3) of ``sum_i wv_i v_i + sum_i ws_i s_i + sum_f wf_f a_f`` from the edge
    table, per facet and per tetrahedron (no rings are walked).

    ``tets`` = ``(X, box, V, O, NB, NF, H, U, src, E, K)`` and ``table`` = ``(FE, slot, area,
    cen, nrm)`` (``wf`` and the compacted facet arrays in the order of ``slot``). Volume terms
    per facet as in :func:`._gradients.weighted_gradient`. Facet-area terms per tetrahedron t
    and each of its six edges (facet f, normal n): h_t sits on f's ring between the circumcentres
    of the two neighbours across the faces that hold the edge, and ``d a_f / d h_t = (h_next -
    h_prev) x n / 2`` (the gradient of the ring's triangles ``n . (h_i - m) x (h_{i+1} - m) / 2``,
    m any point of the plane, which drops out). The neighbours' centres are taken relative to
    h_t, so the difference keeps its digits.
    Then ``dh/dp`` once per tetrahedron, in its own frame.
    """
    X, box, V, O, NB, NF, H, U, src, E, K = tets
    FE, slot, area, cen, nrm = table
    F = slot.shape[0]
    Fcap = FE.shape[0]
    g = np.zeros((N, 3))
    cf = np.zeros(Fcap)  # c_f per slot, 0 where no facet-area term
    nn = np.zeros((Fcap, 3))
    for q in range(F):
        f = slot[q]
        i = FE[f, 0]
        j = FE[f, 1]
        pb0 = X[j, 0] + FE[f, 2] * box[0]
        pb1 = X[j, 1] + FE[f, 3] * box[1]
        pb2 = X[j, 2] + FE[f, 4] * box[2]
        dd = (pb0 - X[i, 0]) ** 2 + (pb1 - X[i, 1]) ** 2 + (pb2 - X[i, 2]) ** 2
        w = area[q] / np.sqrt(dd)
        wi = wv[i] * w
        wj = wv[j] * w
        gij0 = wi * (pb0 - cen[q, 0])
        gij1 = wi * (pb1 - cen[q, 1])
        gij2 = wi * (pb2 - cen[q, 2])
        gji0 = wj * (X[i, 0] - cen[q, 0])
        gji1 = wj * (X[i, 1] - cen[q, 1])
        gji2 = wj * (X[i, 2] - cen[q, 2])
        g[j, 0] += gij0 - gji0
        g[j, 1] += gij1 - gji1
        g[j, 2] += gij2 - gji2
        g[i, 0] += gji0 - gij0
        g[i, 1] += gji1 - gij1
        g[i, 2] += gji2 - gij2
        c = wf[q] + ws[i] + ws[j]
        if area[q] > zero_tol and c != 0.0:
            cf[f] = 0.5 * c
            nn[f, 0] = nrm[q, 0]
            nn[f, 1] = nrm[q, 1]
            nn[f, 2] = nrm[q, 2]
    gh = np.zeros((K, 3))
    D = np.empty((4, 3))
    for t in range(K):
        if cf[E[t, 0]] == 0.0 and cf[E[t, 1]] == 0.0 and cf[E[t, 2]] == 0.0 and cf[E[t, 3]] == 0.0 \
                and cf[E[t, 4]] == 0.0 and cf[E[t, 5]] == 0.0:
            continue  # no facet of t carries a facet-area term
        # the four neighbours' circumcentres in t's frame, relative to t's
        for k in range(4):
            hn0, hn1, hn2 = _neighbour_centre(box, V, O, NB, NF, H, t, k)
            D[k, 0] = hn0 - H[t, 0]
            D[k, 1] = hn1 - H[t, 1]
            D[k, 2] = hn2 - H[t, 2]
        gt0 = gt1 = gt2 = 0.0
        for e in range(6):
            f = E[t, e]
            c = cf[f]
            if c == 0.0:
                continue
            a = _EDGE_A[e]
            b = _EDGE_B[e]
            k1 = off_edge_vertex(a, b)
            k2 = 6 - a - b - k1
            if V[t, b] < V[t, a]:
                a, b = b, a
            # the faces opposite k1 and k2 hold the edge; h_t sits between their neighbours'
            # centres on the facet's ring, after the one across k1 where sg = +1 (as in
            # _face_edge): d(area)/dh_t = (h_next - h_prev) x n / 2, the 1/2 folded into c
            s = -c * _parity(a, b, k2, k1)
            x0, x1, x2 = _cross(D[k1, 0] - D[k2, 0], D[k1, 1] - D[k2, 1], D[k1, 2] - D[k2, 2],
                                nn[f, 0], nn[f, 1], nn[f, 2])
            gt0 += s * x0
            gt1 += s * x1
            gt2 += s * x2
        T = src[t]
        gh[T, 0] += gt0
        gh[T, 1] += gt1
        gh[T, 2] += gt2
    for T in range(K):
        g0 = gh[T, 0]
        g1 = gh[T, 1]
        g2 = gh[T, 2]
        if g0 == 0.0 and g1 == 0.0 and g2 == 0.0:
            continue
        o0 = g0
        o1 = g1
        o2 = g2
        for q in range(1, 4):
            coef = U[T, q - 1, 0] * g0 + U[T, q - 1, 1] * g1 + U[T, q - 1, 2] * g2
            v = V[T, q]
            c0 = coef * (X[v, 0] + O[T, q, 0] * box[0] - H[T, 0])
            c1 = coef * (X[v, 1] + O[T, q, 1] * box[1] - H[T, 1])
            c2 = coef * (X[v, 2] + O[T, q, 2] * box[2] - H[T, 2])
            g[v, 0] += c0
            g[v, 1] += c1
            g[v, 2] += c2
            o0 -= c0
            o1 -= c1
            o2 -= c2
        v = V[T, 0]
        g[v, 0] += o0
        g[v, 1] += o1
        g[v, 2] += o2
    return g


@njit(cache=True)
def edge_table_errors(V, O, E, FE, K):
    """Count the local edges whose facet slot is free or names another edge (other cells, or
    another shift), and the live slots that no tetrahedron names. Returns ``(n_wrong, n_unused,
    n_live)``."""
    Fcap = FE.shape[0]
    used = np.zeros(Fcap, dtype=np.bool_)
    wrong = 0
    for t in range(K):
        for e in range(6):
            f = E[t, e]
            if f < 0 or f >= Fcap or FE[f, 0] < 0:
                wrong += 1
                continue
            used[f] = True
            p, q = _EDGE_A[e], _EDGE_B[e]
            if V[t, q] < V[t, p]:
                p, q = q, p
            if FE[f, 0] != V[t, p] or FE[f, 1] != V[t, q]:
                wrong += 1
                continue
            for d in range(3):
                if FE[f, 2 + d] != O[t, q, d] - O[t, p, d]:
                    wrong += 1
                    break
    unused = 0
    live = 0
    for f in range(Fcap):
        if FE[f, 0] >= 0:
            live += 1
            if not used[f]:
                unused += 1
    return wrong, unused, live
