"""Repair of a Delaunay triangulation whose points have moved, by bistellar flips (numba).

The faces that violate the empty-circumsphere condition are flipped away: 2-3 where the
segment between the two apices crosses the shared face, 3-2 where it passes beside an edge of
degree three. Faces on the super-vertices (indices < 4) are flipped like the rest. Where that
cannot work — a tetrahedron turned inside out or flat by the move, a degenerate flip, faces left
violated that no 2-3 / 3-2 flip removes (a 4-4 configuration, an edge of degree > 3) — the
repair leaves the place alone, flips everything else Delaunay and then names the damaged
tetrahedra, which the caller re-triangulates locally (:mod:`._local`) before flipping on from
there.

Arrays as in :mod:`hitgeom.geometry._bowyer_watson`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._bowyer_watson import _circumsphere, _flat_scale, _orient
from ._bowyer_watson import fill_holes as _fill_holes
from ._bowyer_watson import relink as _relink
from ._simplex import _EDGE_A, _EDGE_B

OK = 0
FAIL_STUCK = 3
FAIL_CAPACITY = 4

#: relative margin of the in-sphere test (a point closer to the sphere counts as on it)
_INSPHERE_RTOL = 1e-12


@njit(cache=True, inline="always")
def _apex(S, n, t, k):
    """The vertex of neighbour ``n`` opposite the face it shares with ``t`` (face k of t): the
    one vertex not on the face, found without a search (the vertex sums differ by it)."""
    return S[n, 0] + S[n, 1] + S[n, 2] + S[n, 3] - (S[t, 0] + S[t, 1] + S[t, 2] + S[t, 3] - S[t, k])


@njit(cache=True, inline="always")
def _violates(V, S, NB, C, R2, t, k):
    n = NB[t, k]
    if n < 0 or R2[t] < 0.0 or R2[n] < 0.0:
        return False
    b = _apex(S, n, t, k)
    d = (V[b, 0] - C[t, 0]) ** 2 + (V[b, 1] - C[t, 1]) ** 2 + (V[b, 2] - C[t, 2]) ** 2
    return d < R2[t] * (1.0 - _INSPHERE_RTOL)


@njit(cache=True, inline="always")
def _face_nb(S, NB, t, v):
    """Neighbour of t across the face opposite its vertex v (which t has), without branches."""
    return NB[t, (S[t, 1] == v) * 1 + (S[t, 2] == v) * 2 + (S[t, 3] == v) * 3]


@njit(cache=True)
def _set_tet(V, S, NB, T, v0, v1, v2, v3, n0, n1, n2, n3):
    """Write tetrahedron T with vertices v and neighbours n (n_i opposite v_i), positively."""
    if _orient(V, v0, v1, v2, v3) < 0:
        v0, v1 = v1, v0
        n0, n1 = n1, n0
    S[T, 0], S[T, 1], S[T, 2], S[T, 3] = v0, v1, v2, v3
    NB[T, 0], NB[T, 1], NB[T, 2], NB[T, 3] = n0, n1, n2, n3


@njit(cache=True, inline="always")
def _push(arr, n, v):
    """Append v to the growable list (arr, n)."""
    if n == arr.shape[0]:
        grown = np.empty(2 * n + 8, dtype=np.int64)
        grown[:n] = arr[:n]
        arr = grown
    arr[n] = v
    return arr, n + 1


@njit(cache=True, inline="always")
def _distinct(x0, x1, x2, x3, x4, x5, y0, y1, y2):
    """Whether the outer neighbours x0..x5 of a flip (-1 on the hull) are pairwise distinct and
    none of the flipped tetrahedra y0..y2 (y2 = -1 for a 2-3 flip). A tetrahedron twice among them
    would already have a new tetrahedron's four vertices, or be glued to a flipped one along two
    faces (a twin folded onto an inverted sliver): the flip would then tie the adjacency in a
    knot, so it is not made."""
    xs = (x0, x1, x2, x3, x4, x5)
    for i in range(6):
        u = xs[i]
        if u < 0:
            continue
        if u == y0 or u == y1 or u == y2:
            return False
        for j in range(i + 1, 6):
            if xs[j] == u:
                return False
    return True


@njit(cache=True, inline="always")
def _link23(S, NB, t, k):
    """Whether the 2-3 flip of face k of t keeps the triangulation a simplicial complex."""
    n = NB[t, k]
    x = np.empty(6, dtype=np.int64)
    q = 0
    for y in range(4):
        if y != k:
            v = S[t, y]
            x[q] = NB[t, y]
            x[q + 3] = _face_nb(S, NB, n, v)
            q += 1
    return _distinct(x[0], x[1], x[2], x[3], x[4], x[5], t, n, -1)


@njit(cache=True, inline="always")
def _link32(S, NB, t, n, m, p0, p1):
    """Whether the 3-2 flip of the edge p0-p1 around t, n, m keeps the triangulation a
    simplicial complex."""
    return _distinct(_face_nb(S, NB, t, p1), _face_nb(S, NB, t, p0), _face_nb(S, NB, n, p1),
                     _face_nb(S, NB, n, p0), _face_nb(S, NB, m, p1), _face_nb(S, NB, m, p0), t, n, m)


@njit(cache=True)
def _flip23(V, S, NB, C, R2, n_tets, free, n_free, t, k, stack, top, rec, n_rec):
    """2-3 flip of face k of t: t and its neighbour n become three tetrahedra around the edge
    between their apices (slots t, n and a free one, else a new one; pushed on the stack, flat
    ones recorded). Returns ``(n_tets, n_free, top, rec, n_rec)``; the caller has checked room
    for one tetrahedron and three stack entries."""
    n = NB[t, k]
    a = S[t, k]
    b = _apex(S, n, t, k)
    f = np.empty(3, dtype=np.int64)
    q = 0
    for x in range(4):
        if x != k:
            f[q] = S[t, x]
            q += 1
    ext_a = np.empty(3, dtype=np.int64)  # neighbours of n opposite f[i] (faces with b)
    ext_b = np.empty(3, dtype=np.int64)  # neighbours of t opposite f[i] (faces with a)
    for i in range(3):
        ext_b[i] = _face_nb(S, NB, t, f[i])
        ext_a[i] = _face_nb(S, NB, n, f[i])
    if n_free > 0:
        n_free -= 1
        T2 = free[n_free]
    else:
        T2 = n_tets
        n_tets += 1
    ids = (t, n, T2)
    for i in range(3):
        fi, fj = f[i], f[(i + 1) % 3]
        # tetra (a, b, fi, fj), fk = f[i + 2]: opposite a -> n's face opposite fk;
        # opposite b -> t's face opposite fk; opposite fi -> the new tet with
        # (a, b, fj, fk); opposite fj -> the new tet with (a, b, fk, fi)
        _set_tet(V, S, NB, ids[i], a, b, fi, fj, ext_a[(i + 2) % 3], ext_b[(i + 2) % 3],
                 ids[(i + 1) % 3], ids[(i + 2) % 3])
    for i in range(3):
        _relink(NB, ext_b[(i + 2) % 3], t, ids[i])
        _relink(NB, ext_a[(i + 2) % 3], n, ids[i])
    for i in range(3):
        if not _circumsphere(V, S, C, R2, ids[i]):
            rec, n_rec = _push(rec, n_rec, ids[i])  # flat: left alone, reported
        stack[top] = ids[i]
        top += 1
    return n_tets, n_free, top, rec, n_rec


@njit(cache=True)
def _flip32(V, S, NB, C, R2, free, n_free, t, n, m, a, b, p0, p1, r, stack, top, rec, n_rec):
    """3-2 flip of the edge p0-p1 of degree three: t = (a, p0, p1, r), n = (b, p0, p1, r) and
    m = (a, b, p0, p1) become (a, b, r, p0) and (a, b, r, p1) in the slots of t and n; m's
    slot is marked dead (``S[m, 0] = -1``) and joins the free slots, which the next 2-3 flips
    take and :func:`_compact` fills at the end (moving the last tetrahedron in at once would
    mean renaming it on the whole stack). Returns ``(n_free, top, rec, n_rec)``; the caller
    has checked room for two stack entries."""
    t_p0 = _face_nb(S, NB, t, p1)  # t's face (a, p0, r)
    t_p1 = _face_nb(S, NB, t, p0)  # t's face (a, p1, r)
    n_p0 = _face_nb(S, NB, n, p1)
    n_p1 = _face_nb(S, NB, n, p0)
    m_p0 = _face_nb(S, NB, m, p1)  # m's face (a, b, p0)
    m_p1 = _face_nb(S, NB, m, p0)
    A, B = t, n
    # A = (a, b, r, p0): opposite a -> n_p0, opposite b -> t_p0, opposite r -> m_p0, opposite p0 -> B
    _set_tet(V, S, NB, A, a, b, r, p0, n_p0, t_p0, m_p0, B)
    _set_tet(V, S, NB, B, a, b, r, p1, n_p1, t_p1, m_p1, A)
    _relink(NB, t_p0, t, A)
    _relink(NB, n_p0, n, A)
    _relink(NB, m_p0, m, A)
    _relink(NB, t_p1, t, B)
    _relink(NB, n_p1, n, B)
    _relink(NB, m_p1, m, B)
    okA = _circumsphere(V, S, C, R2, A)
    okB = _circumsphere(V, S, C, R2, B)
    S[m, 0] = -1
    R2[m] = -1.0
    free[n_free] = m
    n_free += 1
    if not okA:
        rec, n_rec = _push(rec, n_rec, A)  # flat: left alone, reported
    if not okB:
        rec, n_rec = _push(rec, n_rec, B)
    stack[top] = A
    stack[top + 1] = B
    top += 2
    return n_free, top, rec, n_rec


@njit(cache=True)
def _compact(S, NB, C, R2, n_tets, free, n_free, rec, n_rec):
    """Fill the dead slots ``free[:n_free]`` with the last live tetrahedra (renamed in
    ``rec``), so that slots 0 .. n_tets-1 are alive again. Returns the new ``n_tets``."""
    if n_free == 0:
        return n_tets
    n_tets, src, dst = _fill_holes(S, NB, C, R2, n_tets, free[:n_free])
    for i in range(src.shape[0]):
        for y in range(n_rec):
            if rec[y] == src[i]:
                rec[y] = dst[i]
    return n_tets


@njit(cache=True, inline="always")
def _positive_with(V, S, t, x, w):
    """Whether t with its vertex at position x replaced by w is a positive, non-flat
    tetrahedron (in t's vertex order, which the triangulation's orientation fixes)."""
    v0 = w if x == 0 else S[t, 0]
    v1 = w if x == 1 else S[t, 1]
    v2 = w if x == 2 else S[t, 2]
    v3 = w if x == 3 else S[t, 3]
    return _orient(V, v0, v1, v2, v3) > _flat_scale(V, v0, v1, v2, v3)


@njit(cache=True)
def _unfold(V, S, NB, C, R2, n_tets, free, n_free, t, stack, top, rec, n_rec):
    """Flip away the inverted tetrahedron t (a sliver the move turned inside out) by the
    first 2-3 flip of one of its faces, or 3-2 flip of one of its edges of degree three,
    whose new tetrahedra are all positive in the orientation the triangulation gives them (t's
    vertex order, with the vertex that leaves replaced by the one that comes). Their union is
    that of the old ones (signed volumes add up, t's negative), so the result is a valid
    triangulation there, which the flip repair then makes Delaunay. Returns
    ``(done, n_tets, n_free, top, rec, n_rec)``; the caller has checked room for one tetrahedron and
    three stack entries."""
    for k in range(4):
        n = NB[t, k]
        if n < 0:
            continue
        b = _apex(S, n, t, k)
        ok = _link23(S, NB, t, k)
        for x in range(4):
            if x != k and not _positive_with(V, S, t, x, b):
                ok = False
                break
        if ok:
            n_tets, n_free, top, rec, n_rec = _flip23(V, S, NB, C, R2, n_tets, free, n_free, t, k, stack, top,
                                                      rec, n_rec)
            return True, n_tets, n_free, top, rec, n_rec
    for e in range(6):
        # edge (p, q) of t; r, s its other vertices; the faces (p, q, s) and (p, q, r) of t
        # lead to n_r and n_s, which must share the face (p, q, x)
        ip, iq = _EDGE_A[e], _EDGE_B[e]
        ir = 0
        while ir == ip or ir == iq:
            ir += 1
        is_ = 6 - ip - iq - ir
        p, q, r, s_ = S[t, ip], S[t, iq], S[t, ir], S[t, is_]
        n_r = NB[t, ir]
        n_s = NB[t, is_]
        if n_r < 0 or n_s < 0 or n_r == n_s:
            continue
        x = _apex(S, n_r, t, ir)
        if _face_nb(S, NB, n_r, s_) != n_s:
            continue
        if not (S[n_s, 0] == x or S[n_s, 1] == x or S[n_s, 2] == x or S[n_s, 3] == x):
            continue
        if not (_positive_with(V, S, t, iq, x) and _positive_with(V, S, t, ip, x)):
            continue
        if not _link32(S, NB, n_s, n_r, t, p, q):
            continue
        # as in the Delaunay 3-2 flip: around the edge p-q, n_s = (r, p, q, x), n_r = (s, p, q, x),
        # t = (r, s, p, q); the new triangle is (r, s, x)
        n_free, top, rec, n_rec = _flip32(V, S, NB, C, R2, free, n_free, n_s, n_r, t, r, s_, p, q, x, stack, top,
                                          rec, n_rec)
        return True, n_tets, n_free, top, rec, n_rec
    return False, n_tets, n_free, top, rec, n_rec


@njit(cache=True)
def repair(V, S, NB, C, R2, n_tets, max_flips, start):
    """Make the triangulation of the moved points ``V`` Delaunay again around the real points.

    ``start`` lists the tetrahedra whose faces may be violated (those of a region just
    re-triangulated, whose circumspheres are stored); empty means every tetrahedron: all
    circumspheres are recomputed first.

    Inverted or flat tetrahedra that remain (found by the first pass, or left flat by a flip)
    are left as they are, with all their faces, and a face whose flip would be degenerate is passed over,
    while everything else is flipped Delaunay; then they are reported. No early return drops
    a pending face: a repair that goes on from a local re-triangulation (``start``) need only
    look at the new tetrahedra.

    Tetrahedra that the move turned inside out are first flipped away where one flip makes
    everything around them positive again (:func:`_unfold`); those flips count in ``n_flips``
    and in ``n_unfolded``.

    Returns ``(status, n_tets, n_flips, n_unfolded, damaged)``. On a non-OK status ``damaged`` lists the
    tetrahedra where the repair gave up (inverted or flat ones, a degenerate flip, or faces no
    flip removes), for a local re-triangulation; the arrays are still a triangulation
    (combinatorially), or must be rebuilt when ``damaged`` is empty.
    """
    cap = S.shape[0]
    none = np.empty(0, dtype=np.int64)
    stack = np.empty(4 * n_tets + 64, dtype=np.int64)
    top = 0
    # slots to look at again at the end: inverted or flat tetrahedra, and faces passed over
    rec = np.empty(64, dtype=np.int64)
    n_rec = 0
    if start.shape[0] == 0:
        for t in range(n_tets):
            # _circumsphere fails (R2 = -1) exactly on inverted or flat tetrahedra: they are
            # left alone (no face of theirs is flipped) and re-triangulated by the caller
            if not _circumsphere(V, S, C, R2, t):
                rec, n_rec = _push(rec, n_rec, t)
                continue
            # each face once, from its later tetrahedron (the earlier one's sphere is known);
            # all four tested without an early exit, which branches less and is faster
            lim = R2[t] * (1.0 - _INSPHERE_RTOL)
            viol = False
            for k in range(4):
                n = NB[t, k]
                if n < t and n >= 0 and R2[n] >= 0.0:
                    b = _apex(S, n, t, k)
                    d = (V[b, 0] - C[t, 0]) ** 2 + (V[b, 1] - C[t, 1]) ** 2 + (V[b, 2] - C[t, 2]) ** 2
                    viol |= d < lim
            if viol:
                stack[top] = t
                top += 1
    else:
        for t in start:
            if t < n_tets:
                stack[top] = t
                top += 1
    flips = 0
    unfolded = 0
    # dead slots (3-2 flips), taken by 2-3 flips and filled at the end: at most one per flip,
    # of which there are at most max_flips + 1 plus one per tetrahedron recorded so far
    free = np.empty(max_flips + n_rec + 8, dtype=np.int64)
    n_free = 0
    # tetrahedra the move turned inside out: flipped away where a flip makes everything around
    # them positive again (most of them: slivers), before the Delaunay flips, which could
    # otherwise fold a twin onto them; the rest stay recorded for a local re-triangulation
    for y in range(n_rec):
        t = rec[y]
        if t >= n_tets or S[t, 0] < 0 or R2[t] >= 0.0 or _orient(V, S[t, 0], S[t, 1], S[t, 2], S[t, 3]) > 0.0:
            continue
        if n_tets + 1 > cap or top + 3 > stack.shape[0]:
            return FAIL_CAPACITY, _compact(S, NB, C, R2, n_tets, free, n_free, rec, n_rec), flips, unfolded, none
        done, n_tets, n_free, top, rec, n_rec = _unfold(V, S, NB, C, R2, n_tets, free, n_free, t, stack, top, rec,
                                                        n_rec)
        if done:
            flips += 1
            unfolded += 1
    f = np.empty(3, dtype=np.int64)
    while top > 0:
        top -= 1
        t = stack[top]
        if t >= n_tets or S[t, 0] < 0:
            continue  # a dead slot
        for k in range(4):
            if not _violates(V, S, NB, C, R2, t, k):
                continue
            n = NB[t, k]
            b = _apex(S, n, t, k)
            a = S[t, k]
            q = 0
            for x in range(4):
                if x != k:
                    f[q] = S[t, x]
                    q += 1
            o0 = _orient(V, f[0], f[1], a, b)
            o1 = _orient(V, f[1], f[2], a, b)
            o2 = _orient(V, f[2], f[0], a, b)
            if o0 == 0.0 or o1 == 0.0 or o2 == 0.0:
                # a degenerate flip: pass the face over (reported at the end for a local
                # re-triangulation) and go on with the rest, so that no pending face is lost
                rec, n_rec = _push(rec, n_rec, t)
                continue
            if (o0 > 0) == (o1 > 0) == (o2 > 0):
                # 2-3: replace t, n by three tetrahedra around the new edge a-b
                if not _link23(S, NB, t, k):
                    rec, n_rec = _push(rec, n_rec, t)
                    continue  # the edge a-b exists already (a twin): not a flip, a local repair
                if n_tets + 1 > cap or top + 3 > stack.shape[0]:
                    return FAIL_CAPACITY, _compact(S, NB, C, R2, n_tets, free, n_free, rec, n_rec), flips, unfolded, none
                n_tets, n_free, top, rec, n_rec = _flip23(V, S, NB, C, R2, n_tets, free, n_free, t, k, stack, top, rec,
                                                          n_rec)
                flips += 1
                break
            # which edge does a-b pass beside? the orientation with the odd sign
            odd = -1
            if (o0 > 0) != (o1 > 0) and (o0 > 0) != (o2 > 0):
                odd = 0
            elif (o1 > 0) != (o0 > 0) and (o1 > 0) != (o2 > 0):
                odd = 1
            elif (o2 > 0) != (o0 > 0) and (o2 > 0) != (o1 > 0):
                odd = 2
            if odd < 0:
                rec, n_rec = _push(rec, n_rec, t)
                continue  # not flippable now (two edges): perhaps after other flips
            p0 = f[odd]
            p1 = f[(odd + 1) % 3]
            r = f[(odd + 2) % 3]
            m = _face_nb(S, NB, t, r)  # across (a, p0, p1)
            if m < 0 or _face_nb(S, NB, n, r) != m or R2[m] < 0.0 or not _link32(S, NB, t, n, m, p0, p1):
                rec, n_rec = _push(rec, n_rec, t)
                continue  # edge p0-p1 has degree > 3, the third tet is damaged, or a twin: not now
            if top + 2 > stack.shape[0]:
                return FAIL_CAPACITY, _compact(S, NB, C, R2, n_tets, free, n_free, rec, n_rec), flips, unfolded, none
            # 3-2: t = (a, p0, p1, r), n = (b, p0, p1, r), m = (a, b, p0, p1) -> (a, b, r, p0), (a, b, r, p1)
            n_free, top, rec, n_rec = _flip32(V, S, NB, C, R2, free, n_free, t, n, m, a, b, p0, p1, r, stack, top,
                                              rec, n_rec)
            flips += 1
            break
        if flips > max_flips:
            return FAIL_STUCK, _compact(S, NB, C, R2, n_tets, free, n_free, rec, n_rec), flips, unfolded, none
    n_tets = _compact(S, NB, C, R2, n_tets, free, n_free, rec, n_rec)
    # nothing may be left violated (only faces passed over as unflippable can be), and no
    # tetrahedron inverted or flat
    out = np.empty(2 * n_rec + 8, dtype=np.int64)
    n_out = 0
    for y in range(n_rec):
        t = rec[y]
        if t >= n_tets:
            continue
        if R2[t] < 0.0:
            out, n_out = _push(out, n_out, t)
            continue
        for k in range(4):
            if _violates(V, S, NB, C, R2, t, k):
                out, n_out = _push(out, n_out, t)
                out, n_out = _push(out, n_out, NB[t, k])
    if n_out:
        return FAIL_STUCK, n_tets, flips, unfolded, out[:n_out].copy()
    return OK, n_tets, flips, unfolded, none
