"""The periodic Delaunay triangulation of the N original points (numba kernels): built from the
triangulation of the extended set, linked by face keys, checked.

Arrays of a periodic triangulation (capacity ``cap`` tetrahedra, rows ``0 .. K-1`` alive):

``X`` (N, 3) float64
    The points (any frame: a vertex of a tetrahedron sits at ``X[v] + box * o``).
``V`` (cap, 4) int64
    The four vertices of each tetrahedron, indices of ``X`` (pairwise distinct: a tetrahedron
    never holds a point and its own image, which is what the fall-back of small boxes covers).
``O`` (cap, 4, 3) int8
    The lattice offset of each vertex, canonical: the vertex of smallest index has offset 0.
``NB`` (cap, 4) int64
    ``NB[t, k]`` is the tetrahedron across the face opposite vertex k.
``NF`` (cap, 4) int8
    The index of that face in the neighbour: ``NB[NB[t, k], NF[t, k]] == t``.

The vertex order makes every tetrahedron positively oriented once its offsets are applied. A
neighbour ``n = NB[t, k]`` is in its own frame: its shared vertices sit at ``O[n, y] + d`` in
the frame of ``t``, one lattice translation ``d`` for all three (:func:`translation`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._grid import bin_points, wrap_points
from ._simplex import _cross, local_index, regular_sources

OK = 0
#: a tetrahedron of the extended triangulation holds a point and its own image (small box)
FAIL_SELF_IMAGE = 1
#: an offset does not fit the int8 lattice offsets
FAIL_OFFSET = 2
#: more periodic tetrahedra than the capacity (8 N + 64; Poisson points have ~6.8 N)
FAIL_CAPACITY = 3


@njit(cache=True, inline="always")
def vertex_position(X, box, V, O, t, k):
    """Position (x, y, z) of vertex k of tetrahedron t: ``X[V[t, k]] + box * O[t, k]``."""
    v = V[t, k]
    return (X[v, 0] + O[t, k, 0] * box[0], X[v, 1] + O[t, k, 1] * box[1], X[v, 2] + O[t, k, 2] * box[2])


@njit(cache=True, inline="always")
def translation(V, O, NB, NF, t, k):
    """The lattice translation d that takes the neighbour ``n = NB[t, k]`` into the frame of t:
    a shared vertex at offset ``O[n, y]`` in n sits at ``O[n, y] + d`` in t. Returns
    (d0, d1, d2)."""
    x = 1 if k == 0 else 0
    n = NB[t, k]
    y = local_index(V, n, V[t, x])
    return (O[t, x, 0] - O[n, y, 0], O[t, x, 1] - O[n, y, 1], O[t, x, 2] - O[n, y, 2])


@njit(cache=True, inline="always")
def tet_positions(X, box, V, O, t, P):
    """The four vertices of tetrahedron t at their offsets, into P (4, 3)."""
    for x in range(4):
        v = V[t, x]
        for d in range(3):
            P[x, d] = X[v, d] + O[t, x, d] * box[d]


@njit(cache=True, inline="always")
def edge_vectors(X, box, V, O, t):
    """Vertex 0 of tetrahedron t at its offset, and the edges from it to vertices 1, 2, 3."""
    p0 = vertex_position(X, box, V, O, t, 0)
    p1 = vertex_position(X, box, V, O, t, 1)
    p2 = vertex_position(X, box, V, O, t, 2)
    p3 = vertex_position(X, box, V, O, t, 3)
    return (p0, (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]), (p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]),
            (p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]))


@njit(cache=True, inline="always")
def orient_tet(X, box, V, O, t):
    """Six times the signed volume of tetrahedron t with its offsets applied, and the cube of
    its longest edge from vertex 0 (a scale for flatness tests)."""
    p0, (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = edge_vectors(X, box, V, O, t)
    x0, x1, x2 = _cross(b0, b1, b2, c0, c1, c2)
    e = max(a0 * a0 + a1 * a1 + a2 * a2, b0 * b0 + b1 * b1 + b2 * b2, c0 * c0 + c1 * c1 + c2 * c2)
    return a0 * x0 + a1 * x1 + a2 * x2, e * np.sqrt(e)


@njit(cache=True)
def representatives(P, S, idx, shifts, N, cap):
    """One tetrahedron per periodic class from the triangulation of the extended set.

    ``S`` (K_ext, 4) are tetrahedra of the extended points ``P`` (original index ``idx``, image
    shift ``shifts``) that contain every tetrahedron with an original vertex (those without one
    are passed over). A tetrahedron with an original vertex that holds a point twice (a point
    and its own image: small boxes) fails the build. Each periodic
    tetrahedron is kept in the translate where its vertex of smallest original index is the
    original itself (shift 0): exactly one per class, and in the extended set since it has an
    original vertex. Vertices are reordered to positive orientation.

    Returns ``(status, V, O, K)`` with arrays of capacity ``cap`` (rows ``0 .. K-1`` filled).
    """
    V = np.empty((cap, 4), dtype=np.int64)
    O = np.zeros((cap, 4, 3), dtype=np.int8)
    K = 0
    for t in range(S.shape[0]):
        if S[t, 0] >= N and S[t, 1] >= N and S[t, 2] >= N and S[t, 3] >= N:
            continue  # between images only (Qhull's output has them; every class has a translate
            # with an original vertex)
        g0, g1, g2, g3 = idx[S[t, 0]], idx[S[t, 1]], idx[S[t, 2]], idx[S[t, 3]]
        if g0 == g1 or g0 == g2 or g0 == g3 or g1 == g2 or g1 == g3 or g2 == g3:
            return FAIL_SELF_IMAGE, V, O, 0
        a = 0
        if g1 < idx[S[t, a]]:
            a = 1
        if g2 < idx[S[t, a]]:
            a = 2
        if g3 < idx[S[t, a]]:
            a = 3
        if S[t, a] >= N:
            continue  # another translate of this class is the representative
        if K == cap:
            return FAIL_CAPACITY, V, O, 0
        for k in range(4):
            m = S[t, k]
            V[K, k] = idx[m]
            for d in range(3):
                s = shifts[m, d]
                if s < -127 or s > 127:
                    return FAIL_OFFSET, V, O, 0
                O[K, k, d] = s
        # orientation from the extended positions (the same numbers as X + box * O)
        a0 = P[S[t, 1], 0] - P[S[t, 0], 0]
        a1 = P[S[t, 1], 1] - P[S[t, 0], 1]
        a2 = P[S[t, 1], 2] - P[S[t, 0], 2]
        b0 = P[S[t, 2], 0] - P[S[t, 0], 0]
        b1 = P[S[t, 2], 1] - P[S[t, 0], 1]
        b2 = P[S[t, 2], 2] - P[S[t, 0], 2]
        c0 = P[S[t, 3], 0] - P[S[t, 0], 0]
        c1 = P[S[t, 3], 1] - P[S[t, 0], 1]
        c2 = P[S[t, 3], 2] - P[S[t, 0], 2]
        x0, x1, x2 = _cross(b0, b1, b2, c0, c1, c2)
        if a0 * x0 + a1 * x1 + a2 * x2 < 0.0:
            v = V[K, 0]  # swap vertices 0 and 1, offsets with them
            V[K, 0] = V[K, 1]
            V[K, 1] = v
            for d in range(3):
                o = O[K, 0, d]
                O[K, 0, d] = O[K, 1, d]
                O[K, 1, d] = o
        K += 1
    return OK, V, O, K


@njit(cache=True, inline="always")
def _pack3(o0, o1, o2):
    """Three small offsets (-8 .. 7) in 12 bits."""
    return ((o0 + 8) << 8) | ((o1 + 8) << 4) | (o2 + 8)


@njit(cache=True)
def face_keys(V, O, K, N):
    """A key of every face (t, k), equal for the two faces glued to each other.

    The face's three vertices are sorted by index and its offsets taken relative to the first;
    ``key1 = v0 * N + v1`` and ``key2 = v2 * 2^24 + offsets of v1, v2 (12 bits each)``, so faces
    of the same periodic class (the same vertices at the same relative offsets) have equal keys.
    Returns ``key1, key2`` (4 K,) for face ``4 t + k``.
    """
    key1 = np.empty(4 * K, dtype=np.int64)
    key2 = np.empty(4 * K, dtype=np.int64)
    loc = np.empty(3, dtype=np.int64)
    for t in range(K):
        for k in range(4):
            q = 0
            for x in range(4):
                if x != k:
                    loc[q] = x
                    q += 1
            # sort the three local positions by vertex index (a network of three swaps)
            if V[t, loc[1]] < V[t, loc[0]]:
                loc[0], loc[1] = loc[1], loc[0]
            if V[t, loc[2]] < V[t, loc[1]]:
                loc[1], loc[2] = loc[2], loc[1]
            if V[t, loc[1]] < V[t, loc[0]]:
                loc[0], loc[1] = loc[1], loc[0]
            x0, x1, x2 = loc[0], loc[1], loc[2]
            p1 = _pack3(O[t, x1, 0] - O[t, x0, 0], O[t, x1, 1] - O[t, x0, 1], O[t, x1, 2] - O[t, x0, 2])
            p2 = _pack3(O[t, x2, 0] - O[t, x0, 0], O[t, x2, 1] - O[t, x0, 1], O[t, x2, 2] - O[t, x0, 2])
            key1[4 * t + k] = V[t, x0] * N + V[t, x1]
            key2[4 * t + k] = (V[t, x2] << 24) | (p1 << 12) | p2
    return key1, key2


@njit(cache=True)
def link_faces(order, key1, key2, NB, NF):
    """Glue the faces that ``order`` (the faces sorted by key) puts next to each other.

    Every key must occur exactly twice (a closed triangulation of the torus). Returns the number
    of faces that do not pair up (0 when the link is complete).
    """
    M = order.shape[0]
    bad = 0
    i = 0
    while i < M:
        f = order[i]
        if i + 1 < M:
            g = order[i + 1]
            same = key1[f] == key1[g] and key2[f] == key2[g]
            third = i + 2 < M and key1[order[i + 2]] == key1[f] and key2[order[i + 2]] == key2[f]
        else:
            same = False
            third = False
        if not same or third:
            bad += 1
            i += 1
            continue
        t, k = f // 4, f % 4
        n, y = g // 4, g % 4
        NB[t, k] = n
        NF[t, k] = y
        NB[n, y] = t
        NF[n, y] = k
        i += 2
    return bad


@njit(cache=True)
def edge_keys(V, O, K, N):
    """A key of every edge copy (6 per tetrahedron), equal for the copies of one periodic edge:
    ``(v0 * N + v1) * 4096 + offset of v1 relative to v0`` with ``v0 < v1``."""
    keys = np.empty(6 * K, dtype=np.int64)
    m = 0
    for t in range(K):
        for p in range(3):
            for q in range(p + 1, 4):
                a, b = p, q
                if V[t, b] < V[t, a]:
                    a, b = q, p
                off = _pack3(O[t, b, 0] - O[t, a, 0], O[t, b, 1] - O[t, a, 1], O[t, b, 2] - O[t, a, 2])
                keys[m] = (V[t, a] * N + V[t, b]) * 4096 + off
                m += 1
    return keys


@njit(cache=True, inline="always")
def _apex_side(X, box, V, O, t, k, n, y, d0, d1, d2):
    """Six times the signed volume of t with vertex k replaced by n's apex (vertex y of n, at
    its offset plus the translation d into t's frame): negative when the two apices lie on
    opposite sides of the shared face."""
    b = V[n, y]
    q = (X[b, 0] + (O[n, y, 0] + d0) * box[0], X[b, 1] + (O[n, y, 1] + d1) * box[1],
         X[b, 2] + (O[n, y, 2] + d2) * box[2])
    p0 = q if k == 0 else vertex_position(X, box, V, O, t, 0)
    p1 = q if k == 1 else vertex_position(X, box, V, O, t, 1)
    p2 = q if k == 2 else vertex_position(X, box, V, O, t, 2)
    p3 = q if k == 3 else vertex_position(X, box, V, O, t, 3)
    a0, a1, a2 = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    b0, b1, b2 = p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]
    c0, c1, c2 = p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]
    x0, x1, x2 = _cross(b0, b1, b2, c0, c1, c2)
    return a0 * x0 + a1 * x1 + a2 * x2


@njit(cache=True)
def structure_errors(X, box, V, O, NB, NF, K, N):
    """Count what is wrong with a periodic triangulation.

    Returns ``(n_negative, n_asymmetric, n_mismatched, n_bad_offsets)``: tetrahedra not
    positively oriented (with offsets applied), faces whose neighbour does not point back,
    glued faces whose three shared vertices are not the same points at one common lattice
    translation, or whose apices coincide or lie on the same side of the face, and tetrahedra
    whose offsets are not canonical (vertex of smallest index at offset 0) or hold a vertex
    twice.
    """
    n_neg = 0
    n_asym = 0
    n_mis = 0
    n_off = 0
    for t in range(K):
        d6, _ = orient_tet(X, box, V, O, t)
        if not d6 > 0.0:
            n_neg += 1
        a = 0
        for k in range(1, 4):
            if V[t, k] < V[t, a]:
                a = k
        if O[t, a, 0] != 0 or O[t, a, 1] != 0 or O[t, a, 2] != 0:
            n_off += 1
        for k in range(4):
            for y in range(k + 1, 4):
                if V[t, k] == V[t, y]:
                    n_off += 1
        for k in range(4):
            n = NB[t, k]
            y = NF[t, k]
            if n < 0 or n >= K or y < 0 or y > 3 or NB[n, y] != t or NF[n, y] != k:
                n_asym += 1
                continue
            # the three shared vertices: the same points, one translation
            x0 = 1 if k == 0 else 0
            w = V[t, x0]
            z = local_index(V, n, w)
            ok = V[n, z] == w and z != y
            d0 = O[t, x0, 0] - O[n, z, 0]
            d1 = O[t, x0, 1] - O[n, z, 1]
            d2 = O[t, x0, 2] - O[n, z, 2]
            for x in range(4):
                if x == k:
                    continue
                w = V[t, x]
                z = local_index(V, n, w)
                if V[n, z] != w or z == y:
                    ok = False
                    continue
                if O[t, x, 0] - O[n, z, 0] != d0 or O[t, x, 1] - O[n, z, 1] != d1 or O[t, x, 2] - O[n, z, 2] != d2:
                    ok = False
            # the apices: not the same point (a tetrahedron glued to its own mirror image), and on
            # opposite sides of the face (t with its apex replaced by n's turns negative)
            if (V[t, k] == V[n, y] and O[t, k, 0] == O[n, y, 0] + d0 and O[t, k, 1] == O[n, y, 1] + d1
                    and O[t, k, 2] == O[n, y, 2] + d2):
                ok = False
            elif ok and not _apex_side(X, box, V, O, t, k, n, y, d0, d1, d2) < 0.0:
                ok = False
            if not ok:
                n_mis += 1
    return n_neg, n_asym, n_mis, n_off


@njit(cache=True)
def circumcentres(X, box, V, O, K):
    """Circumcentres (in each tetrahedron's frame), squared radii, Jacobian vectors and signed
    volumes of the tetrahedra ``0 .. K-1``.

    As :func:`._simplex.circumcentres`, on the positions ``X[V] + box * O``. Returns ``H``
    (K, 3), ``R2`` (K,), ``U`` (K, 3, 3), ``D`` (K,) six times the signed volume and ``E`` (K,)
    the longest edge from vertex 0. Flat tetrahedra (D = 0) get NaN circumcentres, ``R2 = -1``.
    """
    H = np.empty((K, 3))
    R2 = np.empty(K)
    U = np.empty((K, 3, 3))
    D = np.empty(K)
    E = np.empty(K)
    for t in range(K):
        p0, (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = edge_vectors(X, box, V, O, t)
        bc = _cross(b0, b1, b2, c0, c1, c2)
        ca = _cross(c0, c1, c2, a0, a1, a2)
        ab = _cross(a0, a1, a2, b0, b1, b2)
        d = a0 * bc[0] + a1 * bc[1] + a2 * bc[2]
        na = a0 * a0 + a1 * a1 + a2 * a2
        nb = b0 * b0 + b1 * b1 + b2 * b2
        nc = c0 * c0 + c1 * c1 + c2 * c2
        D[t] = d
        E[t] = np.sqrt(max(na, nb, nc))
        if d != 0.0:
            inv = 1.0 / d
            r2 = 0.0
            for x in range(3):
                h = 0.5 * (na * bc[x] + nb * ca[x] + nc * ab[x]) * inv
                H[t, x] = p0[x] + h
                r2 += h * h
                U[t, 0, x] = bc[x] * inv
                U[t, 1, x] = ca[x] * inv
                U[t, 2, x] = ab[x] * inv
            R2[t] = r2
        else:
            H[t, :] = np.nan
            R2[t] = -1.0
            U[t, :, :] = 0.0
    return H, R2, U, D, E


@njit(cache=True)
def flat_sources(box, V, O, NB, NF, H, U, D, E, K, rel_tol):
    """Give every flat tetrahedron the circumcentre of a regular face neighbour, in its own frame.

    As :func:`._simplex.flat_sources`: four cocircular points have no circumcentre, and a face
    neighbour's lies on their circle's axis. ``H`` and ``U`` of a flat tetrahedron are
    overwritten with the neighbour's (translated into the flat one's frame). Returns ``src``
    (K,): the regular tetrahedron whose circumcentre each one uses (itself when regular, -1 when
    none can be reached), through which a gradient with respect to that vertex is taken.
    """
    src, changed = regular_sources(D, E, K, rel_tol)
    while changed:
        changed = False
        for t in range(K):
            if src[t] >= 0:
                continue
            for k in range(4):
                n = NB[t, k]
                if n >= 0 and src[n] >= 0:
                    d0, d1, d2 = translation(V, O, NB, NF, t, k)
                    src[t] = src[n]
                    H[t, 0] = H[n, 0] + d0 * box[0]
                    H[t, 1] = H[n, 1] + d1 * box[1]
                    H[t, 2] = H[n, 2] + d2 * box[2]
                    U[t, :, :] = U[n, :, :]
                    changed = True
                    break
    return src


@njit(cache=True)
def sphere_violations(X, box, V, O, H, R2, K, nc, rtol):
    """Tetrahedra whose circumsphere holds a point of the periodic set that is not one of their
    vertices (the empty-circumsphere test over every image of every point).

    Points are binned on a periodic ``nc`` grid (wrapped into the box first, so ``X`` may be in
    any frame); each sphere is searched over the grid cells it overlaps, every image at its
    lattice shift. A point counts as inside when its squared distance from the centre is below
    ``R2 (1 - rtol)``; a vertex is recognised by its index and offset, exactly. A sphere whose
    radius exceeds half the box diagonal counts as violated without a search (it holds an image
    of its own vertex). Returns
    the number of violating tetrahedra and the largest relative violation ``1 - d^2 / R2``.
    """
    xw, w = wrap_points(X, box)
    counts, order = bin_points(xw, box, nc)
    n_bad = 0
    worst = 0.0
    lo = np.empty(3, dtype=np.int64)
    hi = np.empty(3, dtype=np.int64)
    for t in range(K):
        r2 = R2[t]
        if not r2 > 0.0:
            n_bad += 1
            worst = max(worst, 1.0)
            continue
        r = np.sqrt(r2)
        if r2 > 0.25 * (box[0] ** 2 + box[1] ** 2 + box[2] ** 2):
            # some component of (vertex - centre) exceeds half the box there, so an image of
            # the vertex lies inside: violated (and too costly to search)
            n_bad += 1
            worst = max(worst, 1.0)
            continue
        for d in range(3):
            cs = box[d] / nc[d]
            lo[d] = int(np.floor((H[t, d] - r) / cs))
            hi[d] = int(np.floor((H[t, d] + r) / cs))
        bad = False
        for g0 in range(lo[0], hi[0] + 1):
            w0 = g0 % nc[0]
            s0 = (g0 - w0) // nc[0]
            for g1 in range(lo[1], hi[1] + 1):
                w1 = g1 % nc[1]
                s1 = (g1 - w1) // nc[1]
                for g2 in range(lo[2], hi[2] + 1):
                    w2 = g2 % nc[2]
                    s2 = (g2 - w2) // nc[2]
                    c = (w0 * nc[1] + w1) * nc[2] + w2
                    for q in range(counts[c], counts[c + 1]):
                        j = order[q]
                        y0 = xw[j, 0] + s0 * box[0]
                        y1 = xw[j, 1] + s1 * box[1]
                        y2 = xw[j, 2] + s2 * box[2]
                        dist2 = (y0 - H[t, 0]) ** 2 + (y1 - H[t, 1]) ** 2 + (y2 - H[t, 2]) ** 2
                        if dist2 >= r2 * (1.0 - rtol):
                            continue
                        # a vertex of t? (the image of j at offset s - w[j] in X's frame)
                        vert = False
                        for k in range(4):
                            if (V[t, k] == j and O[t, k, 0] == s0 - w[j, 0] and O[t, k, 1] == s1 - w[j, 1]
                                    and O[t, k, 2] == s2 - w[j, 2]):
                                vert = True
                        if vert:
                            continue
                        bad = True
                        worst = max(worst, 1.0 - dist2 / r2)
        if bad:
            n_bad += 1
    return n_bad, worst
