"""Bowyer-Watson insertion into the periodic triangulation of the originals (numba).

The fresh build of :class:`~.periodic.PeriodicTriangulation` without an image shell: a
triangulation of a few of the points (made through the extended set) takes the others one at a
time, in Morton order. Each point is located by a visibility walk that carries the point's offset
across faces (:func:`._periodic_build.translation`); its cavity, the tetrahedra whose circumsphere
holds it, grows from there, each member at one translate (the offset the point has in that
tetrahedron's frame); the cavity's boundary faces are joined to the point, every new tetrahedron
written in the point's frame with canonical offsets and positive orientation
(:func:`._periodic_flips._write`), glued to the outside through the mirrors and to the other new
ones by the edge they share (its two vertices and their offsets relative to the point).

As in :mod:`._bowyer_watson`, a boundary face the point does not see strictly takes the
tetrahedron behind it into the cavity. What could leave an invalid triangulation (a walk that does
not end, a cavity that meets a tetrahedron at two translates or would swallow a vertex, a flat new
tetrahedron, a cavity or arrays too large) is reported; the caller then builds through the
extended set.

Arrays as in :mod:`._periodic_build`, with the circumspheres ``C``, ``R2`` of
:func:`._periodic_flips.sphere`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._bowyer_watson import pair_open_face
from ._periodic_build import _pack3, tet_positions, translation, vertex_position
from ._periodic_flips import FLAT, _write, compact, sphere
from ._simplex import local_index, off_edge_vertex, orient4

OK = 0
FAIL_WALK = 1
FAIL_STAR = 2
FAIL_CAPACITY = 3
FAIL_FLAT = 4
FAIL_TOPOLOGY = 5

#: largest cavity (tetrahedra) handled
_TMP = 4096
#: tetrahedra a cavity may take in because a boundary face was not seen strictly
_MAX_GROW = 64


@njit(cache=True, inline="always")
def _orient_replaced(P, k, q0, q1, q2):
    """Six times the signed volume of the tetrahedron P (4, 3) with vertex k moved to q, and the
    threshold under which that counts as flat (``FLAT`` times the cube of its longest edge from
    its vertex 0)."""
    a = (q0, q1, q2) if k == 0 else (P[0, 0], P[0, 1], P[0, 2])
    b = (q0, q1, q2) if k == 1 else (P[1, 0], P[1, 1], P[1, 2])
    c = (q0, q1, q2) if k == 2 else (P[2, 0], P[2, 1], P[2, 2])
    d = (q0, q1, q2) if k == 3 else (P[3, 0], P[3, 1], P[3, 2])
    e = 0.0
    for p in (b, c, d):
        e = max(e, (p[0] - a[0]) ** 2 + (p[1] - a[1]) ** 2 + (p[2] - a[2]) ** 2)
    return orient4(a, b, c, d), FLAT * e * np.sqrt(e)


@njit(cache=True)
def spheres(X, box, V, O, C, R2, K):
    """The circumspheres of tetrahedra 0 .. K-1 (:func:`._periodic_flips.sphere`); False where one
    is flat."""
    ok = True
    for t in range(K):
        ok &= sphere(X, box, V, O, C, R2, t)
    return ok


@njit(cache=True)
def insert(X, box, V, O, NB, NF, C, R2, K, order, start):
    """Insert the points ``order`` (indices of ``X``, none of them a vertex yet) one by one into
    the periodic triangulation of rows ``0 .. K-1``, starting the first walk at ``start``.

    Returns ``(status, K)``; on success rows ``0 .. K-1`` are the live tetrahedra (freed slots
    filled from the end). On a non-OK status the arrays must be discarded.
    """
    cap = V.shape[0]
    n_pts = X.shape[0]
    tmp = min(_TMP, cap)
    mark = np.zeros(cap, dtype=np.int64)  # stamp of the cavity a tetrahedron is in
    cidx = np.empty(cap, dtype=np.int64)  # its place in the cavity
    dead = np.zeros(cap, dtype=np.bool_)
    free = np.empty(cap, dtype=np.int64)
    n_free = 0
    stamp = 0
    cav = np.empty(tmp, dtype=np.int64)
    co = np.empty((tmp, 3), dtype=np.int64)  # the point's offset in each cavity member's frame
    ctr = np.empty((tmp, 4, 3), dtype=np.int64)  # the translation across each of its faces
    P = np.empty((4, 3))
    bc = np.empty(4 * tmp, dtype=np.int64)  # boundary face: its cavity member (place in cav),
    bk = np.empty(4 * tmp, dtype=np.int64)  # its local face there, the tetrahedron outside and
    bn = np.empty(4 * tmp, dtype=np.int64)  # the face's index in that one
    bj = np.empty(4 * tmp, dtype=np.int64)
    bv = np.empty((4 * tmp, 4), dtype=np.int64)  # the new tetrahedron's vertices and their
    bo = np.empty((4 * tmp, 4, 3), dtype=np.int64)  # offsets in the point's frame
    ids = np.empty(4 * tmp, dtype=np.int64)
    ekey = np.empty(12 * tmp, dtype=np.int64)
    eval_ = np.empty(12 * tmp, dtype=np.int64)
    vmark = np.zeros(n_pts, dtype=np.int64)
    o = np.empty(3, dtype=np.int64)
    t = start
    for qi in range(order.shape[0]):
        q = order[qi]
        # ---- locate: visibility walk, the point's offset o following it into every frame
        p0 = vertex_position(X, box, V, O, t, 0)
        for d in range(3):
            o[d] = int(np.round((p0[d] - X[q, d]) / box[d]))
        steps = 0
        rot = qi & 3
        while True:
            moved = False
            tet_positions(X, box, V, O, t, P)
            q0 = X[q, 0] + o[0] * box[0]
            q1 = X[q, 1] + o[1] * box[1]
            q2 = X[q, 2] + o[2] * box[2]
            for kk in range(4):
                k = (kk + rot) & 3
                d6, _ = _orient_replaced(P, k, q0, q1, q2)
                if d6 < 0.0:
                    d0, d1, d2 = translation(V, O, NB, NF, t, k)
                    o[0] -= d0
                    o[1] -= d1
                    o[2] -= d2
                    t = NB[t, k]
                    moved = True
                    break
            if not moved:
                break
            steps += 1
            rot = (rot + 1) & 3
            if steps > 4 * K + 100:
                return FAIL_WALK, K
        # ---- cavity: tetrahedra whose circumsphere holds the point, each at one translate (the
        # translation across each face of a member kept for the boundary)
        stamp += 1
        cav[0] = t
        co[0, 0], co[0, 1], co[0, 2] = o[0], o[1], o[2]
        mark[t] = stamp
        cidx[t] = 0
        m = 1
        head = 0
        n_grow = 0
        while True:
            while head < m:
                c = cav[head]
                for k in range(4):
                    n = NB[c, k]
                    d0, d1, d2 = translation(V, O, NB, NF, c, k)
                    ctr[head, k, 0], ctr[head, k, 1], ctr[head, k, 2] = d0, d1, d2
                    o0 = co[head, 0] - d0
                    o1 = co[head, 1] - d1
                    o2 = co[head, 2] - d2
                    if mark[n] == stamp:
                        j = cidx[n]
                        if co[j, 0] != o0 or co[j, 1] != o1 or co[j, 2] != o2:
                            return FAIL_STAR, K  # the cavity reaches around the box
                        continue
                    if R2[n] < 0.0:
                        continue
                    dx = X[q, 0] + o0 * box[0] - C[n, 0]
                    dy = X[q, 1] + o1 * box[1] - C[n, 1]
                    dz = X[q, 2] + o2 * box[2] - C[n, 2]
                    if dx * dx + dy * dy + dz * dz < R2[n]:
                        if m == tmp:
                            return FAIL_CAPACITY, K
                        mark[n] = stamp
                        cidx[n] = m
                        cav[m] = n
                        co[m, 0], co[m, 1], co[m, 2] = o0, o1, o2
                        m += 1
                head += 1
            # ---- boundary faces, each the base of a new tetrahedron with apex the point; a face
            # the point does not see strictly takes the tetrahedron behind it into the cavity
            b = 0
            grow = -1
            for ci in range(m):
                c = cav[ci]
                tet_positions(X, box, V, O, c, P)
                q0 = X[q, 0] + co[ci, 0] * box[0]
                q1 = X[q, 1] + co[ci, 1] * box[1]
                q2 = X[q, 2] + co[ci, 2] * box[2]
                for k in range(4):
                    n = NB[c, k]
                    if mark[n] == stamp:
                        continue
                    d6, flat = _orient_replaced(P, k, q0, q1, q2)
                    if d6 <= flat:
                        grow = n
                        for d in range(3):
                            o[d] = co[ci, d] - ctr[ci, k, d]
                        break
                    if b == 4 * tmp:
                        return FAIL_CAPACITY, K
                    bc[b] = ci
                    bk[b] = k
                    bn[b] = n
                    bj[b] = NF[c, k]
                    b += 1
                if grow >= 0:
                    break
            if grow < 0:
                break
            if m == tmp or n_grow == _MAX_GROW:
                return FAIL_STAR, K
            mark[grow] = stamp
            cidx[grow] = m
            cav[m] = grow
            co[m, 0], co[m, 1], co[m, 2] = o[0], o[1], o[2]
            m += 1
            n_grow += 1
        # the new tetrahedra in the point's frame (before any slot is overwritten); no vertex may
        # be left inside the cavity
        for j in range(b):
            ci = bc[j]
            c = cav[ci]
            k = bk[j]
            for x in range(4):
                if x == k:
                    bv[j, x] = q
                    bo[j, x, 0] = bo[j, x, 1] = bo[j, x, 2] = 0
                else:
                    bv[j, x] = V[c, x]
                    vmark[V[c, x]] = stamp
                    for d in range(3):
                        bo[j, x, d] = O[c, x, d] - co[ci, d]
        for ci in range(m):
            for x in range(4):
                if vmark[V[cav[ci], x]] != stamp:
                    return FAIL_TOPOLOGY, K
        # ---- slots: the cavity's, then freed ones, then new rows
        for j in range(b):
            if j < m:
                ids[j] = cav[j]
            elif n_free > 0:
                n_free -= 1
                ids[j] = free[n_free]
                dead[ids[j]] = False
            else:
                if K == cap:
                    return FAIL_CAPACITY, K
                ids[j] = K
                K += 1
        for ci in range(b, m):
            h = cav[ci]
            dead[h] = True
            R2[h] = -1.0
            mark[h] = 0
            free[n_free] = h
            n_free += 1
        for j in range(b):
            T = ids[j]
            _write(X, box, V, O, T, bv[j], bo[j], 0, 1, 2, 3)
            kq = local_index(V, T, q)
            for x in range(4):
                NB[T, x] = -1
            NB[T, kq] = bn[j]
            NF[T, kq] = bj[j]
            NB[bn[j], bj[j]] = T
            NF[bn[j], bj[j]] = kq
            if not sphere(X, box, V, O, C, R2, T):
                return FAIL_FLAT, K
        # ---- the new tetrahedra glued to each other across the faces that hold the point: the
        # face opposite x holds the point and an edge, keyed by its vertices and their offsets
        # relative to the point
        ne = 0
        for j in range(b):
            T = ids[j]
            kq = local_index(V, T, q)
            for x in range(4):
                if x == kq:
                    continue
                ya = off_edge_vertex(kq, x)
                yb = 6 - kq - x - ya
                if V[T, yb] < V[T, ya]:
                    ya, yb = yb, ya
                if V[T, ya] == V[T, yb]:
                    return FAIL_TOPOLOGY, K
                ra0 = O[T, ya, 0] - O[T, kq, 0]
                ra1 = O[T, ya, 1] - O[T, kq, 1]
                ra2 = O[T, ya, 2] - O[T, kq, 2]
                rb0 = O[T, yb, 0] - O[T, kq, 0]
                rb1 = O[T, yb, 1] - O[T, kq, 1]
                rb2 = O[T, yb, 2] - O[T, kq, 2]
                if max(abs(ra0), abs(ra1), abs(ra2), abs(rb0), abs(rb1), abs(rb2)) > 7:
                    return FAIL_TOPOLOGY, K
                key = ((V[T, ya] * n_pts + V[T, yb]) * 4096 + _pack3(ra0, ra1, ra2)) * 4096 + _pack3(rb0, rb1, rb2)
                other, ne = pair_open_face(ekey, eval_, ne, key, T * 4 + x)
                if other >= 0:
                    T2 = other // 4
                    x2 = other % 4
                    NB[T, x] = T2
                    NF[T, x] = x2
                    NB[T2, x2] = T
                    NF[T2, x2] = x
        if ne != 0:
            return FAIL_TOPOLOGY, K
        t = ids[0]
    E = np.empty((cap, 6), dtype=np.int64)  # compact moves edge-table rows too: none yet
    K = compact(V, O, NB, NF, E, C, R2, K, free, n_free, dead)
    return OK, K
