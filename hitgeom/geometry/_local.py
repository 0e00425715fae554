"""Local re-triangulation of a damaged region of a live triangulation (numba).

Where flips cannot repair a moved triangulation — a tetrahedron that turned inside out (a
sliver passing through flat) or a violated face that no 2-3 / 3-2 flip removes — the region
around the damage is cut out and filled again with the Delaunay tetrahedra of its own vertices:

1. the region R is, in turn, the damaged tetrahedra with their face neighbours (``rings`` = 0:
   a sliver and its four, enough for most), the union of the stars of their vertices
   (``rings`` = 1) and the stars of all vertices of that union (``rings`` = 2). Tetrahedra on
   the super-vertices belong to a region like any other, and a super-vertex is a vertex of the
   region like any other (the four are fixed points, ~20 extents away), but their stars are
   not grown (each is the whole hull). That mends the flat slivers on the hull of the image
   shell, which a registered interface's images make and which turn inside out step after
   step (N = 4096 at sigma = 1, steady state: ~170 damaged tetrahedra per step; with the
   super-vertices' tetrahedra kept out of the regions, 11 of 13 failed repairs of an
   instrumented run had a face on the hull). Damage is taken one cluster at a time (the
   damaged tetrahedra whose star regions touch), then all that is left at once;
2. the Delaunay triangulation of R's vertices is built afresh (Bowyer-Watson);
3. each boundary face of R (a face shared with a tetrahedron outside, which is intact) must be
   a face of that triangulation; its tetrahedron on the inner side (opposite the outside
   tetrahedron's apex) seeds a flood fill that never crosses a boundary face;
4. the filled tetrahedra replace R's and are linked to the outside across the boundary.

Anything that does not fit — a boundary face missing from the new triangulation, a flood that
leaks out of the region, a vertex left out, a region reaching the outer faces of the
super-tetrahedron (``FAIL_SUPER``) — reports failure before the arrays are touched, and the next
larger region is tried; past ``rings`` = 2 the caller rebuilds. The new region is Delaunay
inside; the faces on its boundary are left to the flip repair that follows.

Arrays as in :mod:`hitgeom.geometry._bowyer_watson`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _bowyer_watson as BW
from ._bowyer_watson import _circumsphere, _orient

OK = 0
FAIL_SUPER = 1  # the region reaches an outer face of the super-tetrahedron
FAIL_BUILD = 2  # the local Bowyer-Watson failed
FAIL_MATCH = 3  # a boundary face is not a face of the local triangulation (or on the wrong side)
FAIL_LEAK = 4  # the flood from the boundary left the region
FAIL_VERTEX = 5  # a vertex of the region is in no new tetrahedron
FAIL_FLAT = 6  # a new tetrahedron is flat in the global coordinates
FAIL_CAPACITY = 7

#: star tokens per stamp (more than the vertices of any region: 4 MAX_REGION)
STAR_TOKENS = 1 << 20
#: largest region (tetrahedra) handled: damage along a tense interface can be one connected
#: region of thousands of tetrahedra (N = 4096: ~3000 for 39 inverted slivers), still far
#: cheaper to fill than a full rebuild
MAX_REGION = 100000


@njit(cache=True, inline="always")
def grown(arr, n):
    """``arr`` with room for more than ``n`` entries (doubled when full)."""
    if n < arr.shape[0]:
        return arr
    out = np.empty(2 * arr.shape[0], dtype=arr.dtype)
    out[:n] = arr[:n]
    return out


@njit(cache=True, inline="always")
def _add_vertex(verts, home, nv, v, t, vmark, stamp, first):
    """Append vertex v (held by tetrahedron t) unless it is marked already (or below ``first``:
    a super-vertex, whose star is the whole hull)."""
    if vmark[v] != stamp and v >= first:
        vmark[v] = stamp
        verts = grown(verts, nv)
        home = grown(home, nv)
        verts[nv] = v
        home[nv] = t
        nv += 1
    return verts, home, nv


@njit(cache=True)
def star_region(S, NB, seeds, rings, in_r, stamp, vmark, smark, first):
    """The tetrahedra around the ``seeds``, as an array: with their face neighbours (``rings`` =
    0), or the stars of their vertices grown ``rings`` times; the stars of vertices below
    ``first`` (the super-vertices of a Bowyer-Watson triangulation: 4; 0 where there are none)
    are not grown, and hull faces (-1) are not crossed. Marks them ``in_r[t] = stamp``; ``vmark``
    marks the vertices taken and ``smark`` the tetrahedra of each star as it is walked (token
    ``stamp * STAR_TOKENS + star``). Returns ``(R, r)``, r = -1 past MAX_REGION tetrahedra.

    Used by this module's repair and by :mod:`._periodic_local`."""
    R = np.empty(256, dtype=np.int64)
    r = 0
    if rings == 0:  # the seeds and their face neighbours only (a sliver and its four)
        for s in seeds:
            for q in range(5):
                t = s if q == 4 else NB[s, q]
                if t < 0:
                    continue
                if in_r[t] != stamp:
                    in_r[t] = stamp
                    R = grown(R, r)
                    R[r] = t
                    r += 1
        return R[:r], r
    verts = np.empty(256, dtype=np.int64)
    home = np.empty(256, dtype=np.int64)  # a tetrahedron that holds the vertex
    nv = 0
    for s in seeds:
        for x in range(4):
            verts, home, nv = _add_vertex(verts, home, nv, S[s, x], s, vmark, stamp, first)
    first = 0
    queue = np.empty(256, dtype=np.int64)
    for ring in range(rings):
        stop = nv
        for vi in range(first, stop):
            v = verts[vi]
            t0 = home[vi]
            token = stamp * STAR_TOKENS + vi
            # the star of v: flood over the faces that contain v
            head = 0
            tail = 0
            smark[t0] = token
            if in_r[t0] != stamp:
                in_r[t0] = stamp
                R = grown(R, r)
                R[r] = t0
                r += 1
            queue[tail] = t0
            tail += 1
            while head < tail:
                t = queue[head]
                head += 1
                for k in range(4):
                    if S[t, k] == v:
                        continue
                    n = NB[t, k]
                    if n < 0:
                        continue
                    has_v = False
                    for y in range(4):
                        if S[n, y] == v:
                            has_v = True
                    if not has_v:
                        continue
                    if smark[n] == token:  # visited in this star
                        continue
                    smark[n] = token
                    queue = grown(queue, tail)
                    queue[tail] = n
                    tail += 1
                    if in_r[n] != stamp:
                        in_r[n] = stamp
                        R = grown(R, r)
                        R[r] = n
                        r += 1
            if r > MAX_REGION:
                return R[:0], -1
        if ring + 1 < rings:
            first = stop
            for i in range(r):
                t = R[i]
                for x in range(4):
                    verts, home, nv = _add_vertex(verts, home, nv, S[t, x], t, vmark, stamp, first)
    return R[:r], r


@njit(cache=True)
def local_delaunay(P, lo, hi, w):
    """The Delaunay triangulation of a region's ``w`` points ``P[4:4 + w]`` (within ``lo``,
    ``hi``) by Bowyer-Watson, inside a super-tetrahedron far around them whose vertices it writes
    to ``P[:4]``. Returns ``(status, S, NB, C, R2, n_tets)`` of :mod:`._bowyer_watson`.

    Room for the tetrahedra: a Delaunay triangulation of m points has at most m (m - 3) / 2 (the
    bound that matters for small regions, whose scratch arrays are most of their cost)."""
    ext = 0.0
    for d in range(3):
        ext = max(ext, hi[d] - lo[d])
    sgn = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])
    for s in range(4):
        for d in range(3):
            P[s, d] = 0.5 * (lo[d] + hi[d]) + 20.0 * ext * sgn[s, d]
    m_l = 4 + w
    lcap = min(m_l * (m_l - 3) // 2 + 16, 12 * m_l + 1024)
    SL, NL, CL, RL = BW.init(P, 0, lcap)
    span = np.empty(3)
    for d in range(3):
        span[d] = max(hi[d] - lo[d], 1e-300)
    ins = BW.morton_order(P[4:4 + w], lo, span, 10) + 4
    status, nl, _ = BW.insert(P, ins, SL, NL, CL, RL, 1, 0)
    return status, SL, NL, CL, RL, nl


@njit(cache=True)
def face_key(a, b, c, m):
    """One integer for the unordered triple (a, b, c) of vertices below m."""
    if a > b:
        a, b = b, a
    if b > c:
        b, c = c, b
    if a > b:
        a, b = b, a
    return (a * m + b) * m + c


def workspace(cap: int, n_vertices: int):
    """Marks that :func:`retriangulate` reuses across calls, so that no call costs O(all
    tetrahedra): (tetrahedron marks, vertex marks, star marks of tetrahedra), int64."""
    return np.zeros(cap, dtype=np.int64), np.zeros(n_vertices, dtype=np.int64), np.zeros(cap, dtype=np.int64)


@njit(cache=True)
def retriangulate(V, S, NB, C, R2, n_tets, seeds, tmark, vmark, smark, stamp):
    """Re-triangulate the damage around the tetrahedra ``seeds``, one cluster at a time (the
    seeds whose regions overlap), each with the stars of its vertices (``rings`` = 1) or, where
    that does not fit, of all their vertices (``rings`` = 2).

    ``tmark``, ``smark`` (>= capacity) and ``vmark`` (>= vertices) come from :func:`workspace`; ``stamp``
    exceeds every stamp used on them before.

    Returns ``(status, n_tets, new, stamp)``: ``new`` lists the slots of the new tetrahedra,
    ``stamp`` the last stamp used. On failure the clusters done so far stay done (the arrays are
    a triangulation) and the caller rebuilds.
    """
    pending = seeds.copy()
    done = np.zeros(pending.shape[0], dtype=np.bool_)
    new = np.empty(64, dtype=np.int64)
    n_new = 0
    for i in range(pending.shape[0]):
        if done[i] or pending[i] >= n_tets:
            continue
        cluster = np.empty(pending.shape[0], dtype=np.int64)
        cluster[0] = pending[i]
        nc = 1
        done[i] = True
        while True:  # gather the seeds inside the cluster's region
            stamp += 2
            _, r = star_region(S, NB, cluster[:nc], 1, tmark, stamp, vmark, smark, 4)
            if r <= 0:
                break
            grew = False
            for j in range(pending.shape[0]):
                t = pending[j]
                if done[j] or t >= n_tets:
                    continue
                # in the region or touching it: the outside of a region must be intact
                near = tmark[t] == stamp
                for k in range(4):
                    if NB[t, k] >= 0 and tmark[NB[t, k]] == stamp:
                        near = True
                if near:
                    done[j] = True
                    cluster[nc] = pending[j]
                    nc += 1
                    grew = True
            if not grew:
                break
        status = FAIL_CAPACITY
        for rings in (0, 1, 2):
            stamp += 2
            status, n_tets, made = _fill(V, S, NB, C, R2, n_tets, cluster[:nc], rings, tmark, vmark, smark, stamp,
                                         pending, new[:n_new])
            if status == OK:
                break
        if status != OK:
            # the damage may reach further than the cluster: all that is left in one region
            for j in range(pending.shape[0]):
                if not done[j] and pending[j] < n_tets:
                    done[j] = True
                    cluster[nc] = pending[j]
                    nc += 1
            for rings in (1, 2):
                stamp += 2
                status, n_tets, made = _fill(V, S, NB, C, R2, n_tets, cluster[:nc], rings, tmark, vmark, smark, stamp,
                                             pending, new[:n_new])
                if status == OK:
                    break
        if status != OK:
            return status, n_tets, new[:n_new].copy(), stamp
        for t in made:
            if n_new == new.shape[0]:
                grown = np.empty(2 * n_new, dtype=np.int64)
                grown[:n_new] = new[:n_new]
                new = grown
            new[n_new] = t
            n_new += 1
    return OK, n_tets, new[:n_new].copy(), stamp


@njit(cache=True)
def _fill(V, S, NB, C, R2, n_tets, seeds, rings, tmark, vmark, smark, stamp, pending, made):
    """One region: cut out the stars around ``seeds`` and fill them with the Delaunay
    tetrahedra of their vertices. Slots moved by the compaction are renamed in ``pending`` and
    ``made`` too. Returns ``(status, n_tets, new)``; on failure the arrays are unchanged."""
    cap = S.shape[0]
    m_v = V.shape[0]
    empty = np.empty(0, dtype=np.int64)
    in_r = tmark
    R, r = star_region(S, NB, seeds, rings, in_r, stamp, vmark, smark, 4)
    if r <= 0:
        return FAIL_CAPACITY, n_tets, empty
    # vertices of the region (global ids); local number 4 + position
    W = np.empty(4 * r, dtype=np.int64)
    w = 0
    for i in range(r):
        t = R[i]
        for x in range(4):
            v = S[t, x]
            if vmark[v] != stamp + 1:
                vmark[v] = stamp + 1
                W[w] = v
                w += 1
    # boundary faces: (tet in R, its face k, the outside tet, that face's index there)
    f = np.empty(3, dtype=np.int64)
    g = np.empty(3, dtype=np.int64)
    bt = np.empty(4 * r, dtype=np.int64)
    bk = np.empty(4 * r, dtype=np.int64)
    bo = np.empty(4 * r, dtype=np.int64)
    bj = np.empty(4 * r, dtype=np.int64)
    keys = np.empty(4 * r, dtype=np.int64)
    nb_ = 0
    for i in range(r):
        t = R[i]
        for k in range(4):
            n = NB[t, k]
            if n >= 0 and in_r[n] == stamp:
                continue
            if n < 0:
                return FAIL_SUPER, n_tets, empty
            j = -1
            for y in range(4):
                if NB[n, y] == t:
                    j = y
            if j < 0:
                return FAIL_MATCH, n_tets, empty
            bt[nb_] = t
            bk[nb_] = k
            bo[nb_] = n
            bj[nb_] = j
            q = 0
            for x in range(4):
                if x != k:
                    f[q] = S[t, x]
                    q += 1
            keys[nb_] = face_key(f[0], f[1], f[2], m_v)
            nb_ += 1
    order = np.argsort(keys[:nb_])
    skeys = keys[:nb_][order]
    for i in range(nb_ - 1):
        if skeys[i] == skeys[i + 1]:
            return FAIL_MATCH, n_tets, empty  # a face on the boundary twice: not a manifold region
    # local Delaunay triangulation of the region's vertices
    VL = np.empty((4 + w, 3))
    lo = np.empty(3)
    hi = np.empty(3)
    for d in range(3):
        lo[d] = np.inf
        hi[d] = -np.inf
    for i in range(w):
        for d in range(3):
            x = V[W[i], d]
            VL[4 + i, d] = x
            lo[d] = min(lo[d], x)
            hi[d] = max(hi[d], x)
    status, SL, NL, CL, RL, nl = local_delaunay(VL, lo, hi, w)
    if status != BW.OK:
        return FAIL_BUILD, n_tets, empty
    # match the boundary faces; the inner tet of each is on the side away from the outside apex
    inner = np.full(nb_, -1, dtype=np.int64)
    fmatch = np.full((nl, 4), -1, dtype=np.int64)  # boundary face index of each local face
    for T in range(nl):
        if SL[T, 0] < 4 or SL[T, 1] < 4 or SL[T, 2] < 4 or SL[T, 3] < 4:
            continue
        for k in range(4):
            q = 0
            for x in range(4):
                if x != k:
                    g[q] = W[SL[T, x] - 4]
                    q += 1
            key = face_key(g[0], g[1], g[2], m_v)
            pos = np.searchsorted(skeys, key)
            if pos >= nb_ or skeys[pos] != key:
                continue
            i = order[pos]
            apex_in = W[SL[T, k] - 4]
            apex_out = S[bo[i], bj[i]]
            o_in = _orient(V, g[0], g[1], g[2], apex_in)
            o_out = _orient(V, g[0], g[1], g[2], apex_out)
            fmatch[T, k] = i
            if (o_in > 0.0) != (o_out > 0.0) and o_in != 0.0 and o_out != 0.0:
                if inner[i] >= 0:
                    return FAIL_MATCH, n_tets, empty
                inner[i] = T
    for i in range(nb_):
        if inner[i] < 0:
            return FAIL_MATCH, n_tets, empty
    # flood fill from the inner tets, never across a boundary face
    sel = np.zeros(nl, dtype=np.bool_)
    Q = np.empty(nl, dtype=np.int64)
    nq = 0
    for i in range(nb_):
        T = inner[i]
        if not sel[T]:
            sel[T] = True
            Q[nq] = T
            nq += 1
    head = 0
    while head < nq:
        T = Q[head]
        head += 1
        for k in range(4):
            i = fmatch[T, k]
            if i >= 0:
                if inner[i] != T:
                    return FAIL_LEAK, n_tets, empty
                continue
            n = NL[T, k]
            if n < 0 or SL[n, 0] < 4 or SL[n, 1] < 4 or SL[n, 2] < 4 or SL[n, 3] < 4:
                return FAIL_LEAK, n_tets, empty
            if not sel[n]:
                sel[n] = True
                Q[nq] = n
                nq += 1
    # every vertex of the region must survive
    used = np.zeros(w, dtype=np.bool_)
    for qi in range(nq):
        for x in range(4):
            used[SL[Q[qi], x] - 4] = True
    for i in range(w):
        if not used[i]:
            return FAIL_VERTEX, n_tets, empty
    if n_tets + max(0, nq - r) > cap:
        return FAIL_CAPACITY, n_tets, empty
    # flatness in global coordinates (the same coordinates, so this only guards the threshold)
    for qi in range(nq):
        T = Q[qi]
        a, b, c, d = W[SL[T, 0] - 4], W[SL[T, 1] - 4], W[SL[T, 2] - 4], W[SL[T, 3] - 4]
        if _orient(V, a, b, c, d) <= BW._flat_scale(V, a, b, c, d):
            return FAIL_FLAT, n_tets, empty
    # ---- write: the new tets take R's slots, then append
    gid = np.full(nl, -1, dtype=np.int64)
    new = np.empty(nq, dtype=np.int64)
    for qi in range(nq):
        if qi < r:
            gid[Q[qi]] = R[qi]
        else:
            gid[Q[qi]] = n_tets
            n_tets += 1
        new[qi] = gid[Q[qi]]
    for qi in range(nq):
        T = Q[qi]
        G = gid[T]
        for x in range(4):
            S[G, x] = W[SL[T, x] - 4]
        for k in range(4):
            i = fmatch[T, k]
            if i >= 0:
                NB[G, k] = bo[i]
                NB[bo[i], bj[i]] = G
            else:
                NB[G, k] = gid[NL[T, k]]
        _circumsphere(V, S, C, R2, G)
    # leftover slots (the region had more tets than the new filling): move the last tets in
    if nq < r:
        n_tets, src, dst = BW.fill_holes(S, NB, C, R2, n_tets, R[nq:r])
        for i in range(src.shape[0]):
            for lst in (new, pending, made):
                for qi in range(lst.shape[0]):
                    if lst[qi] == src[i]:
                        lst[qi] = dst[i]
    return OK, n_tets, new
