"""Incremental 3D Delaunay triangulation (Bowyer-Watson) in numba.

The fast path of :func:`hitgeom.geometry._triangulate.triangulate`: points are inserted in a
spatial (Morton) order into a triangulation that starts as one huge tetrahedron, so no hull
handling is needed and later points (missing periodic images) can be added at any time. Its
floating-point predicates are not exact; every failure that could leave an invalid
triangulation (a cavity that is not star-shaped, a walk that does not end, a flat new
tetrahedron) is detected and reported, and the caller then falls back to Qhull. Degenerate
lattices usually take that fallback.

State arrays (capacity ``cap`` tetrahedra): ``S`` (cap, 4) vertices, ``NB`` (cap, 4) neighbours
(``NB[t, k]`` opposite vertex k, -1 outside the super-tetrahedron), ``C`` (cap, 3) circumcentres,
``R2`` (cap,) squared circumradii (-1 for flat tetrahedra: never in a cavity).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._simplex import sub, tet_terms

OK = 0
FAIL_WALK = 1
FAIL_STAR = 2
FAIL_CAPACITY = 3
FAIL_FLAT = 4
FAIL_TOPOLOGY = 5

#: relative orientation threshold (6 V / longest edge^3) under which a new tetrahedron is flat
_FLAT = 1e-12
#: largest cavity (tetrahedra) handled; larger ones report FAIL_CAPACITY
_TMP = 4096


@njit(cache=True, inline="always")
def _orient(V, a, b, c, d):
    ax, ay, az = sub(V, b, a)
    bx, by, bz = sub(V, c, a)
    cx, cy, cz = sub(V, d, a)
    return ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)


@njit(cache=True, inline="always")
def _flat_scale(V, a, b, c, d):
    """Orientation below which the tetrahedron (a, b, c, d) counts as flat: _FLAT times the
    cube of its longest edge from ``a`` (the criterion of :func:`_circumsphere`)."""
    e = 0.0
    for w in (b, c, d):
        x0, x1, x2 = sub(V, w, a)
        e = max(e, x0 * x0 + x1 * x1 + x2 * x2)
    return _FLAT * e * np.sqrt(e)


@njit(cache=True, inline="always")
def _circumsphere(V, S, C, R2, t):
    """Store the circumsphere of tetrahedron ``t``; False (and R2 = -1) if it is flat."""
    p0 = S[t, 0]
    d, na, nb, nc, bc, ca, ab = tet_terms(V, p0, S[t, 1], S[t, 2], S[t, 3])
    e = max(na, nb, nc)
    if d <= _FLAT * e * np.sqrt(e):
        R2[t] = -1.0
        C[t, :] = np.nan
        return False
    r2 = 0.0
    for x in range(3):
        h = 0.5 * (na * bc[x] + nb * ca[x] + nc * ab[x]) / d
        C[t, x] = V[p0, x] + h
        r2 += h * h
    R2[t] = r2
    return True


@njit(cache=True, inline="always")
def relink(NB, x, old, new):
    """Make tetrahedron x (if any) point to ``new`` where it pointed to ``old``."""
    if x >= 0:
        for y in range(4):
            if NB[x, y] == old:
                NB[x, y] = new
                return


@njit(cache=True)
def move_tet(S, NB, C, R2, src, dst):
    """Move tetrahedron src into slot dst, relinking its neighbours."""
    for x in range(4):
        S[dst, x] = S[src, x]
        NB[dst, x] = NB[src, x]
        relink(NB, NB[src, x], src, dst)
    C[dst, 0], C[dst, 1], C[dst, 2] = C[src, 0], C[src, 1], C[src, 2]
    R2[dst] = R2[src]


@njit(cache=True, inline="always")
def pair_open_face(ekey, eval_, ne, key, value):
    """Pair a new tetrahedron's face with the open face of the same ``key`` among the ``ne``
    waiting in ``ekey`` / ``eval_`` (removing it), or make it wait. Returns ``(value of the
    partner or -1, ne)``."""
    for e in range(ne):
        if ekey[e] == key:
            found = eval_[e]
            ekey[e] = ekey[ne - 1]
            eval_[e] = eval_[ne - 1]
            return found, ne - 1
    ekey[ne] = key
    eval_[ne] = value
    return -1, ne + 1


@njit(cache=True)
def fill_holes(S, NB, C, R2, n_tets, holes):
    """Free the slots ``holes`` and move the last live tetrahedra into those below the new end,
    so that 0 .. n_tets-1 stay alive. Returns ``(n_tets, src, dst)``: tetrahedron ``src[i]``
    now lives in slot ``dst[i]`` (callers rename what they hold)."""
    for h in holes:
        S[h, 0] = -1
    src = np.empty(holes.shape[0], dtype=np.int64)
    dst = np.empty(holes.shape[0], dtype=np.int64)
    n_moved = 0
    for d in holes:
        while n_tets > 0 and S[n_tets - 1, 0] == -1:
            n_tets -= 1
        if d >= n_tets:
            continue
        L = n_tets - 1
        move_tet(S, NB, C, R2, L, d)
        S[L, 0] = -1
        n_tets -= 1
        src[n_moved] = L
        dst[n_moved] = d
        n_moved += 1
    while n_tets > 0 and S[n_tets - 1, 0] == -1:
        n_tets -= 1
    return n_tets, src[:n_moved], dst[:n_moved]


@njit(cache=True)
def init(V, first, cap):
    """Start a triangulation: the super-tetrahedron on vertices ``first .. first + 3`` of ``V``
    (which the caller has placed far outside the points)."""
    S = np.full((cap, 4), -1, dtype=np.int64)
    NB = np.full((cap, 4), -1, dtype=np.int64)
    C = np.zeros((cap, 3))
    R2 = np.zeros(cap)
    S[0, 0] = first
    S[0, 1] = first + 1
    S[0, 2] = first + 2
    S[0, 3] = first + 3
    if _orient(V, S[0, 0], S[0, 1], S[0, 2], S[0, 3]) < 0:
        S[0, 0] = first + 1
        S[0, 1] = first
    _circumsphere(V, S, C, R2, 0)
    return S, NB, C, R2


@njit(cache=True)
def insert(V, order, S, NB, C, R2, n_tets, start):
    """Insert the points ``order`` (indices into ``V``) one by one.

    Returns ``(status, n_tets, last)``; on a non-OK status the arrays are no longer a valid
    triangulation and must be discarded.
    """
    cap = S.shape[0]
    # a cavity holds at most every tetrahedron: small triangulations (local re-triangulations)
    # get small scratch arrays, which is most of their cost otherwise
    tmp = min(_TMP, cap)
    mark = np.zeros(cap, dtype=np.int64)
    stamp = 0
    cav = np.empty(tmp, dtype=np.int64)
    bk = np.empty(4 * tmp, dtype=np.int64)  # boundary face: local face in its cavity tet,
    bn = np.empty(4 * tmp, dtype=np.int64)  # the tet outside it, and the face's index there
    bj = np.empty(4 * tmp, dtype=np.int64)
    bv = np.empty((4 * tmp, 4), dtype=np.int64)
    ids = np.empty(4 * tmp, dtype=np.int64)
    ekey = np.empty(12 * tmp, dtype=np.int64)
    eval_ = np.empty(12 * tmp, dtype=np.int64)
    vmark = np.zeros(V.shape[0], dtype=np.int64)
    vstamp = 0
    last = start
    for qi in range(order.shape[0]):
        q = order[qi]
        # ---- locate: visibility walk to a tetrahedron containing q
        t = last
        steps = 0
        rot = qi & 3
        while True:
            moved = False
            for kk in range(4):
                k = (kk + rot) & 3
                a0 = S[t, 0] if k != 0 else q
                a1 = S[t, 1] if k != 1 else q
                a2 = S[t, 2] if k != 2 else q
                a3 = S[t, 3] if k != 3 else q
                if _orient(V, a0, a1, a2, a3) < 0.0:
                    n = NB[t, k]
                    if n < 0:
                        return FAIL_WALK, n_tets, last
                    t = n
                    moved = True
                    break
            if not moved:
                break
            steps += 1
            rot = (rot + 1) & 3
            if steps > 4 * n_tets + 100:
                return FAIL_WALK, n_tets, last
        # ---- cavity: tetrahedra whose circumsphere holds q, grown from t
        stamp += 1
        m = 0
        cav[m] = t
        m += 1
        mark[t] = stamp
        head = 0
        while head < m:
            c = cav[head]
            head += 1
            for k in range(4):
                n = NB[c, k]
                if n < 0 or mark[n] == stamp:
                    continue
                if R2[n] < 0.0:
                    continue
                dx = V[q, 0] - C[n, 0]
                dy = V[q, 1] - C[n, 1]
                dz = V[q, 2] - C[n, 2]
                if dx * dx + dy * dy + dz * dz < R2[n]:
                    if m == tmp:
                        return FAIL_CAPACITY, n_tets, last
                    mark[n] = stamp
                    cav[m] = n
                    m += 1
        # ---- boundary faces, each the base of a new tetrahedron with apex q. A face that q
        # does not see strictly (q on its plane, as the exact coplanarities of periodic images
        # make common) would give a flat tetrahedron: the tetrahedron behind it joins the cavity.
        n_grow = 0
        while True:
            b = 0
            bad = False
            grow = -1
            for ci in range(m):
                c = cav[ci]
                for k in range(4):
                    n = NB[c, k]
                    if n >= 0 and mark[n] == stamp:
                        continue
                    if b == 4 * tmp:
                        return FAIL_CAPACITY, n_tets, last
                    for x in range(4):
                        bv[b, x] = S[c, x]
                    bv[b, k] = q
                    o = _orient(V, bv[b, 0], bv[b, 1], bv[b, 2], bv[b, 3])
                    if o <= _flat_scale(V, bv[b, 0], bv[b, 1], bv[b, 2], bv[b, 3]):
                        bad = True
                        grow = n
                        break
                    bk[b] = k
                    bn[b] = n
                    j = -1
                    if n >= 0:
                        for y in range(4):
                            if NB[n, y] == c:
                                j = y
                    bj[b] = j
                    b += 1
                if bad:
                    break
            if not bad:
                break
            if grow < 0 or m == tmp or n_grow == 64:
                return FAIL_STAR, n_tets, last
            mark[grow] = stamp
            cav[m] = grow
            m += 1
            n_grow += 1
        # no vertex may end up inside the cavity (it would vanish from the triangulation)
        vstamp += 1
        for i in range(b):
            for x in range(4):
                vmark[bv[i, x]] = vstamp
        for ci in range(m):
            for x in range(4):
                if vmark[S[cav[ci], x]] != vstamp:
                    return FAIL_TOPOLOGY, n_tets, last
        if n_tets + b - m > cap:
            return FAIL_CAPACITY, n_tets, last
        # ---- new tetrahedra reuse the cavity's slots, then append
        for i in range(b):
            if i < m:
                ids[i] = cav[i]
            else:
                ids[i] = n_tets
                n_tets += 1
        for i in range(b):
            T = ids[i]
            for x in range(4):
                S[T, x] = bv[i, x]
                NB[T, x] = -1
            k = bk[i]
            NB[T, k] = bn[i]
            if bn[i] >= 0:
                NB[bn[i], bj[i]] = T
            if not _circumsphere(V, S, C, R2, T):
                return FAIL_FLAT, n_tets, last
        # ---- adjacency between new tetrahedra: across the faces that contain q. The face of
        # T opposite its vertex x (x != q) holds q and the edge of the other two base vertices.
        ne = 0
        for i in range(b):
            k = bk[i]
            for x in range(4):
                if x == k:
                    continue
                u = -1
                w = -1
                for y in range(4):
                    if y != k and y != x:
                        if u < 0:
                            u = bv[i, y]
                        else:
                            w = bv[i, y]
                lo_ = min(u, w)
                hi_ = max(u, w)
                key = lo_ * (V.shape[0] + 1) + hi_
                # the open face waiting for this edge: (tet slot * 4 + local face)
                other, ne = pair_open_face(ekey, eval_, ne, key, ids[i] * 4 + x)
                if other >= 0:
                    T2 = other // 4
                    x2 = other % 4
                    NB[ids[i], x] = T2
                    NB[T2, x2] = ids[i]
        if ne != 0:
            return FAIL_TOPOLOGY, n_tets, last
        last = ids[0]
        # a cavity with interior edges has more tetrahedra than boundary faces: fill the
        # leftover slots with the last tetrahedra so that 0 .. n_tets-1 stay alive
        n_tets, src, dst = fill_holes(S, NB, C, R2, n_tets, cav[b:m])
        for i in range(src.shape[0]):
            mark[dst[i]] = mark[src[i]]
            if last == src[i]:
                last = dst[i]
    return OK, n_tets, last


@njit(cache=True)
def morton_order(X, lo, span, bits):
    """Indices of the rows of ``X`` sorted along a Morton (Z-order) curve on a 2^bits grid."""
    n = X.shape[0]
    keys = np.empty(n, dtype=np.int64)
    scale = (1 << bits) - 1
    for i in range(n):
        key = 0
        g0 = int(min(max((X[i, 0] - lo[0]) / span[0], 0.0), 1.0) * scale)
        g1 = int(min(max((X[i, 1] - lo[1]) / span[1], 0.0), 1.0) * scale)
        g2 = int(min(max((X[i, 2] - lo[2]) / span[2], 0.0), 1.0) * scale)
        for bit in range(bits):
            key |= ((g0 >> bit) & 1) << (3 * bit + 2)
            key |= ((g1 >> bit) & 1) << (3 * bit + 1)
            key |= ((g2 >> bit) & 1) << (3 * bit)
        keys[i] = key
    return np.argsort(keys)


@njit(cache=True)
def reorder(V, S, NB, C, R2, n_tets, lo, span):
    """Renumber the live tetrahedra along a Morton curve of their centroids (clamped to the box
    ``lo`` + ``span``), so that neighbours sit close in memory: the passes that walk rings and
    faces then hit the cache (facet rings of N = 4096 points: 3.9 ms in this order, 6.9 ms
    without it). Returns the new number of every old tetrahedron."""
    cen = np.empty((n_tets, 3))
    for t in range(n_tets):
        for x in range(3):
            cen[t, x] = 0.25 * (V[S[t, 0], x] + V[S[t, 1], x] + V[S[t, 2], x] + V[S[t, 3], x])
    order = morton_order(cen, lo, span, 10)
    new = np.empty(n_tets, dtype=np.int64)
    for i in range(n_tets):
        new[order[i]] = i
    S0 = S[:n_tets].copy()
    NB0 = NB[:n_tets].copy()
    C0 = C[:n_tets].copy()
    R0 = R2[:n_tets].copy()
    for i in range(n_tets):
        t = order[i]
        for k in range(4):
            S[i, k] = S0[t, k]
            n = NB0[t, k]
            NB[i, k] = new[n] if n >= 0 else -1
        C[i, 0], C[i, 1], C[i, 2] = C0[t, 0], C0[t, 1], C0[t, 2]
        R2[i] = R0[t]
    return new
