"""Bistellar flips on a periodic triangulation, with their lattice offsets (numba).

Arrays as in :mod:`._periodic_build`, plus the circumspheres ``C`` (cap, 3) (in each
tetrahedron's frame) and ``R2`` (cap,) (-1 for a flat or inverted tetrahedron, whose faces are
never flipped). A flip works in the frame of the tetrahedron it starts from: every other
tetrahedron involved is brought there by the translation across a shared face
(:func:`._periodic_build.translation`), and each new tetrahedron is stored with canonical
offsets (its vertex of smallest index at offset 0) and positive orientation. Outer neighbours are
relinked in O(1) through the mirror indices ``NF``.

A 2-3 flip replaces two tetrahedra glued along a face by three around the edge between their
apices (where that segment crosses the face); a 3-2 flip replaces the three tetrahedra around an
edge of degree three by two on the triangle of their other vertices. A 3-2 flip frees a slot,
which the next 2-3 flip takes; the slots still free at the end are filled with the last
tetrahedra, so rows ``0 .. K-1`` are the live ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._bowyer_watson import morton_order
from ._periodic_build import local_index, translation, vertex_position
from ._periodic_voronoi import _local_edge
from ._simplex import _cross

OK = 0
#: faces are left violated that no flip removes (a degenerate flip, an edge of degree > 3, a flip
#: the link condition forbids), a flip made a flat tetrahedron, or max_flips was reached
FAIL_STUCK = 3
#: the arrays are full (the caller grows them and calls again)
FAIL_CAPACITY = 4
#: a tetrahedron the move turned inside out (or flat) that no single flip unfolds
FAIL_INVERTED = 5

#: relative margin of the in-sphere test (a point closer to the sphere counts as on it)
INSPHERE_RTOL = 1e-12
#: relative orientation (6 V / longest edge^3) under which a tetrahedron counts as flat
FLAT = 1e-12


@njit(cache=True, inline="always")
def _orient4(p0, p1, p2, p3):
    a0, a1, a2 = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    b0, b1, b2 = p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]
    c0, c1, c2 = p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]
    x0, x1, x2 = _cross(b0, b1, b2, c0, c1, c2)
    return a0 * x0 + a1 * x1 + a2 * x2


@njit(cache=True)
def sphere(X, box, V, O, C, R2, t):
    """Store the circumsphere of tetrahedron t (in its frame); False (R2 = -1) if it is flat or
    inverted."""
    p0 = vertex_position(X, box, V, O, t, 0)
    p1 = vertex_position(X, box, V, O, t, 1)
    p2 = vertex_position(X, box, V, O, t, 2)
    p3 = vertex_position(X, box, V, O, t, 3)
    a0, a1, a2 = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    b0, b1, b2 = p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]
    c0, c1, c2 = p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]
    bc = _cross(b0, b1, b2, c0, c1, c2)
    ca = _cross(c0, c1, c2, a0, a1, a2)
    ab = _cross(a0, a1, a2, b0, b1, b2)
    d = a0 * bc[0] + a1 * bc[1] + a2 * bc[2]
    na = a0 * a0 + a1 * a1 + a2 * a2
    nb = b0 * b0 + b1 * b1 + b2 * b2
    nc = c0 * c0 + c1 * c1 + c2 * c2
    e = max(na, nb, nc)
    if d <= FLAT * e * np.sqrt(e):
        R2[t] = -1.0
        C[t, :] = np.nan
        return False
    r2 = 0.0
    for x in range(3):
        h = 0.5 * (na * bc[x] + nb * ca[x] + nc * ab[x]) / d
        C[t, x] = p0[x] + h
        r2 += h * h
    R2[t] = r2
    return True


@njit(cache=True, inline="always")
def _apex_position(X, box, V, O, NB, NF, t, k):
    """Index and position (in t's frame) of the apex of the neighbour across face k of t, and
    its offset there."""
    n = NB[t, k]
    y = NF[t, k]
    d0, d1, d2 = translation(V, O, NB, NF, t, k)
    b = V[n, y]
    o0 = O[n, y, 0] + d0
    o1 = O[n, y, 1] + d1
    o2 = O[n, y, 2] + d2
    return b, o0, o1, o2, (X[b, 0] + o0 * box[0], X[b, 1] + o1 * box[1], X[b, 2] + o2 * box[2])


@njit(cache=True, inline="always")
def violates(X, box, V, O, NB, NF, C, R2, t, k):
    """Whether the apex of the neighbour across face k of t lies strictly inside t's sphere."""
    n = NB[t, k]
    if R2[t] < 0.0 or R2[n] < 0.0:
        return False
    _, _, _, _, q = _apex_position(X, box, V, O, NB, NF, t, k)
    d = (q[0] - C[t, 0]) ** 2 + (q[1] - C[t, 1]) ** 2 + (q[2] - C[t, 2]) ** 2
    return d < R2[t] * (1.0 - INSPHERE_RTOL)


@njit(cache=True, inline="always")
def _work_position(X, box, wv, wo, q):
    v = wv[q]
    return (X[v, 0] + wo[q, 0] * box[0], X[v, 1] + wo[q, 1] * box[1], X[v, 2] + wo[q, 2] * box[2])


@njit(cache=True)
def _write(X, box, V, O, T, wv, wo, q0, q1, q2, q3):
    """Write tetrahedron T with the work vertices ``wv[q]`` at offsets ``wo[q]`` (one common
    frame), positively oriented (the first two swapped if needed), with canonical offsets."""
    o = _orient4(_work_position(X, box, wv, wo, q0), _work_position(X, box, wv, wo, q1),
                 _work_position(X, box, wv, wo, q2), _work_position(X, box, wv, wo, q3))
    if o < 0.0:
        q0, q1 = q1, q0
    a = q0
    if wv[q1] < wv[a]:
        a = q1
    if wv[q2] < wv[a]:
        a = q2
    if wv[q3] < wv[a]:
        a = q3
    V[T, 0] = wv[q0]
    V[T, 1] = wv[q1]
    V[T, 2] = wv[q2]
    V[T, 3] = wv[q3]
    for d in range(3):
        w = wo[a, d]
        O[T, 0, d] = wo[q0, d] - w
        O[T, 1, d] = wo[q1, d] - w
        O[T, 2, d] = wo[q2, d] - w
        O[T, 3, d] = wo[q3, d] - w


@njit(cache=True, inline="always")
def _edge_slot(V, t, u, v):
    """The local edge index (numbering of ._simplex) of the edge u-v of t."""
    lu = local_index(V, t, u)
    lv = local_index(V, t, v)
    return _local_edge(min(lu, lv), max(lu, lv))


@njit(cache=True, inline="always")
def _log_facet(jf, FE, ffree, f, i):
    """Journal facet slot f's row and free-list entry i before they change (when journaling)."""
    jon, jfs, jFE, jfi, jfv, jfn = jf
    if not jon[0]:
        return
    q = jfn[0]
    if q >= jfs.shape[0]:
        jon[1] = True  # overflow: the journal cannot restore any more
        return
    jfs[q] = f
    for d in range(5):
        jFE[q, d] = FE[f, d]
    jfi[q] = i
    jfv[q] = ffree[i] if i >= 0 else -1
    jfn[0] = q + 1


@njit(cache=True, inline="always")
def _new_facet(FE, ffree, fstate, wv, wo, q0, q1, jf):
    """A facet slot for the new edge between work vertices q0 and q1: a freed one, else the next
    unused. Returns the slot."""
    f0 = ffree[fstate[0] - 1] if fstate[0] > 0 else fstate[1]
    _log_facet(jf, FE, ffree, f0, -1)
    if fstate[0] > 0:
        fstate[0] -= 1
        f = ffree[fstate[0]]
    else:
        f = fstate[1]
        fstate[1] += 1
    if wv[q1] < wv[q0]:
        q0, q1 = q1, q0
    FE[f, 0] = wv[q0]
    FE[f, 1] = wv[q1]
    for d in range(3):
        FE[f, 2 + d] = wo[q1, d] - wo[q0, d]
    return f


@njit(cache=True, inline="always")
def _free_facet(FE, ffree, fstate, f, jf):
    _log_facet(jf, FE, ffree, f, fstate[0])
    FE[f, 0] = -1
    ffree[fstate[0]] = f
    fstate[0] += 1


@njit(cache=True, inline="always")
def _glue(NB, NF, t, k, n, y):
    """Glue face k of t to face y of n (both ways)."""
    NB[t, k] = n
    NF[t, k] = y
    NB[n, y] = t
    NF[n, y] = k


@njit(cache=True, inline="always")
def _distinct(xs, ys):
    """Whether the outer neighbours ``xs`` of a flip are pairwise distinct and none of the
    flipped tetrahedra ``ys`` (-1: none): the link condition of :mod:`._flips`."""
    for i in range(xs.shape[0]):
        u = xs[i]
        for j in range(ys.shape[0]):
            if u == ys[j]:
                return False
        for j in range(i + 1, xs.shape[0]):
            if xs[j] == u:
                return False
    return True


@njit(cache=True, inline="always")
def _take_slot(free, n_free, K):
    if n_free > 0:
        n_free -= 1
        return free[n_free], n_free, K
    return K, n_free, K + 1


@njit(cache=True)
def _flip23(X, box, V, O, NB, NF, C, R2, t, k, T2, wv, wo, ext, ext_f, et, we):
    """2-3 flip of face k of t into the slots t, n = NB[t, k] and T2. Returns the three slots;
    the caller has checked the flip (convex, link condition) and provided T2. The edge table
    ``et = (E, FE, ffree, fstate, jf)`` gets the new edge between the apices (``jf`` the facet
    journal of :func:`repair`); ``we`` (>= 10) is work space."""
    n = NB[t, k]
    b, ob0, ob1, ob2, _ = _apex_position(X, box, V, O, NB, NF, t, k)
    # work vertices in t's frame: 0 = a, 1 = b, 2..4 = the face f0, f1, f2
    wv[0] = V[t, k]
    wo[0, 0], wo[0, 1], wo[0, 2] = O[t, k, 0], O[t, k, 1], O[t, k, 2]
    wv[1] = b
    wo[1, 0], wo[1, 1], wo[1, 2] = ob0, ob1, ob2
    q = 2
    for x in range(4):
        if x != k:
            wv[q] = V[t, x]
            for dd in range(3):
                wo[q, dd] = O[t, x, dd]
            q += 1
    # outer neighbours: ext[i] across the face of t opposite f_i (faces with a), ext[3 + i]
    # across the face of n opposite f_i (faces with b), with the faces' indices there
    for i in range(3):
        lt = local_index(V, t, wv[2 + i])
        ln = local_index(V, n, wv[2 + i])
        ext[i] = NB[t, lt]
        ext_f[i] = NF[t, lt]
        ext[3 + i] = NB[n, ln]
        ext_f[3 + i] = NF[n, ln]
    E, FE, ffree, fstate, jf = et
    for i in range(3):
        we[i] = E[t, _edge_slot(V, t, wv[0], wv[2 + i])]  # a - f_i
        we[3 + i] = E[n, _edge_slot(V, n, wv[1], wv[2 + i])]  # b - f_i
        we[6 + i] = E[t, _edge_slot(V, t, wv[2 + i], wv[2 + (i + 1) % 3])]  # f_i - f_i+1
    fab = _new_facet(FE, ffree, fstate, wv, wo, 0, 1, jf)
    ids = (t, n, T2)
    for i in range(3):
        # tetrahedron i = (a, b, f_i, f_j), j = i + 1, opposite f_k (k = i + 2)
        _write(X, box, V, O, ids[i], wv, wo, 0, 1, 2 + i, 2 + (i + 1) % 3)
    for i in range(3):
        T = ids[i]
        fk = wv[2 + (i + 2) % 3]
        fi = wv[2 + i]
        # opposite a: n's face opposite f_k; opposite b: t's face opposite f_k
        _glue(NB, NF, T, local_index(V, T, wv[0]), ext[3 + (i + 2) % 3], ext_f[3 + (i + 2) % 3])
        _glue(NB, NF, T, local_index(V, T, wv[1]), ext[(i + 2) % 3], ext_f[(i + 2) % 3])
        # opposite f_i: the new tetrahedron (a, b, f_j, f_k), where the face is opposite f_k
        Tn = ids[(i + 1) % 3]
        _glue(NB, NF, T, local_index(V, T, fi), Tn, local_index(V, Tn, fk))
        # (opposite f_j: glued from the tetrahedron before, (a, b, f_k, f_i))
    for i in range(3):
        T = ids[i]
        j = (i + 1) % 3
        E[T, _edge_slot(V, T, wv[0], wv[1])] = fab
        E[T, _edge_slot(V, T, wv[0], wv[2 + i])] = we[i]
        E[T, _edge_slot(V, T, wv[0], wv[2 + j])] = we[j]
        E[T, _edge_slot(V, T, wv[1], wv[2 + i])] = we[3 + i]
        E[T, _edge_slot(V, T, wv[1], wv[2 + j])] = we[3 + j]
        E[T, _edge_slot(V, T, wv[2 + i], wv[2 + j])] = we[6 + i]
        sphere(X, box, V, O, C, R2, T)
    return ids


@njit(cache=True)
def _flip32(X, box, V, O, NB, NF, C, R2, t, k, n, m, ip0, ip1, ir, wv, wo, ext, ext_f, et, we):
    """3-2 flip of the edge p0-p1 of degree three around t, n = NB[t, k] and m (the neighbour of
    t across the face opposite r). t = (a, p0, p1, r) with a = vertex k, n = (b, p0, p1, r),
    m = (a, b, p0, p1); ``ip0, ip1, ir`` are local indices in t. The new (a, b, r, p0) and
    (a, b, r, p1) take the slots of t and n; m's slot is freed by the caller, the facet of the
    edge p0-p1 here (edge table ``et`` as in :func:`_flip23`)."""
    b, ob0, ob1, ob2, _ = _apex_position(X, box, V, O, NB, NF, t, k)
    # work vertices in t's frame: 0 = a, 1 = b, 2 = r, 3 = p0, 4 = p1
    wv[0] = V[t, k]
    wv[1] = b
    wv[2] = V[t, ir]
    wv[3] = V[t, ip0]
    wv[4] = V[t, ip1]
    for dd in range(3):
        wo[0, dd] = O[t, k, dd]
        wo[2, dd] = O[t, ir, dd]
        wo[3, dd] = O[t, ip0, dd]
        wo[4, dd] = O[t, ip1, dd]
    wo[1, 0], wo[1, 1], wo[1, 2] = ob0, ob1, ob2
    # outer faces: for p = p0 (j = 0) and p1 (j = 1), the faces without the other p:
    # t's (a, p, r), n's (b, p, r), m's (a, b, p)
    for j in range(2):
        other = wv[4 - j]  # p1 for j = 0, p0 for j = 1
        lt = local_index(V, t, other)
        ln = local_index(V, n, other)
        lm = local_index(V, m, other)
        ext[3 * j] = NB[t, lt]
        ext_f[3 * j] = NF[t, lt]
        ext[3 * j + 1] = NB[n, ln]
        ext_f[3 * j + 1] = NF[n, ln]
        ext[3 * j + 2] = NB[m, lm]
        ext_f[3 * j + 2] = NF[m, lm]
    E, FE, ffree, fstate, jf = et
    we[0] = E[m, _edge_slot(V, m, wv[0], wv[1])]  # a - b
    we[1] = E[t, _edge_slot(V, t, wv[0], wv[2])]  # a - r
    we[2] = E[t, _edge_slot(V, t, wv[0], wv[3])]  # a - p0
    we[3] = E[t, _edge_slot(V, t, wv[0], wv[4])]  # a - p1
    we[4] = E[n, _edge_slot(V, n, wv[1], wv[2])]  # b - r
    we[5] = E[n, _edge_slot(V, n, wv[1], wv[3])]  # b - p0
    we[6] = E[n, _edge_slot(V, n, wv[1], wv[4])]  # b - p1
    we[7] = E[t, _edge_slot(V, t, wv[2], wv[3])]  # r - p0
    we[8] = E[t, _edge_slot(V, t, wv[2], wv[4])]  # r - p1
    _free_facet(FE, ffree, fstate, E[t, _edge_slot(V, t, wv[3], wv[4])], jf)  # p0 - p1 goes
    A, B = t, n
    _write(X, box, V, O, A, wv, wo, 0, 1, 2, 3)
    _write(X, box, V, O, B, wv, wo, 0, 1, 2, 4)
    for j in range(2):
        T = A if j == 0 else B
        # opposite b: t's face; opposite a: n's face; opposite r: m's face; opposite p: the twin
        _glue(NB, NF, T, local_index(V, T, wv[1]), ext[3 * j], ext_f[3 * j])
        _glue(NB, NF, T, local_index(V, T, wv[0]), ext[3 * j + 1], ext_f[3 * j + 1])
        _glue(NB, NF, T, local_index(V, T, wv[2]), ext[3 * j + 2], ext_f[3 * j + 2])
    _glue(NB, NF, A, local_index(V, A, wv[3]), B, local_index(V, B, wv[4]))
    for j in range(2):
        T = A if j == 0 else B
        p = 3 + j
        E[T, _edge_slot(V, T, wv[0], wv[1])] = we[0]
        E[T, _edge_slot(V, T, wv[0], wv[2])] = we[1]
        E[T, _edge_slot(V, T, wv[0], wv[p])] = we[2 + j]
        E[T, _edge_slot(V, T, wv[1], wv[2])] = we[4]
        E[T, _edge_slot(V, T, wv[1], wv[p])] = we[5 + j]
        E[T, _edge_slot(V, T, wv[2], wv[p])] = we[7 + j]
    sphere(X, box, V, O, C, R2, A)
    sphere(X, box, V, O, C, R2, B)
    return A, B


@njit(cache=True)
def _move(V, O, NB, NF, E, C, R2, src, dst):
    """Move tetrahedron src into slot dst, relinking its neighbours through the mirrors."""
    for e in range(6):
        E[dst, e] = E[src, e]
    for x in range(4):
        V[dst, x] = V[src, x]
        for d in range(3):
            O[dst, x, d] = O[src, x, d]
        NB[dst, x] = NB[src, x]
        NF[dst, x] = NF[src, x]
    for x in range(4):
        NB[NB[dst, x], NF[dst, x]] = dst
    for d in range(3):
        C[dst, d] = C[src, d]
    R2[dst] = R2[src]


@njit(cache=True)
def compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead):
    """Fill the dead slots ``free[:n_free]`` with the last live tetrahedra (``dead`` marks dead
    slots). Returns the new K."""
    for i in range(n_free):
        h = free[i]
        while K > 0 and dead[K - 1]:
            K -= 1
        if h >= K:
            continue
        L = K - 1
        _move(V, O, NB, NF, E, C, R2, L, h)
        dead[h] = False
        dead[L] = True
        K -= 1
    while K > 0 and dead[K - 1]:
        K -= 1
    return K


@njit(cache=True, inline="always")
def _orient_scale(X, box, V, O, t):
    p0 = vertex_position(X, box, V, O, t, 0)
    p1 = vertex_position(X, box, V, O, t, 1)
    p2 = vertex_position(X, box, V, O, t, 2)
    p3 = vertex_position(X, box, V, O, t, 3)
    e = 0.0
    for p in (p1, p2, p3):
        e = max(e, (p[0] - p0[0]) ** 2 + (p[1] - p0[1]) ** 2 + (p[2] - p0[2]) ** 2)
    return _orient4(p0, p1, p2, p3), e * np.sqrt(e)


@njit(cache=True, inline="always")
def _positive_with(X, box, V, O, t, x, q):
    """Whether t with vertex x moved to the position q (in t's frame) is positive and not flat,
    in t's vertex order (the orientation the triangulation gives it)."""
    p = [vertex_position(X, box, V, O, t, 0), vertex_position(X, box, V, O, t, 1),
         vertex_position(X, box, V, O, t, 2), vertex_position(X, box, V, O, t, 3)]
    p[x] = q
    e = 0.0
    for i in range(1, 4):
        e = max(e, (p[i][0] - p[0][0]) ** 2 + (p[i][1] - p[0][1]) ** 2 + (p[i][2] - p[0][2]) ** 2)
    return _orient4(p[0], p[1], p[2], p[3]) > FLAT * e * np.sqrt(e)


@njit(cache=True)
def _unfold(X, box, V, O, NB, NF, C, R2, t, free, n_free, K, dead, wv, wo, ext, ext_f, ys, et, we):
    """Flip away the inverted tetrahedron t by the first 2-3 flip of one of its faces, or 3-2 flip
    of one of its edges of degree three, whose new tetrahedra are all positive in the
    orientation the triangulation gives them (t's vertex order, the vertex that leaves replaced
    by the one that comes), as :func:`._flips._unfold` does. Returns
    ``(kind, n_free, K, slots)``: kind 0 when no flip fits, 2 or 3 for the flip made, and the
    slots of the new tetrahedra (-1 where none); the caller has checked room for one
    tetrahedron."""
    for k in range(4):
        n = NB[t, k]
        _, _, _, _, pb = _apex_position(X, box, V, O, NB, NF, t, k)
        ok = True
        for x in range(4):
            if x != k and not _positive_with(X, box, V, O, t, x, pb):
                ok = False
                break
        if not ok:
            continue
        q = 0
        for x in range(4):
            if x != k:
                ext[q] = NB[t, x]
                ext[3 + q] = NB[n, local_index(V, n, V[t, x])]
                q += 1
        ys[0] = t
        ys[1] = n
        ys[2] = -1
        if not _distinct(ext, ys):
            continue
        T2, n_free, K = _take_slot(free, n_free, K)
        dead[T2] = False
        ids = _flip23(X, box, V, O, NB, NF, C, R2, t, k, T2, wv, wo, ext, ext_f, et, we)
        return 2, n_free, K, ids
    for ip in range(3):
        for iq in range(ip + 1, 4):
            # edge (p, q) of t; r, s its other vertices; n_r, n_s across the faces opposite them,
            # which must share the face (p, q, x) with x the apex of n_r
            ir = 0
            while ir == ip or ir == iq:
                ir += 1
            is_ = 6 - ip - iq - ir
            n_r = NB[t, ir]
            n_s = NB[t, is_]
            if n_r == n_s:
                continue
            x, _, _, _, px = _apex_position(X, box, V, O, NB, NF, t, ir)
            lx = local_index(V, n_s, x)
            if V[n_s, lx] != x:
                continue
            if NB[n_r, local_index(V, n_r, V[t, is_])] != n_s:
                continue
            if not (_positive_with(X, box, V, O, t, iq, px) and _positive_with(X, box, V, O, t, ip, px)):
                continue
            # as a Delaunay 3-2 flip around the edge p-q: n_s = (r, p, q, x) with r its vertex
            # opposite the face shared with n_r, n_r = (s, p, q, x), t = (r, s, p, q)
            kr = local_index(V, n_s, V[t, ir])
            lp = local_index(V, n_s, V[t, ip])
            lq = local_index(V, n_s, V[t, iq])
            if NB[n_s, kr] != n_r or NB[n_s, lx] != t:
                continue
            if not _same_translate(V, O, NB, NF, n_s, lx, kr, local_index(V, n_r, x)):
                continue
            pv = V[t, ip]
            qv = V[t, iq]
            ext[0] = NB[n_s, lq]
            ext[1] = NB[n_s, lp]
            ext[2] = NB[n_r, local_index(V, n_r, qv)]
            ext[3] = NB[n_r, local_index(V, n_r, pv)]
            ext[4] = NB[t, iq]
            ext[5] = NB[t, ip]
            ys[0] = n_s
            ys[1] = n_r
            ys[2] = t
            if not _distinct(ext, ys):
                continue
            A, B = _flip32(X, box, V, O, NB, NF, C, R2, n_s, kr, n_r, t, lp, lq, lx, wv, wo, ext, ext_f, et, we)
            dead[t] = True
            R2[t] = -1.0
            free[n_free] = t
            n_free += 1
            return 3, n_free, K, (A, B, -1)
    return 0, n_free, K, (-1, -1, -1)


@njit(cache=True)
def _log_ring(V, O, NB, NF, E, t, K0, jt):
    """Journal t, its neighbours and theirs (every tetrahedron an unfolding flip of t can
    change) that are not journaled yet. False if the journal is full."""
    jmark, jslot, jV, jO, jNB, jNF, jE, jn = jt
    for i in range(5):
        u = t if i == 0 else NB[t, i - 1]
        for j in range(5):
            w = u if j == 0 else NB[u, j - 1]
            if w < 0 or w >= K0 or jmark[w]:
                continue
            q = jn[0]
            if q >= jslot.shape[0]:
                return False
            jmark[w] = True
            jslot[q] = w
            for x in range(4):
                jV[q, x] = V[w, x]
                jNB[q, x] = NB[w, x]
                jNF[q, x] = NF[w, x]
                for d in range(3):
                    jO[q, x, d] = O[w, x, d]
            for e in range(6):
                jE[q, e] = E[w, e]
            jn[0] = q + 1
    return True


@njit(cache=True)
def _rollback(V, O, NB, NF, E, FE, ffree, fstate, fstate0, jt, jf):
    """Undo the journaled changes: tetrahedra back to their first journaled rows, facet slots and
    free-list entries back in reverse order, the free-list state back to ``fstate0``."""
    jmark, jslot, jV, jO, jNB, jNF, jE, jn = jt
    for q in range(jn[0]):
        w = jslot[q]
        for x in range(4):
            V[w, x] = jV[q, x]
            NB[w, x] = jNB[q, x]
            NF[w, x] = jNF[q, x]
            for d in range(3):
                O[w, x, d] = jO[q, x, d]
        for e in range(6):
            E[w, e] = jE[q, e]
    jon, jfs, jFE, jfi, jfv, jfn = jf
    for q in range(jfn[0] - 1, -1, -1):
        f = jfs[q]
        for d in range(5):
            FE[f, d] = jFE[q, d]
        if jfi[q] >= 0:
            ffree[jfi[q]] = jfv[q]
    fstate[0] = fstate0[0]
    fstate[1] = fstate0[1]


@njit(cache=True)
def repair(X, box, V, O, NB, NF, et, K, max_flips):
    """Flip the periodic triangulation of the moved points ``X`` Delaunay again.

    Every circumsphere is recomputed. Tetrahedra the move turned inside out are first flipped
    away where one 2-3 or 3-2 flip makes everything around them positive (:func:`_unfold`). If
    one is left (or a tetrahedron is flat), the repair undoes those flips and stops
    (FAIL_INVERTED): they are journaled, so the arrays are then the triangulation as it was
    before the call (K included), and the caller can make the move in shorter parts. Then faces
    whose neighbour's apex lies inside the sphere are flipped away, by a 2-3 flip where the
    segment between the two apices crosses the face and a 3-2 flip where it passes beside an
    edge of degree three (the three tetrahedra around it the same translates seen from every
    side), each with the link condition of :mod:`._flips`. Faces that no such flip removes (a
    degenerate flip, an edge of degree > 3) are passed over and make the repair fail at the end
    if still violated (FAIL_STUCK); the arrays are then a triangulation combinatorially, not a
    Delaunay one, and the caller rebuilds.

    ``et = (E, FE, ffree, fstate)`` is the edge table of :mod:`._periodic_voronoi` (facet slot
    of every local edge, the facets' cells and shifts, the freed slots and ``fstate`` = (number
    freed, next unused)), kept up to date by every flip.

    Returns ``(status, K, n_flips23, n_flips32)``.
    """
    cap = V.shape[0]
    C = np.empty((cap, 3))
    R2 = np.empty(cap)
    dead = np.zeros(cap, dtype=np.bool_)
    stack = np.empty(4 * K + 64, dtype=np.int64)
    top = 0
    inverted = np.empty(64, dtype=np.int64)  # inverted or flat tetrahedra
    n_inv = 0
    for t in range(K):
        if not sphere(X, box, V, O, C, R2, t):
            n_inv = _note(inverted, n_inv, t)
            inverted = _grown(inverted, n_inv)
            continue
        lim = R2[t] * (1.0 - INSPHERE_RTOL)
        viol = False
        for k in range(4):
            n = NB[t, k]
            if n < t and R2[n] >= 0.0:
                _, _, _, _, q = _apex_position(X, box, V, O, NB, NF, t, k)
                dq = (q[0] - C[t, 0]) ** 2 + (q[1] - C[t, 1]) ** 2 + (q[2] - C[t, 2]) ** 2
                viol |= dq < lim
        if viol:
            stack[top] = t
            top += 1
    free = np.empty(max_flips + n_inv + 8, dtype=np.int64)
    n_free = 0
    wv = np.empty(5, dtype=np.int64)
    wo = np.empty((5, 3), dtype=np.int64)
    ext = np.empty(6, dtype=np.int64)
    ext_f = np.empty(6, dtype=np.int64)
    ys = np.empty(3, dtype=np.int64)
    xs = np.empty(3, dtype=np.int64)
    we = np.empty(12, dtype=np.int64)
    # journal of the unfolding phase (see _log_ring, _log_facet)
    E, FE, ffree, fstate = et
    K0 = K
    fstate0 = fstate.copy()
    JCAP = 64 * 17 + 64
    jt = (np.zeros(K, dtype=np.bool_), np.empty(JCAP, dtype=np.int64), np.empty((JCAP, 4), dtype=np.int64),
          np.empty((JCAP, 4, 3), dtype=np.int8), np.empty((JCAP, 4), dtype=np.int64),
          np.empty((JCAP, 4), dtype=np.int8), np.empty((JCAP, 6), dtype=np.int64), np.zeros(1, dtype=np.int64))
    jf = (np.array([n_inv > 0, False]), np.empty(256, dtype=np.int64), np.empty((256, 5), dtype=np.int64),
          np.empty(256, dtype=np.int64), np.empty(256, dtype=np.int64), np.zeros(1, dtype=np.int64))
    et = (E, FE, ffree, fstate, jf)
    journal_ok = True
    passed = np.empty(64, dtype=np.int64)
    n_passed = 0
    n23 = 0
    n32 = 0
    # tetrahedra the move turned inside out: flipped away first where one flip makes everything
    # around them positive again; where none does, the repair gives up before any Delaunay flip
    # (flips in a triangulation that is not valid geometrically can tie it in knots)
    failed = False
    for y in range(n_inv):
        t = inverted[y]
        if dead[t] or R2[t] >= 0.0:
            continue  # taken by an earlier unfolding
        d6, e3 = _orient_scale(X, box, V, O, t)
        if d6 > 0.0:
            failed = True  # flat, not inverted: no flip unfolds it
            break
        if K + 1 > cap and n_free == 0:
            _rollback(V, O, NB, NF, E, FE, ffree, fstate, fstate0, jt, jf)
            return FAIL_CAPACITY, K0, 0, 0
        if top + 3 > stack.shape[0]:
            stack = _grow_stack(stack)
        journal_ok = journal_ok and _log_ring(V, O, NB, NF, E, t, K0, jt)
        if not journal_ok:
            jf[0][1] = True
        kind, n_free, K, ids = _unfold(X, box, V, O, NB, NF, C, R2, t, free, n_free, K, dead, wv, wo, ext, ext_f,
                                       ys, et, we)
        if kind == 0:
            failed = True
            break
        if kind == 2:
            n23 += 1
        else:
            n32 += 1
        for i in range(3):
            if ids[i] >= 0:
                stack[top] = ids[i]
                top += 1
    if not failed:
        for y in range(n_inv):
            t = inverted[y]
            if not dead[t] and R2[t] < 0.0:
                failed = True
    if failed:
        if jf[0][1]:  # the journal overflowed: cannot undo, the caller rebuilds
            return FAIL_STUCK, compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead), n23, n32
        _rollback(V, O, NB, NF, E, FE, ffree, fstate, fstate0, jt, jf)
        return FAIL_INVERTED, K0, n23, n32
    jf[0][0] = False  # the Delaunay flips are not journaled
    while top > 0:
        top -= 1
        t = stack[top]
        if t >= K or dead[t] or R2[t] < 0.0:
            continue
        for k in range(4):
            if not violates(X, box, V, O, NB, NF, C, R2, t, k):
                continue
            n = NB[t, k]
            b, _, _, _, pb = _apex_position(X, box, V, O, NB, NF, t, k)
            pa = vertex_position(X, box, V, O, t, k)
            q = 0
            for x in range(4):
                if x != k:
                    xs[q] = x
                    q += 1
            f0 = vertex_position(X, box, V, O, t, xs[0])
            f1 = vertex_position(X, box, V, O, t, xs[1])
            f2 = vertex_position(X, box, V, O, t, xs[2])
            o0 = _orient4(f0, f1, pa, pb)
            o1 = _orient4(f1, f2, pa, pb)
            o2 = _orient4(f2, f0, pa, pb)
            if o0 == 0.0 or o1 == 0.0 or o2 == 0.0:
                n_passed = _note(passed, n_passed, t)
                passed = _grown(passed, n_passed)
                continue
            if (o0 > 0) == (o1 > 0) == (o2 > 0):
                # 2-3: the outer neighbours must be distinct and none of t, n
                for i in range(3):
                    ext[i] = NB[t, local_index(V, t, V[t, xs[i]])]
                    ext[3 + i] = NB[n, local_index(V, n, V[t, xs[i]])]
                ys[0] = t
                ys[1] = n
                ys[2] = -1
                if not _distinct(ext, ys):
                    n_passed = _note(passed, n_passed, t)
                    passed = _grown(passed, n_passed)
                    continue
                if K + 1 > cap and n_free == 0:
                    return FAIL_CAPACITY, compact(V, O, NB, NF, et[0], C, R2, K, free, n_free, dead), n23, n32
                if top + 3 > stack.shape[0]:
                    stack = _grow_stack(stack)
                T2, n_free, K = _take_slot(free, n_free, K)
                dead[T2] = False
                ids = _flip23(X, box, V, O, NB, NF, C, R2, t, k, T2, wv, wo, ext, ext_f, et, we)
                for i in range(3):
                    stack[top] = ids[i]
                    top += 1
                n23 += 1
                break
            # 3-2: the edge a-b passes beside has the orientation with the odd sign
            odd = -1
            if (o0 > 0) != (o1 > 0) and (o0 > 0) != (o2 > 0):
                odd = 0
            elif (o1 > 0) != (o0 > 0) and (o1 > 0) != (o2 > 0):
                odd = 1
            elif (o2 > 0) != (o0 > 0) and (o2 > 0) != (o1 > 0):
                odd = 2
            if odd < 0:
                n_passed = _note(passed, n_passed, t)
                passed = _grown(passed, n_passed)
                continue
            ip0 = xs[odd]
            ip1 = xs[(odd + 1) % 3]
            ir = xs[(odd + 2) % 3]
            m = NB[t, ir]  # across (a, p0, p1)
            ln_r = local_index(V, n, V[t, ir])
            if NB[n, ln_r] != m or R2[m] < 0.0 or not _same_translate(V, O, NB, NF, t, ir, k, ln_r):
                n_passed = _note(passed, n_passed, t)
                passed = _grown(passed, n_passed)
                continue  # the edge has degree > 3 (or the third tetrahedron is damaged)
            # link condition over the six outer faces
            p0v = V[t, ip0]
            p1v = V[t, ip1]
            ext[0] = NB[t, ip1]
            ext[1] = NB[t, ip0]
            ext[2] = NB[n, local_index(V, n, p1v)]
            ext[3] = NB[n, local_index(V, n, p0v)]
            ext[4] = NB[m, local_index(V, m, p1v)]
            ext[5] = NB[m, local_index(V, m, p0v)]
            ys[0] = t
            ys[1] = n
            ys[2] = m
            if not _distinct(ext, ys):
                n_passed = _note(passed, n_passed, t)
                passed = _grown(passed, n_passed)
                continue
            if top + 2 > stack.shape[0]:
                stack = _grow_stack(stack)
            A, B = _flip32(X, box, V, O, NB, NF, C, R2, t, k, n, m, ip0, ip1, ir, wv, wo, ext, ext_f, et, we)
            dead[m] = True
            R2[m] = -1.0
            free[n_free] = m
            n_free += 1
            stack[top] = A
            stack[top + 1] = B
            top += 2
            n32 += 1
            break
        if n23 + n32 > max_flips:
            return FAIL_STUCK, compact(V, O, NB, NF, et[0], C, R2, K, free, n_free, dead), n23, n32
    K = compact(V, O, NB, NF, et[0], C, R2, K, free, n_free, dead)
    # success: no tetrahedron flat or inverted, no face violated
    for t in range(K):
        if R2[t] < 0.0:
            return FAIL_STUCK, K, n23, n32
    if n_passed:
        for t in range(K):
            for k in range(4):
                if violates(X, box, V, O, NB, NF, C, R2, t, k):
                    return FAIL_STUCK, K, n23, n32
    return OK, K, n23, n32


@njit(cache=True, inline="always")
def _same_translate(V, O, NB, NF, t, ir, k, ln_r):
    """Whether the tetrahedron m across face ir of t, reached from n = NB[t, k] across its face
    ln_r, is the same translate both ways: d(t -> m) == d(t -> n) + d(n -> m)."""
    n = NB[t, k]
    a0, a1, a2 = translation(V, O, NB, NF, t, ir)
    b0, b1, b2 = translation(V, O, NB, NF, t, k)
    c0, c1, c2 = translation(V, O, NB, NF, n, ln_r)
    return a0 == b0 + c0 and a1 == b1 + c1 and a2 == b2 + c2


@njit(cache=True, inline="always")
def _note(passed, n_passed, t):
    if n_passed < passed.shape[0]:
        passed[n_passed] = t
    return n_passed + 1


@njit(cache=True, inline="always")
def _grown(passed, n_passed):
    if n_passed < passed.shape[0]:
        return passed
    g = np.empty(2 * passed.shape[0], dtype=np.int64)
    g[: passed.shape[0]] = passed
    return g


@njit(cache=True)
def _grow_stack(stack):
    g = np.empty(2 * stack.shape[0], dtype=np.int64)
    g[: stack.shape[0]] = stack
    return g


@njit(cache=True)
def renumber(X, box, V, O, NB, NF, E, FE, K):
    """Renumber the tetrahedra along a Morton curve of their centroids (wrapped into the box) and
    the facets in the order the tetrahedra first name them, in place: flips scatter new
    tetrahedra and facets over free slots, and the passes over faces then miss the cache. Every
    facet slot ends up live (``0 .. F-1``). Returns F."""
    cent = np.empty((K, 3))
    for t in range(K):
        for d in range(3):
            c = 0.0
            for x in range(4):
                c += X[V[t, x], d] + O[t, x, d] * box[d]
            c *= 0.25
            cent[t, d] = c - np.floor(c / box[d]) * box[d]
    order = morton_order(cent, np.zeros(3), box, 10)
    inv = np.empty(K, dtype=np.int64)
    for i in range(K):
        inv[order[i]] = i
    V2 = np.empty((K, 4), dtype=np.int64)
    O2 = np.empty((K, 4, 3), dtype=np.int8)
    NB2 = np.empty((K, 4), dtype=np.int64)
    NF2 = np.empty((K, 4), dtype=np.int8)
    E2 = np.empty((K, 6), dtype=np.int64)
    for i in range(K):
        t = order[i]
        for x in range(4):
            V2[i, x] = V[t, x]
            NB2[i, x] = inv[NB[t, x]]
            NF2[i, x] = NF[t, x]
            for d in range(3):
                O2[i, x, d] = O[t, x, d]
        for e in range(6):
            E2[i, e] = E[t, e]
    Fcap = FE.shape[0]
    fnew = np.full(Fcap, -1, dtype=np.int64)
    F = 0
    for i in range(K):
        for e in range(6):
            f = E2[i, e]
            if fnew[f] < 0:
                fnew[f] = F
                F += 1
            E2[i, e] = fnew[f]
    FE2 = np.full((Fcap, 5), -1, dtype=np.int64)
    for f in range(Fcap):
        if fnew[f] >= 0:
            for d in range(5):
                FE2[fnew[f], d] = FE[f, d]
    V[:K] = V2
    O[:K] = O2
    NB[:K] = NB2
    NF[:K] = NF2
    E[:K] = E2
    FE[:] = FE2
    return F
