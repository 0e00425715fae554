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

What flips cannot mend (a tetrahedron turned inside out that no single flip unfolds, a face
that no 2-3 / 3-2 flip removes) is cut out with its surroundings and filled with the Delaunay
tetrahedra of its own vertices (:mod:`._periodic_local`); :func:`repair` journals what it
changes where that may be needed, so that a failure can be undone.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _periodic_local as PL
from ._bowyer_watson import morton_order
from ._periodic_build import translation, vertex_position
from ._simplex import _cross, local_edge, local_index, orient4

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
#: rounds of local re-triangulation of what the Delaunay flips leave, each followed by flips
MAX_LOCAL_ROUNDS = 4
#: the local re-triangulation is not tried on more damaged tetrahedra than max(MIN_DAMAGE_CAP,
#: K // DAMAGE_FRACTION): past that (a move far larger than a dynamics step) the regions cost
#: more than a fresh build, and the repair gives up at once (the caller bisects or rebuilds)
MIN_DAMAGE_CAP = 64
DAMAGE_FRACTION = 16


@njit(cache=True, inline="always")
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
def _violated_below(X, box, V, O, NB, NF, C, R2, t):
    """Whether the apex of a neighbour of t of smaller index lies strictly inside t's sphere
    (each face tested once, from its tetrahedron of larger index, whose sphere is the one
    computed later in a pass over 0 .. K-1)."""
    lim = R2[t] * (1.0 - INSPHERE_RTOL)
    viol = False
    for k in range(4):
        n = NB[t, k]
        if n < t and R2[n] >= 0.0:
            _, _, _, _, q = _apex_position(X, box, V, O, NB, NF, t, k)
            dq = (q[0] - C[t, 0]) ** 2 + (q[1] - C[t, 1]) ** 2 + (q[2] - C[t, 2]) ** 2
            viol |= dq < lim
    return viol


@njit(cache=True)
def needs_repair(X, box, V, O, NB, NF, K):
    """Whether :func:`repair` would change anything at the present positions: a tetrahedron flat
    or inverted, or a face whose neighbour's apex lies strictly inside the sphere (its first
    pass, without the work arrays: a kernel that compiles in seconds where :func:`repair`
    takes minutes)."""
    C = np.empty((K, 3))
    R2 = np.empty(K)
    for t in range(K):
        if not sphere(X, box, V, O, C, R2, t):
            return True
        if _violated_below(X, box, V, O, NB, NF, C, R2, t):
            return True
    return False


@njit(cache=True, inline="always")
def _work_position(X, box, wv, wo, q):
    v = wv[q]
    return (X[v, 0] + wo[q, 0] * box[0], X[v, 1] + wo[q, 1] * box[1], X[v, 2] + wo[q, 2] * box[2])


@njit(cache=True, inline="always")
def _write(X, box, V, O, T, wv, wo, q0, q1, q2, q3):
    """Write tetrahedron T with the work vertices ``wv[q]`` at offsets ``wo[q]`` (one common
    frame), positively oriented (the first two swapped if needed), with canonical offsets."""
    o = orient4(_work_position(X, box, wv, wo, q0), _work_position(X, box, wv, wo, q1),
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
    return local_edge(min(lu, lv), max(lu, lv))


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
    return orient4(p0, p1, p2, p3), e * np.sqrt(e)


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
    return orient4(p[0], p[1], p[2], p[3]) > FLAT * e * np.sqrt(e)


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


@njit(cache=True, inline="always")
def _log_tet(V, O, NB, NF, E, w, K0, jt):
    """Journal tetrahedron w before it changes, unless journaled already or new in this repair
    (slots from K0 on are dropped by a rollback). The caller has made room (:func:`_tet_room`)."""
    jmark, jslot, jV, jO, jNB, jNF, jE, jn = jt
    if w < 0 or w >= K0 or jmark[w]:
        return
    q = jn[0]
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


@njit(cache=True)
def _log_ring(V, O, NB, NF, E, t, K0, jt):
    """Journal t, its neighbours and theirs (every tetrahedron an unfolding flip of t can
    change: at most 21 rows, for which the caller has made room)."""
    for i in range(5):
        u = t if i == 0 else NB[t, i - 1]
        for j in range(5):
            _log_tet(V, O, NB, NF, E, u if j == 0 else NB[u, j - 1], K0, jt)


@njit(cache=True, inline="always")
def _flip_log(V, O, NB, NF, E, t, n, m, ext, K0, jt):
    """Journal the tetrahedra a Delaunay flip changes: t, n, m (-1 for a 2-3 flip) and the outer
    neighbours ``ext``, which are relinked (the caller has made room)."""
    _log_tet(V, O, NB, NF, E, t, K0, jt)
    _log_tet(V, O, NB, NF, E, n, K0, jt)
    _log_tet(V, O, NB, NF, E, m, K0, jt)
    for i in range(ext.shape[0]):
        _log_tet(V, O, NB, NF, E, ext[i], K0, jt)


@njit(cache=True)
def _tet_room(jt, need):
    """The tetrahedron journal with room for ``need`` more rows (doubled when short)."""
    jmark, jslot, jV, jO, jNB, jNF, jE, jn = jt
    n = jn[0]
    if n + need <= jslot.shape[0]:
        return jt
    c = max(2 * jslot.shape[0], n + need)
    s2 = np.empty(c, dtype=np.int64)
    V2 = np.empty((c, 4), dtype=np.int64)
    O2 = np.empty((c, 4, 3), dtype=np.int8)
    NB2 = np.empty((c, 4), dtype=np.int64)
    NF2 = np.empty((c, 4), dtype=np.int8)
    E2 = np.empty((c, 6), dtype=np.int64)
    s2[:n] = jslot[:n]
    V2[:n] = jV[:n]
    O2[:n] = jO[:n]
    NB2[:n] = jNB[:n]
    NF2[:n] = jNF[:n]
    E2[:n] = jE[:n]
    return (jmark, s2, V2, O2, NB2, NF2, E2, jn)


@njit(cache=True)
def _facet_room(jf, need):
    """The facet journal with room for ``need`` more entries (doubled when short)."""
    jon, jfs, jFE, jfi, jfv, jfn = jf
    n = jfn[0]
    if n + need <= jfs.shape[0]:
        return jf
    c = max(2 * jfs.shape[0], n + need)
    fs2 = np.empty(c, dtype=np.int64)
    FE2 = np.empty((c, 5), dtype=np.int64)
    fi2 = np.empty(c, dtype=np.int64)
    fv2 = np.empty(c, dtype=np.int64)
    fs2[:n] = jfs[:n]
    FE2[:n] = jFE[:n]
    fi2[:n] = jfi[:n]
    fv2[:n] = jfv[:n]
    return (jon, fs2, FE2, fi2, fv2, jfn)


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
def _write_region(X, box, V, O, NB, NF, C, R2, dead, free, n_free, K, R, pl, et):
    """Replace the region ``R`` by the filling ``pl`` of :func:`._periodic_local.plan`.

    The new tetrahedra take R's slots, then free ones, then new ones at K (the caller has checked
    the capacity); R's slots left over are freed. Each is written in its local vertex order
    (positive in the region's frame) with canonical offsets, glued to the others and to the
    outside, its edges given their old facet slots or new ones (the old edges that are gone freed),
    and its circumsphere stored. Returns ``(ok, free, n_free, K, slots)``: ok is False when a new
    tetrahedron is flat in its own frame."""
    _, wv, wo, TL, TN, TF, TE, bo, bj, ea, eb, freed = pl
    r = R.shape[0]
    m = TL.shape[0]
    E, FE, ffree, fstate, jf = et
    gid = np.empty(m, dtype=np.int64)
    for qi in range(m):
        if qi < r:
            gid[qi] = R[qi]
        else:
            T, n_free, K = _take_slot(free, n_free, K)
            gid[qi] = T
        dead[gid[qi]] = False
    if m < r:
        if n_free + r - m > free.shape[0]:
            g = np.empty(2 * (n_free + r - m), dtype=np.int64)
            g[:n_free] = free[:n_free]
            free = g
        for i in range(m, r):
            s = R[i]
            dead[s] = True
            R2[s] = -1.0
            free[n_free] = s
            n_free += 1
    for f in freed:
        _free_facet(FE, ffree, fstate, f, jf)
    fnew = np.empty(ea.shape[0], dtype=np.int64)
    for j in range(ea.shape[0]):
        fnew[j] = _new_facet(FE, ffree, fstate, wv, wo, ea[j], eb[j], jf)
    for qi in range(m):
        G = gid[qi]
        a = TL[qi, 0]
        for x in range(1, 4):
            if wv[TL[qi, x]] < wv[a]:
                a = TL[qi, x]
        for x in range(4):
            q = TL[qi, x]
            V[G, x] = wv[q]
            for d in range(3):
                O[G, x, d] = wo[q, d] - wo[a, d]
    for qi in range(m):
        G = gid[qi]
        for k in range(4):
            tn = TN[qi, k]
            if tn < 0:
                _glue(NB, NF, G, k, bo[-1 - tn], bj[-1 - tn])
            else:
                NB[G, k] = gid[tn]
                NF[G, k] = TF[qi, k]
        for e in range(6):
            te = TE[qi, e]
            E[G, e] = te if te >= 0 else fnew[-1 - te]
    ok = True
    for qi in range(m):
        ok &= sphere(X, box, V, O, C, R2, gid[qi])
    return ok, free, n_free, K, gid


@njit(cache=True)
def _undo(V, O, NB, NF, C, R2, dead, free, n_free, K, K0, fstate0, et, jt, status, n23, n32):
    """Give up a journaled repair: the arrays back to what they were before it (K0 live
    tetrahedra), the result ``(status, K0, n23, n32, 0)`` of :func:`repair`. Should the facet
    journal have overflowed (the callers make room, so it does not), nothing can be undone: the
    arrays are compacted and FAIL_STUCK makes the caller rebuild."""
    E, FE, ffree, fstate, jf = et
    if jf[0][1]:
        return FAIL_STUCK, compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead), n23, n32, 0
    _rollback(V, O, NB, NF, E, FE, ffree, fstate, fstate0, jt, jf)
    return status, K0, n23, n32, 0


#: a local re-triangulation failed for want of room (the caller grows the arrays)
_LOCAL_CAPACITY = -1
#: a region was written whose new tetrahedron is flat in its own frame (the arrays changed)
_LOCAL_WRITTEN_FLAT = -2


@njit(cache=True)
def _fill(X, box, V, O, NB, NF, C, R2, dead, free, n_free, K, K0, group, rings, ws, et, jt, journal):
    """Re-triangulate the region around the tetrahedra ``group`` (:func:`._periodic_local.region`
    with ``rings``), journaled first with ``journal``. Returns ``(status, free, n_free, K, slots,
    stamp, jt, et)``: status OK (the region's tetrahedra, marked ``stamp`` in the workspace's
    tetrahedron marks, are replaced by ``slots``), a FAIL_* of :mod:`._periodic_local` (nothing
    changed), ``_LOCAL_CAPACITY`` (nothing changed) or ``_LOCAL_WRITTEN_FLAT``."""
    tmark, smark, ridx, vmark, vloc, st = ws
    E = et[0]
    empty = np.empty(0, dtype=np.int64)
    st[0] += 2
    stamp = st[0]
    R, rr = PL.region(V, NB, group, rings, tmark, stamp, vmark, smark)
    if rr <= 0:
        return PL.FAIL_SIZE, free, n_free, K, empty, stamp, jt, et
    pl = PL.plan(X, box, V, O, NB, NF, E, R, tmark, stamp, ridx, vmark, stamp + 1, vloc, FLAT)
    if pl[0] != PL.OK:
        return pl[0], free, n_free, K, empty, stamp, jt, et
    m = pl[3].shape[0]
    if K + max(0, m - rr - n_free) > V.shape[0]:
        return _LOCAL_CAPACITY, free, n_free, K, empty, stamp, jt, et
    if journal:
        bo = pl[7]
        jt = _tet_room(jt, rr + bo.shape[0])
        for q in range(rr):
            _log_tet(V, O, NB, NF, E, R[q], K0, jt)
        for q in range(bo.shape[0]):
            _log_tet(V, O, NB, NF, E, bo[q], K0, jt)
        et = (et[0], et[1], et[2], et[3], _facet_room(et[4], pl[9].shape[0] + pl[11].shape[0]))
    ok, free, n_free, K, gid = _write_region(X, box, V, O, NB, NF, C, R2, dead, free, n_free, K, R, pl, et)
    if not ok:
        return _LOCAL_WRITTEN_FLAT, free, n_free, K, empty, stamp, jt, et
    return PL.OK, free, n_free, K, gid, stamp, jt, et


@njit(cache=True)
def _damaged(X, box, V, O, NB, NF, C, R2, dead, t):
    """Whether the live tetrahedron t is flat or inverted or has a face still violated."""
    if dead[t]:
        return False
    if R2[t] < 0.0:
        return True
    for k in range(4):
        if violates(X, box, V, O, NB, NF, C, R2, t, k):
            return True
    return False


@njit(cache=True)
def _local_repair(X, box, V, O, NB, NF, C, R2, dead, free, n_free, K, K0, seeds, ws, et, jt, journal):
    """Re-triangulate the damage around the tetrahedra ``seeds`` (:mod:`._periodic_local`), one
    cluster at a time (the seeds whose regions touch: the outside of a region should be intact),
    each with its face neighbours (``rings`` = 0), the stars of its vertices (1) or the stars of
    all their vertices (2); where none fits, all that is left in one region (rings 1, 2); where
    that does not fit either (a cluster along a tense interface can reach around the box), one
    seed at a time (rings 1, 2) for as long as that mends any.

    With ``journal`` every tetrahedron below K0 that a region changes is journaled first (``jt``,
    and ``et``'s facet journal), so a failure can be rolled back. ``ws`` is the workspace of
    :func:`._periodic_local.workspace`.

    Returns ``(status, free, n_free, K, new, n_regions, jt, et)``: status 0 (OK), a FAIL_* of
    :mod:`._periodic_local`, ``_LOCAL_CAPACITY`` or ``_LOCAL_WRITTEN_FLAT``; ``new`` the slots of
    the new tetrahedra. On failure the regions done so far stay done.
    """
    tmark = ws[0]
    st = ws[5]
    ns = seeds.shape[0]
    done = np.zeros(ns, dtype=np.bool_)
    cluster = np.empty(ns, dtype=np.int64)
    mended = np.empty(ns, dtype=np.bool_)
    new = np.empty(64, dtype=np.int64)
    n_new = 0
    n_regions = 0
    empty = np.empty(0, dtype=np.int64)
    for i in range(ns):
        if done[i]:
            continue
        cluster[0] = seeds[i]
        nc = 1
        done[i] = True
        while True:  # gather the seeds in or next to the cluster's region
            st[0] += 2
            stamp = st[0]
            _, rr = PL.region(V, NB, cluster[:nc], 1, tmark, stamp, ws[3], ws[1])
            if rr <= 0:
                break
            grew = False
            for j in range(ns):
                if done[j]:
                    continue
                t = seeds[j]
                near = tmark[t] == stamp
                for k in range(4):
                    near |= tmark[NB[t, k]] == stamp
                if near:
                    done[j] = True
                    cluster[nc] = t
                    nc += 1
                    grew = True
            if not grew:
                break
        status = PL.FAIL_SIZE
        n_left = nc  # cluster members not mended yet
        mended[:nc] = False
        for attempt in range(5):
            if attempt == 3:  # the damage may reach further than the cluster: all that is left
                added = 0
                for j in range(ns):
                    if not done[j]:
                        done[j] = True
                        cluster[nc] = seeds[j]
                        mended[nc] = False
                        nc += 1
                        added += 1
                if added == 0:
                    break
                n_left = nc
            rings = attempt if attempt < 3 else attempt - 2
            status, free, n_free, K, gid, stamp, jt, et = _fill(X, box, V, O, NB, NF, C, R2, dead, free, n_free,
                                                                 K, K0, cluster[:nc], rings, ws, et, jt, journal)
            if status < 0:
                return status, free, n_free, K, empty, n_regions, jt, et
            if status == PL.OK:
                n_left = 0
                break
        if status != PL.OK:
            # one seed at a time, for as long as that mends any (the regions of the seeds mended
            # so far may make those of the others fit)
            progress = True
            while progress and n_left > 0:
                progress = False
                for c in range(nc):
                    if mended[c]:
                        continue
                    if not _damaged(X, box, V, O, NB, NF, C, R2, dead, cluster[c]):
                        mended[c] = True  # mended by the region of another seed next to it
                        n_left -= 1
                        continue
                    for rings in (1, 2):
                        status, free, n_free, K, gid, stamp, jt, et = _fill(X, box, V, O, NB, NF, C, R2, dead,
                                                                             free, n_free, K, K0, cluster[c:c + 1],
                                                                             rings, ws, et, jt, journal)
                        if status < 0:
                            return status, free, n_free, K, empty, n_regions, jt, et
                        if status == PL.OK:
                            break
                    if status != PL.OK:
                        continue
                    progress = True
                    n_regions += 1
                    for qi in range(gid.shape[0]):
                        new = _room(new, n_new, 1)
                        new[n_new] = gid[qi]
                        n_new += 1
                    for c2 in range(nc):  # the members in the region are mended
                        if not mended[c2] and tmark[cluster[c2]] == stamp:
                            mended[c2] = True
                            n_left -= 1
                    for j in range(ns):
                        if not done[j] and tmark[seeds[j]] == stamp:
                            done[j] = True
            if n_left > 0:
                return (status if status != PL.OK else PL.FAIL_SIZE), free, n_free, K, empty, n_regions, jt, et
            continue
        n_regions += 1
        for qi in range(gid.shape[0]):
            new = _room(new, n_new, 1)
            new[n_new] = gid[qi]
            n_new += 1
        # the seeds in the region are mended (their slots may hold new tetrahedra now)
        for j in range(ns):
            if not done[j] and tmark[seeds[j]] == stamp:
                done[j] = True
    return PL.OK, free, n_free, K, new[:n_new].copy(), n_regions, jt, et


@njit(cache=True)
def _damage(X, box, V, O, NB, NF, C, R2, dead, K, passed):
    """What the flips left: the live tetrahedra that are flat or inverted, and both tetrahedra of
    every face still violated among the tetrahedra ``passed`` marks (those with a face the flips
    passed over, and their neighbours across it: a face no flip touched keeps its test's result,
    so only those can still be violated). Counted first, then listed (an array grown inside the
    loop would slow the whole pass); in the order of a scan of every tetrahedron."""
    ns = 0
    for t in range(K):
        if dead[t]:
            continue
        if R2[t] < 0.0:
            ns += 1
        elif passed[t]:
            for k in range(4):
                if violates(X, box, V, O, NB, NF, C, R2, t, k):
                    ns += 2
    seeds = np.empty(ns, dtype=np.int64)
    if ns == 0:
        return seeds
    ns = 0
    for t in range(K):
        if dead[t]:
            continue
        if R2[t] < 0.0:
            seeds[ns] = t
            ns += 1
        elif passed[t]:
            for k in range(4):
                if violates(X, box, V, O, NB, NF, C, R2, t, k):
                    seeds[ns] = t
                    seeds[ns + 1] = NB[t, k]
                    ns += 2
    return seeds


@njit(cache=True)
def retriangulate(X, box, V, O, NB, NF, et, K, seeds):
    """Cut out the regions around the tetrahedra ``seeds`` and fill them with the Delaunay
    tetrahedra of their vertices (:func:`_local_repair`), as :func:`repair` does with the damage
    that flips leave, here without journal or flips (arrays and ``et`` as in :func:`repair`).

    Returns ``(status, K, n_regions)``: status OK, FAIL_CAPACITY (grow the arrays) or
    FAIL_STUCK (a region did not fit; the arrays are still a triangulation).
    """
    cap = V.shape[0]
    C = np.empty((cap, 3))
    R2 = np.empty(cap)
    for t in range(K):
        sphere(X, box, V, O, C, R2, t)
    dead = np.zeros(cap, dtype=np.bool_)
    free = np.empty(64, dtype=np.int64)
    jt = (np.zeros(0, dtype=np.bool_), np.empty(0, dtype=np.int64), np.empty((0, 4), dtype=np.int64),
          np.empty((0, 4, 3), dtype=np.int8), np.empty((0, 4), dtype=np.int64), np.empty((0, 4), dtype=np.int8),
          np.empty((0, 6), dtype=np.int64), np.zeros(1, dtype=np.int64))
    jf = (np.array([False, False]), np.empty(0, dtype=np.int64), np.empty((0, 5), dtype=np.int64),
          np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), np.zeros(1, dtype=np.int64))
    E, FE, ffree, fstate = et
    status, free, n_free, K, _, nr, _, _ = _local_repair(X, box, V, O, NB, NF, C, R2, dead, free, 0, K, 0, seeds,
                                                         PL.workspace(cap, X.shape[0]), (E, FE, ffree, fstate, jf),
                                                         jt, False)
    K = compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead)
    if status == PL.OK:
        return OK, K, nr
    return (FAIL_CAPACITY if status == _LOCAL_CAPACITY else FAIL_STUCK), K, nr


@njit(cache=True)
def repair(X, box, V, O, NB, NF, et, K, max_flips, local):
    """Flip the periodic triangulation of the moved points ``X`` Delaunay again.

    Every circumsphere is recomputed. Tetrahedra the move turned inside out are first flipped
    away where one 2-3 or 3-2 flip makes everything around them positive (:func:`_unfold`). Then
    faces whose neighbour's apex lies inside the sphere are flipped away, by a 2-3 flip where the
    segment between the two apices crosses the face and a 3-2 flip where it passes beside an edge
    of degree three (the three tetrahedra around it the same translates seen from every side),
    each with the link condition of :mod:`._flips`; faces of inverted or flat tetrahedra are left
    alone, and faces that no such flip removes (a degenerate flip, an edge of degree > 3) are
    passed over. What is left — inverted or flat tetrahedra, faces still violated — is cut out
    with its surroundings and filled with the Delaunay tetrahedra of its own vertices
    (:func:`_local_repair`, :mod:`._periodic_local`), and the flips go on from the new
    tetrahedra, up to ``MAX_LOCAL_ROUNDS`` times. ``local`` False leaves out the
    re-triangulation: inverted tetrahedra left by the unfolding then fail the repair at once.

    Where the unfolding leaves a tetrahedron inverted, everything from the first flip on is
    journaled, and a failure undoes it (FAIL_INVERTED): the arrays are then the triangulation as
    it was before the call (K included), and the caller can make the move in shorter parts.
    Otherwise nothing is journaled, and a failure (FAIL_STUCK: damage left after the last round,
    a region that does not fit, or more than ``max_flips`` flips) leaves arrays that are a
    triangulation combinatorially, not a Delaunay one: the caller rebuilds. FAIL_CAPACITY asks the
    caller to grow the arrays and call again (from the state before the call where journaled).

    ``et = (E, FE, ffree, fstate)`` is the edge table of :mod:`._periodic_voronoi` (facet slot
    of every local edge, the facets' cells and shifts, the freed slots and ``fstate`` = (number
    freed, next unused)), kept up to date by every flip and region.

    Returns ``(status, K, n_flips23, n_flips32, n_regions)``, n_regions the regions
    re-triangulated.
    """
    cap = V.shape[0]
    n_pts = X.shape[0]
    C = np.empty((cap, 3))
    R2 = np.empty(cap)
    dead = np.zeros(cap, dtype=np.bool_)
    # arrays are sized before the loops that fill them: reallocating one inside a hot loop
    # makes numba's code for the whole loop several times slower
    S = 4 * K + 64
    stack = np.empty(S, dtype=np.int64)
    top = 0
    n_inv = 0  # inverted or flat tetrahedra, from the end of the stack down
    for t in range(K):
        if not sphere(X, box, V, O, C, R2, t):
            stack[S - 1 - n_inv] = t
            n_inv += 1
            continue
        if _violated_below(X, box, V, O, NB, NF, C, R2, t):
            stack[top] = t
            top += 1
    inverted = np.empty(n_inv, dtype=np.int64)
    for y in range(n_inv):
        inverted[y] = stack[S - 1 - y]
    free = np.empty(max_flips + n_inv + 8, dtype=np.int64)
    n_free = 0
    wv = np.empty(5, dtype=np.int64)
    wo = np.empty((5, 3), dtype=np.int64)
    ext = np.empty(6, dtype=np.int64)
    ext_f = np.empty(6, dtype=np.int64)
    ys = np.empty(3, dtype=np.int64)
    xs = np.empty(3, dtype=np.int64)
    we = np.empty(12, dtype=np.int64)
    # journal of the unfolding phase and its regions (see _log_tet, _log_facet)
    E, FE, ffree, fstate = et
    K0 = K
    fstate0 = fstate.copy()
    JT = min(21 * n_inv, K) + 64  # an unfolding journals at most 21 tetrahedra and 2 facets
    JF = 2 * n_inv + 64
    jt = (np.zeros(K, dtype=np.bool_), np.empty(JT, dtype=np.int64), np.empty((JT, 4), dtype=np.int64),
          np.empty((JT, 4, 3), dtype=np.int8), np.empty((JT, 4), dtype=np.int64),
          np.empty((JT, 4), dtype=np.int8), np.empty((JT, 6), dtype=np.int64), np.zeros(1, dtype=np.int64))
    jf = (np.array([n_inv > 0, False]), np.empty(JF, dtype=np.int64), np.empty((JF, 5), dtype=np.int64),
          np.empty(JF, dtype=np.int64), np.empty(JF, dtype=np.int64), np.zeros(1, dtype=np.int64))
    et = (E, FE, ffree, fstate, jf)
    ws = PL.workspace(0, 0)  # the local re-triangulation's marks, made on first use
    n23 = 0
    n32 = 0
    n_regions = 0
    # tetrahedra the move turned inside out: flipped away first where one flip makes everything
    # around them positive again
    left = False
    for y in range(n_inv):
        t = inverted[y]
        if dead[t] or R2[t] >= 0.0:
            continue  # taken by an earlier unfolding
        d6, e3 = _orient_scale(X, box, V, O, t)
        if d6 > 0.0:
            left = True  # flat, not inverted: no flip unfolds it
            continue
        if K + 1 > cap and n_free == 0:
            return _undo(V, O, NB, NF, C, R2, dead, free, n_free, K, K0, fstate0, et, jt, FAIL_CAPACITY, n23, n32)
        _log_ring(V, O, NB, NF, E, t, K0, jt)
        kind, n_free, K, ids = _unfold(X, box, V, O, NB, NF, C, R2, t, free, n_free, K, dead, wv, wo, ext, ext_f,
                                       ys, et, we)
        if kind == 0:
            left = True
            continue
        if kind == 2:
            n23 += 1
        else:
            n32 += 1
        for i in range(3):
            if ids[i] >= 0:
                stack[top] = ids[i]
                top += 1
    if not left and n_inv > 0:
        for t in range(K):  # a new tetrahedron flat in its own frame (rounding)
            if not dead[t] and R2[t] < 0.0:
                left = True
                break
    # where unfolding left damage, the flips and the local re-triangulation that follow are
    # journaled too, so that a failure still undoes everything (the caller then bisects the move);
    # otherwise nothing is journaled from here and a failure means a rebuild
    if left and not local:
        return _undo(V, O, NB, NF, C, R2, dead, free, n_free, K, K0, fstate0, et, jt, FAIL_INVERTED, n23, n32)
    if left:
        n_left = 0
        for y in range(n_inv):
            t = inverted[y]
            if not dead[t] and R2[t] < 0.0:
                n_left += 1
        if n_left > max(MIN_DAMAGE_CAP, K // DAMAGE_FRACTION):  # as below: not worth mending locally
            return _undo(V, O, NB, NF, C, R2, dead, free, n_free, K, K0, fstate0, et, jt, FAIL_INVERTED, n23, n32)
    journal = left
    et[4][0][0] = journal
    if journal:  # room for every tetrahedron once, and for a facet per flip
        jt = _tet_room(jt, K0)
        et = (E, FE, ffree, fstate, _facet_room(et[4], max_flips + 8))
    # room for the flips: each pushes at most two more tetrahedra than it pops, and frees one slot
    stack = _room(stack, top, 2 * max_flips + 64)
    free = _room(free, n_free, max_flips + 8)
    passed = np.zeros(cap, dtype=np.bool_)  # tetrahedra with a face passed over, and their neighbours
    rounds = 0
    while True:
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
                o0 = orient4(f0, f1, pa, pb)
                o1 = orient4(f1, f2, pa, pb)
                o2 = orient4(f2, f0, pa, pb)
                if o0 == 0.0 or o1 == 0.0 or o2 == 0.0:
                    _pass(passed, NB, t, k)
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
                        _pass(passed, NB, t, k)
                        continue
                    if K + 1 > cap and n_free == 0:
                        if journal:
                            return _undo(V, O, NB, NF, C, R2, dead, free, n_free, K, K0, fstate0, et, jt,
                                         FAIL_CAPACITY, n23, n32)
                        return FAIL_CAPACITY, compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead), n23, n32, \
                            n_regions
                    if journal:
                        _flip_log(V, O, NB, NF, E, t, n, -1, ext, K0, jt)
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
                    _pass(passed, NB, t, k)
                    continue
                ip0 = xs[odd]
                ip1 = xs[(odd + 1) % 3]
                ir = xs[(odd + 2) % 3]
                m = NB[t, ir]  # across (a, p0, p1)
                ln_r = local_index(V, n, V[t, ir])
                if NB[n, ln_r] != m or R2[m] < 0.0 or not _same_translate(V, O, NB, NF, t, ir, k, ln_r):
                    _pass(passed, NB, t, k)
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
                    _pass(passed, NB, t, k)
                    continue
                if journal:
                    _flip_log(V, O, NB, NF, E, t, n, m, ext, K0, jt)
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
                if journal:
                    return _undo(V, O, NB, NF, C, R2, dead, free, n_free, K, K0, fstate0, et, jt, FAIL_INVERTED,
                                 n23, n32)
                return FAIL_STUCK, compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead), n23, n32, n_regions
        seeds = _damage(X, box, V, O, NB, NF, C, R2, dead, K, passed)
        ns = seeds.shape[0]
        if ns == 0:
            break
        status = PL.OK
        if rounds == MAX_LOCAL_ROUNDS or not local or ns > max(MIN_DAMAGE_CAP, K // DAMAGE_FRACTION):
            status = PL.FAIL_SIZE  # damage this widespread costs more to mend locally than a rebuild
        else:
            rounds += 1
            if ws[0].shape[0] < cap:
                ws = PL.workspace(cap, n_pts)
            status, free, n_free, K, new, nr, jt, et = _local_repair(X, box, V, O, NB, NF, C, R2, dead, free,
                                                                     n_free, K, K0, seeds[:ns], ws, et, jt, journal)
            n_regions += nr
        if status != PL.OK:
            if journal:
                return _undo(V, O, NB, NF, C, R2, dead, free, n_free, K, K0, fstate0, et, jt,
                             FAIL_CAPACITY if status == _LOCAL_CAPACITY else FAIL_INVERTED, n23, n32)
            st = FAIL_CAPACITY if status == _LOCAL_CAPACITY else FAIL_STUCK
            return st, compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead), n23, n32, n_regions
        passed[:] = False
        stack = _room(stack, top, new.shape[0] + 2 * max_flips + 64)
        for i in range(new.shape[0]):
            stack[top] = new[i]
            top += 1
        free = _room(free, n_free, max_flips + 8)
        if journal:
            et = (E, FE, ffree, fstate, _facet_room(et[4], max_flips + 8))
    K = compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead)
    return OK, K, n23, n32, n_regions


@njit(cache=True, inline="always")
def _pass(passed, NB, t, k):
    """Mark the face k of t as passed over (both its tetrahedra)."""
    passed[t] = True
    passed[NB[t, k]] = True


@njit(cache=True, inline="always")
def _same_translate(V, O, NB, NF, t, ir, k, ln_r):
    """Whether the tetrahedron m across face ir of t, reached from n = NB[t, k] across its face
    ln_r, is the same translate both ways: d(t -> m) == d(t -> n) + d(n -> m)."""
    n = NB[t, k]
    a0, a1, a2 = translation(V, O, NB, NF, t, ir)
    b0, b1, b2 = translation(V, O, NB, NF, t, k)
    c0, c1, c2 = translation(V, O, NB, NF, n, ln_r)
    return a0 == b0 + c0 and a1 == b1 + c1 and a2 == b2 + c2


@njit(cache=True)
def _room(arr, n, need):
    """``arr``, whose first n entries are used, with room for ``need`` more (doubled when short)."""
    if n + need <= arr.shape[0]:
        return arr
    g = np.empty(max(2 * arr.shape[0], n + need), dtype=arr.dtype)
    g[:n] = arr[:n]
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
