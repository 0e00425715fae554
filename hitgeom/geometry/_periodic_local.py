"""Local re-triangulation of a damaged region of a periodic triangulation (numba kernels).

Where flips cannot mend a periodic triangulation after its points moved — a tetrahedron turned
inside out that no single flip unfolds, a face left violated that no 2-3 / 3-2 flip removes — the
region around the damage is cut out and filled again with the Delaunay tetrahedra of its own
vertices, as :mod:`._local` does for the image shell of the kinetic engine:

1. the region is, in turn, the damaged tetrahedra with their face neighbours (``rings`` = 0),
   the union of the stars of their vertices (``rings`` = 1), and the stars of all vertices of
   that union (``rings`` = 2) (:func:`region`);
2. it is brought into one frame: the tetrahedra are walked across the region's inner faces
   from the first one, each taking the lattice translation into the first one's frame
   (:func:`._periodic_build.translation`), so that every vertex becomes an image point
   ``X[v] + box * o``. The translations must agree around every inner face and each original
   may sit at one offset only; a region that reaches around the box fails (``FAIL_WRAP``);
3. the Delaunay triangulation of those points is built (Bowyer-Watson, :mod:`._bowyer_watson`);
   each boundary face of the region (a face shared with a tetrahedron outside, which is intact)
   must be one of its faces, with its inner tetrahedron on the side away from the outside
   tetrahedron's apex; a flood fill from those, never crossing a boundary face, takes the new
   tetrahedra; none may leak out of the region, be flat, or leave a vertex out.

Signed volumes add up, and the filling has the region's boundary with the same orientation, so
the triangulation stays one of the torus (covered once) while every new tetrahedron is positive.
:func:`plan` computes the filling without touching the triangulation; the caller
(:func:`._periodic_flips.repair`) writes it with canonical offsets and its edge table slots
(journaled where a failure must be undone), and flips on from the new tetrahedra (whose
boundary faces need not be Delaunay).

Arrays of the triangulation as in :mod:`._periodic_build`; ``E`` the edge table of
:mod:`._periodic_voronoi`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _bowyer_watson as BW
from ._local import face_key, local_delaunay, star_region
from ._periodic_build import translation
from ._simplex import _EDGE_A, _EDGE_B, orient4

OK = 0
FAIL_WRAP = 1  # the region reaches around the box (or is not connected through its faces)
FAIL_BUILD = 2  # the local Bowyer-Watson failed
FAIL_MATCH = 3  # a boundary face is not a face of the local triangulation (or on the wrong side)
FAIL_LEAK = 4  # the flood from the boundary left the region
FAIL_VERTEX = 5  # a vertex of the region is in no new tetrahedron
FAIL_FLAT = 6  # a new tetrahedron is flat or nearly so
FAIL_SIZE = 7  # the region is larger than ._local.MAX_REGION

#: a new tetrahedron must be this many times further from flat than the flip repair's FLAT
#: (6 V / longest edge^3 = 1e-12): it is written in its own frame, whose rounding differs
FLAT_MARGIN = 4.0


@njit(cache=True)
def workspace(cap, n_points):
    """Marks that :func:`region` and :func:`plan` reuse, so that no call costs O(all
    tetrahedra): (tetrahedron marks, star marks, region index of each slot, vertex marks, local
    number of each vertex), int64, and the last stamp used (a one-element array)."""
    return (np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64),
            np.zeros(n_points, dtype=np.int64), np.zeros(n_points, dtype=np.int64), np.zeros(1, dtype=np.int64))


@njit(cache=True)
def region(V, NB, seeds, rings, in_r, stamp, vmark, smark):
    """The tetrahedra around the ``seeds``: with their face neighbours (``rings`` = 0) or the stars
    of their vertices grown ``rings`` times (:func:`._local.star_region`; every vertex is an
    original here). Marks them ``in_r[t] = stamp``; ``vmark`` marks the vertices taken and
    ``smark`` the tetrahedra of each star as it is walked. Returns ``(R, r)``, r = -1 past
    ``._local.MAX_REGION`` tetrahedra."""
    return star_region(V, NB, seeds, rings, in_r, stamp, vmark, smark, 0)


@njit(cache=True)
def plan(X, box, V, O, NB, NF, E, R, in_r, stamp, ridx, vmark, vstamp, vloc, flat):
    """The Delaunay filling of the region ``R`` (tetrahedra marked ``in_r[t] == stamp``), without
    changing the triangulation.

    ``ridx`` (>= capacity) and ``vmark``, ``vloc`` (>= points) are scratch marks from
    :func:`workspace` (``vmark`` is stamped with ``vstamp``, which no earlier call used);
    ``flat`` is the flip repair's flatness threshold (6 V / longest edge^3).

    Returns
    -------
    status : int
        OK or why the filling does not fit (FAIL_*).
    wv : (w,) int64 ndarray
        The region's vertices (originals), local numbers ``0 .. w-1``.
    wo : (w, 3) int64 ndarray
        Their lattice offsets in the frame of ``R[0]``.
    TL : (m, 4) int64 ndarray
        The new tetrahedra, local vertex numbers, positively oriented.
    TN, TF : (m, 4) int64 ndarrays
        Across face k of new tetrahedron i: the new tetrahedron ``TN[i, k]`` and the face's index
        there ``TF[i, k]``, or, where ``TN[i, k] = -1 - b``, the boundary face b.
    TE : (m, 6) int64 ndarray
        The facet slot of each local edge (numbering of ._simplex): an old slot, or ``-1 - j``
        for the new edge j.
    bo, bj : (nb,) int64 ndarrays
        The tetrahedron outside each boundary face, and the face's index there.
    ea, eb : (ne,) int64 ndarrays
        The new edges' endpoints (local numbers).
    freed : (nf,) int64 ndarray
        The slots of the old edges that the filling no longer has.
    """
    r = R.shape[0]
    z1 = np.empty(0, dtype=np.int64)
    z2 = np.empty((0, 3), dtype=np.int64)
    z4 = np.empty((0, 4), dtype=np.int64)
    z6 = np.empty((0, 6), dtype=np.int64)
    for i in range(r):
        ridx[R[i]] = i
    # ---- one frame: the translation of every tetrahedron into R[0]'s, along inner faces
    dr = np.zeros((r, 3), dtype=np.int64)
    seen = np.zeros(r, dtype=np.bool_)
    queue = np.empty(r, dtype=np.int64)
    seen[0] = True
    queue[0] = 0
    nq = 1
    head = 0
    while head < nq:
        i = queue[head]
        head += 1
        t = R[i]
        for k in range(4):
            n = NB[t, k]
            if in_r[n] != stamp:
                continue
            j = ridx[n]
            d0, d1, d2 = translation(V, O, NB, NF, t, k)
            e0, e1, e2 = dr[i, 0] + d0, dr[i, 1] + d1, dr[i, 2] + d2
            if not seen[j]:
                seen[j] = True
                dr[j, 0], dr[j, 1], dr[j, 2] = e0, e1, e2
                queue[nq] = j
                nq += 1
            elif dr[j, 0] != e0 or dr[j, 1] != e1 or dr[j, 2] != e2:
                return FAIL_WRAP, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
    if nq < r:
        return FAIL_WRAP, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
    # ---- the region's vertices, each original at one offset
    wv = np.empty(4 * r, dtype=np.int64)
    wo = np.empty((4 * r, 3), dtype=np.int64)
    TV = np.empty((r, 4), dtype=np.int64)  # local numbers of the old tetrahedra's vertices
    w = 0
    for i in range(r):
        t = R[i]
        for x in range(4):
            v = V[t, x]
            o0 = O[t, x, 0] + dr[i, 0]
            o1 = O[t, x, 1] + dr[i, 1]
            o2 = O[t, x, 2] + dr[i, 2]
            if vmark[v] != vstamp:
                vmark[v] = vstamp
                vloc[v] = w
                wv[w] = v
                wo[w, 0], wo[w, 1], wo[w, 2] = o0, o1, o2
                w += 1
            else:
                q = vloc[v]
                if wo[q, 0] != o0 or wo[q, 1] != o1 or wo[q, 2] != o2:
                    return FAIL_WRAP, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
            TV[i, x] = vloc[v]
    P = np.empty((4 + w, 3))  # local positions; rows 0..3 the super-tetrahedron
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for q in range(w):
        v = wv[q]
        for d in range(3):
            x = X[v, d] + wo[q, d] * box[d]
            P[4 + q, d] = x
            lo[d] = min(lo[d], x)
            hi[d] = max(hi[d], x)
    # ---- boundary faces: (region tetrahedron, its face k, the outside one, the face there)
    nbmax = 4 * r
    bi = np.empty(nbmax, dtype=np.int64)
    bk = np.empty(nbmax, dtype=np.int64)
    bo = np.empty(nbmax, dtype=np.int64)
    bj = np.empty(nbmax, dtype=np.int64)
    bapex = np.empty((nbmax, 3))  # the outside apex in R[0]'s frame
    keys = np.empty(nbmax, dtype=np.int64)
    nb = 0
    for i in range(r):
        t = R[i]
        for k in range(4):
            n = NB[t, k]
            if in_r[n] == stamp:
                continue
            y = NF[t, k]
            d0, d1, d2 = translation(V, O, NB, NF, t, k)
            b = V[n, y]
            bapex[nb, 0] = X[b, 0] + (O[n, y, 0] + d0 + dr[i, 0]) * box[0]
            bapex[nb, 1] = X[b, 1] + (O[n, y, 1] + d1 + dr[i, 1]) * box[1]
            bapex[nb, 2] = X[b, 2] + (O[n, y, 2] + d2 + dr[i, 2]) * box[2]
            bi[nb] = i
            bk[nb] = k
            bo[nb] = n
            bj[nb] = y
            f0, f1, f2 = TV[i, (k + 1) & 3], TV[i, (k + 2) & 3], TV[i, (k + 3) & 3]
            keys[nb] = face_key(f0, f1, f2, w)
            nb += 1
    order = np.argsort(keys[:nb])
    skeys = keys[:nb][order]
    for i in range(nb - 1):
        if skeys[i] == skeys[i + 1]:
            return FAIL_MATCH, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1  # not a manifold region
    # ---- the local Delaunay triangulation, in a super-tetrahedron far around the points
    st, SL, NL, CL, RL, nl = local_delaunay(P, lo, hi, w)
    if st != BW.OK:
        return FAIL_BUILD, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
    # ---- match the boundary faces; the inner tetrahedron of each is on the side away from the
    # outside apex
    inner = np.full(nb, -1, dtype=np.int64)
    fmatch = np.full((nl, 4), -1, dtype=np.int64)
    for T in range(nl):
        if SL[T, 0] < 4 or SL[T, 1] < 4 or SL[T, 2] < 4 or SL[T, 3] < 4:
            continue
        for k in range(4):
            g0, g1, g2 = SL[T, (k + 1) & 3] - 4, SL[T, (k + 2) & 3] - 4, SL[T, (k + 3) & 3] - 4
            key = face_key(g0, g1, g2, w)
            pos = np.searchsorted(skeys, key)
            if pos >= nb or skeys[pos] != key:
                continue
            i = order[pos]
            pa = P[SL[T, k]]
            pb = bapex[i]
            p0, p1, p2 = P[4 + g0], P[4 + g1], P[4 + g2]
            o_in = orient4(p0, p1, p2, pa)
            o_out = orient4(p0, p1, p2, pb)
            fmatch[T, k] = i
            if (o_in > 0.0) != (o_out > 0.0) and o_in != 0.0 and o_out != 0.0:
                if inner[i] >= 0:
                    return FAIL_MATCH, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
                inner[i] = T
    for i in range(nb):
        if inner[i] < 0:
            return FAIL_MATCH, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
    # ---- flood fill from the inner tetrahedra, never across a boundary face
    qid = np.full(nl, -1, dtype=np.int64)  # number of each local tetrahedron taken
    Q = np.empty(nl, dtype=np.int64)
    m = 0
    for i in range(nb):
        T = inner[i]
        if qid[T] < 0:
            qid[T] = m
            Q[m] = T
            m += 1
    head = 0
    while head < m:
        T = Q[head]
        head += 1
        for k in range(4):
            i = fmatch[T, k]
            if i >= 0:
                if inner[i] != T:
                    return FAIL_LEAK, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
                continue
            n = NL[T, k]
            if n < 0 or SL[n, 0] < 4 or SL[n, 1] < 4 or SL[n, 2] < 4 or SL[n, 3] < 4:
                return FAIL_LEAK, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
            if qid[n] < 0:
                qid[n] = m
                Q[m] = n
                m += 1
    used = np.zeros(w, dtype=np.bool_)
    for qi in range(m):
        for x in range(4):
            used[SL[Q[qi], x] - 4] = True
    for q in range(w):
        if not used[q]:
            return FAIL_VERTEX, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
    # ---- the new tetrahedra, their adjacency, flatness
    TL = np.empty((m, 4), dtype=np.int64)
    TN = np.empty((m, 4), dtype=np.int64)
    TF = np.full((m, 4), -1, dtype=np.int64)
    for qi in range(m):
        T = Q[qi]
        for x in range(4):
            TL[qi, x] = SL[T, x] - 4
        p0, p1, p2, p3 = P[SL[T, 0]], P[SL[T, 1]], P[SL[T, 2]], P[SL[T, 3]]
        e = 0.0
        for pp in (p1, p2, p3):
            e = max(e, (pp[0] - p0[0]) ** 2 + (pp[1] - p0[1]) ** 2 + (pp[2] - p0[2]) ** 2)
        if orient4(p0, p1, p2, p3) <= FLAT_MARGIN * flat * e * np.sqrt(e):
            return FAIL_FLAT, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1
        for k in range(4):
            i = fmatch[T, k]
            if i >= 0:
                TN[qi, k] = -1 - i
                continue
            n = NL[T, k]
            TN[qi, k] = qid[n]
            for y in range(4):
                if NL[n, y] == T:
                    TF[qi, k] = y
    # ---- the edge table: old edges keep their slots, new ones get slots, lost ones are freed
    okey = np.empty(6 * r, dtype=np.int64)
    oslot = np.empty(6 * r, dtype=np.int64)
    for i in range(r):
        t = R[i]
        for e in range(6):
            a, b = TV[i, _EDGE_A[e]], TV[i, _EDGE_B[e]]
            okey[6 * i + e] = min(a, b) * w + max(a, b)
            oslot[6 * i + e] = E[t, e]
    oord = np.argsort(okey)
    sok = okey[oord]
    sos = oslot[oord]
    nu = 0  # distinct old edges, in place at the front of sok / sos
    for i in range(6 * r):
        if nu > 0 and sok[i] == sok[nu - 1]:
            if sos[i] != sos[nu - 1]:
                return FAIL_MATCH, z1, z2, z4, z4, z4, z6, z1, z1, z1, z1, z1  # one edge, two slots
            continue
        sok[nu] = sok[i]
        sos[nu] = sos[i]
        nu += 1
    ouk = sok[:nu]
    oused = np.zeros(nu, dtype=np.bool_)
    TE = np.empty((m, 6), dtype=np.int64)
    nkey = np.empty(6 * m, dtype=np.int64)
    nn = 0
    for qi in range(m):
        for e in range(6):
            a, b = TL[qi, _EDGE_A[e]], TL[qi, _EDGE_B[e]]
            key = min(a, b) * w + max(a, b)
            pos = np.searchsorted(ouk, key)
            if pos < nu and ouk[pos] == key:
                oused[pos] = True
                TE[qi, e] = sos[pos]
            else:
                TE[qi, e] = -1
                nkey[nn] = key
                nn += 1
    newk = np.unique(nkey[:nn])
    for qi in range(m):
        for e in range(6):
            if TE[qi, e] == -1:
                a, b = TL[qi, _EDGE_A[e]], TL[qi, _EDGE_B[e]]
                TE[qi, e] = -1 - np.searchsorted(newk, min(a, b) * w + max(a, b))
    ea = newk // w
    eb = newk % w
    nf = 0
    freed = np.empty(nu, dtype=np.int64)
    for i in range(nu):
        if not oused[i]:
            freed[nf] = sos[i]
            nf += 1
    return OK, wv[:w].copy(), wo[:w].copy(), TL, TN, TF, TE, bo[:nb].copy(), bj[:nb].copy(), ea, eb, freed[:nf].copy()
