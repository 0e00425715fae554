"""Numba kernels of the periodic Voronoi geometry core.

Every function here takes contiguous float64 / int64 arrays and scalars and returns arrays; the
validating, orchestrating code lives in :mod:`hitgeom.geometry.tessellation`.

Notation: ``P`` (M, 3) are the points of the extended (periodically imaged) set, ``S`` (K, 4) the
Delaunay tetrahedra, ``NB`` (K, 4) their neighbours (``NB[t, k]`` is opposite vertex ``k``, -1 on
the hull), ``idx`` (M,) the original index of every extended point and ``shifts`` (M, 3) its
integer image shift. Points ``0 .. N-1`` of the extended set are the originals.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# local edge numbering of a tetrahedron: (0,1) (0,2) (0,3) (1,2) (1,3) (2,3)
_EDGE_A = np.array([0, 0, 0, 1, 1, 2], dtype=np.int64)
_EDGE_B = np.array([1, 2, 3, 2, 3, 3], dtype=np.int64)


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def sub(P, i, j):
    """P[i] - P[j] as a tuple."""
    return P[i, 0] - P[j, 0], P[i, 1] - P[j, 1], P[i, 2] - P[j, 2]


@njit(cache=True, inline="always")
def tet_terms(P, p0, p1, p2, p3):
    """The pieces of a tetrahedron's circumcentre and its Jacobian.

    With a, b, c = p1 - p0, p2 - p0, p3 - p0: returns ``D = a . (b x c)`` (six times the signed
    volume), the squared lengths |a|^2, |b|^2, |c|^2 and the cross products b x c, c x a, a x b.
    Then ``h = p0 + (|a|^2 b x c + |b|^2 c x a + |c|^2 a x b) / (2 D)`` and the Jacobian vectors
    are the cross products over D.
    """
    a0, a1, a2 = sub(P, p1, p0)
    b0, b1, b2 = sub(P, p2, p0)
    c0, c1, c2 = sub(P, p3, p0)
    bc = _cross(b0, b1, b2, c0, c1, c2)
    ca = _cross(c0, c1, c2, a0, a1, a2)
    ab = _cross(a0, a1, a2, b0, b1, b2)
    d = a0 * bc[0] + a1 * bc[1] + a2 * bc[2]
    na = a0 * a0 + a1 * a1 + a2 * a2
    nb = b0 * b0 + b1 * b1 + b2 * b2
    nc = c0 * c0 + c1 * c1 + c2 * c2
    return d, na, nb, nc, bc, ca, ab


@njit(cache=True)
def circumcentres(P, S):
    """Circumcentres of all tetrahedra and the vectors of their Jacobians.

    Returns
    -------
    H : (K, 3) circumcentres.
    U : (K, 3, 3) ``U[t, k-1] = (p_{k+1} - p_0) x (p_{k+2} - p_0) / D`` for k = 1, 2, 3 (cyclic),
        so that ``dh/dp_k = U[t, k-1] (p_k - h)^T`` and ``dh/dp_0 = I - sum_k dh/dp_k``.
    D : (K,) six times the signed volume.
    E : (K,) the longest edge from vertex 0 (a length scale for degeneracy tests).
    """
    K = S.shape[0]
    H = np.empty((K, 3))
    U = np.empty((K, 3, 3))
    D = np.empty(K)
    E = np.empty(K)
    for t in range(K):
        p0 = S[t, 0]
        d, na, nb, nc, bc, ca, ab = tet_terms(P, p0, S[t, 1], S[t, 2], S[t, 3])
        D[t] = d
        E[t] = np.sqrt(max(na, nb, nc))
        if d != 0.0:
            inv = 1.0 / d
            for x in range(3):
                H[t, x] = P[p0, x] + 0.5 * (na * bc[x] + nb * ca[x] + nc * ab[x]) * inv
                U[t, 0, x] = bc[x] * inv
                U[t, 1, x] = ca[x] * inv
                U[t, 2, x] = ab[x] * inv
        else:
            H[t, :] = np.nan
            U[t, :, :] = 0.0
    return H, U, D, E


@njit(cache=True)
def flat_sources(S, NB, D, E, rel_tol):
    """For every tetrahedron, the tetrahedron whose circumcentre stands in for its own.

    A flat tetrahedron (``|D| <= rel_tol * E^3``: four cocircular points, as Qhull's triangulated
    output emits inside clusters of cospherical points) has no circumcentre. Its four points lie
    on one circle, so any face neighbour's circumcentre lies on that circle's axis; taking a
    non-flat face neighbour's circumcentre reproduces the vertex of the cospherical cluster the
    flat tetrahedron belongs to, and the facets through it keep their exact areas.

    Returns ``src`` (K,) with ``src[t] == t`` for regular tetrahedra and -1 where no regular
    tetrahedron could be reached (only on the hull of the extended set).
    """
    K = S.shape[0]
    src = np.empty(K, dtype=np.int64)
    n_flat = 0
    for t in range(K):
        e = E[t]
        if abs(D[t]) > rel_tol * e * e * e:
            src[t] = t
        else:
            src[t] = -1
            n_flat += 1
    changed = n_flat > 0
    while changed:
        changed = False
        for t in range(K):
            if src[t] >= 0:
                continue
            for k in range(4):
                n = NB[t, k]
                if n >= 0 and src[n] >= 0:
                    src[t] = src[n]
                    changed = True
                    break
    return src


@njit(cache=True)
def _bin_points(X, box, nc):
    """Counting sort of points into an nc[0] x nc[1] x nc[2] periodic grid (CSR)."""
    n = X.shape[0]
    ncell = nc[0] * nc[1] * nc[2]
    cell = np.empty(n, dtype=np.int64)
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        g0 = min(int(X[i, 0] / box[0] * nc[0]), nc[0] - 1)
        g1 = min(int(X[i, 1] / box[1] * nc[1]), nc[1] - 1)
        g2 = min(int(X[i, 2] / box[2] * nc[2]), nc[2] - 1)
        c = (g0 * nc[1] + g1) * nc[2] + g2
        cell[i] = c
        counts[c + 1] += 1
    for c in range(ncell):
        counts[c + 1] += counts[c]
    order = np.empty(n, dtype=np.int64)
    fill = counts[:-1].copy()
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return counts, order


@njit(cache=True, inline="always")
def _is_vertex(P, S, t, y0, y1, y2, r2):
    """Whether the point y is a vertex of tetrahedron t (to rounding: 1e-10 of the radius). A
    sliver's circumcentre is good to ~1e-10 of its radius only, so its own vertices can test
    as inside its sphere."""
    for x in range(4):
        v = S[t, x]
        e = (P[v, 0] - y0) ** 2 + (P[v, 1] - y1) ** 2 + (P[v, 2] - y2) ** 2
        if e <= 1e-20 * r2:
            return True
    return False


@njit(cache=True, inline="always")
def _wrap_cell(g, m):
    """Grid cell g on a periodic axis of m cells: (cell in 0 .. m-1, box shift). Without integer
    division where g is within one box of the grid (every sphere the image check searches; the
    image check went from 0.32 to 0.28 ms per step at N = 512 with this alone,
    `benchmarks/profile_step.py --n 512 --warmup 200`)."""
    if 0 <= g < m:
        return g, 0
    if -m <= g < 0:
        return g + m, -1
    if m <= g < 2 * m:
        return g - m, 1
    w = g % m
    return w, (g - w) // m


@njit(cache=True)
def shell_violations(P, X, box, nc, lo, hi, S, H, src, first, N, max_cells, check_present,
                     present, layers, R2):
    """Check that the Delaunay tetrahedra around the original points are those of the periodic set.

    A tetrahedron with an original vertex is Delaunay for the infinite periodic point set when
    its circumsphere holds no periodic image that was left out of the extended set ``P`` (the
    images outside the padded region ``[lo, hi)``). Spheres inside the region pass at once; the
    others are searched on a periodic grid of the original points ``X``. The originals are the
    vertices ``first .. first + N - 1``; a tetrahedron that joins one to a vertex below ``first``
    (a Bowyer-Watson super-vertex) is a fatal violation.

    With ``check_present`` every such sphere is searched, and a present point strictly inside it
    also counts as a (fatal) violation: the tetrahedra around the originals are then verified
    to be Delaunay for the whole periodic set, whatever built them.

    ``present`` (N, (2 layers + 1)^3) bool, when not empty, says which images are in the
    extended set (for points that have moved since it was built); spheres inside ``[lo, hi)``
    still skip the search, so the caller shrinks that region by the largest displacement.

    An empty ``src`` means every tetrahedron uses its own circumcentre. ``R2`` (K,), when not
    empty, holds the squared circumradii that go with ``H`` (a live
    Bowyer-Watson state keeps them): read in order instead of recomputed from a vertex, which
    is a scattered read per tetrahedron.

    Returns
    -------
    n_bad : int
        Number of violating tetrahedra.
    n_fatal : int
        Of those, the ones no added image can mend: no usable circumcentre, a sphere too large to
        search, or a vertex that is not a point of the periodic set (index >= len(idx)).
    missing : (n_missing, 4) int64 ndarray
        The left-out images found inside spheres, as (original index, shift x, y, z); an image
        may be listed more than once.
    """
    counts, order = _bin_points(X, box, nc)
    n_bad = 0
    n_fatal = 0
    K = S.shape[0]
    M = P.shape[0]
    cap = 1024
    missing = np.empty((cap, 4), dtype=np.int64)
    n_missing = 0
    g_lo = np.empty(3, dtype=np.int64)
    g_hi = np.empty(3, dtype=np.int64)
    last = first + N
    for t in range(K):
        has_orig = False
        foreign = False
        for x in range(4):
            v = S[t, x]
            if first <= v < last:
                has_orig = True
            elif v < first or v >= M:
                foreign = True
        if not has_orig:
            continue
        s = src[t] if src.shape[0] > 0 else t
        if s < 0 or foreign:
            n_bad += 1
            n_fatal += 1
            continue
        if R2.shape[0] > 0 and R2[s] >= 0.0:
            r2 = R2[s]
        else:
            p = S[t, 0]
            r2 = 0.0
            for d in range(3):
                r2 += (H[s, d] - P[p, d]) ** 2
        r = np.sqrt(r2)
        inside = True
        for d in range(3):
            if H[s, d] - r < lo[d] or H[s, d] + r >= hi[d]:
                inside = False
        if inside and not check_present:
            continue
        ncells = 1
        for d in range(3):
            cs = box[d] / nc[d]
            g_lo[d] = int(np.floor((H[s, d] - r) / cs))
            g_hi[d] = int(np.floor((H[s, d] + r) / cs))
            ncells *= g_hi[d] - g_lo[d] + 1
        if ncells > max_cells:
            n_bad += 1
            n_fatal += 1
            continue
        r2_strict = r2 * (1.0 - 1e-10)
        bad = False
        fatal = False
        for g0 in range(g_lo[0], g_hi[0] + 1):
            w0, s0 = _wrap_cell(g0, nc[0])
            for g1 in range(g_lo[1], g_hi[1] + 1):
                w1, s1 = _wrap_cell(g1, nc[1])
                for g2 in range(g_lo[2], g_hi[2] + 1):
                    w2, s2 = _wrap_cell(g2, nc[2])
                    c = (w0 * nc[1] + w1) * nc[2] + w2
                    for q in range(counts[c], counts[c + 1]):
                        j = order[q]
                        y0 = X[j, 0] + s0 * box[0]
                        y1 = X[j, 1] + s1 * box[1]
                        y2 = X[j, 2] + s2 * box[2]
                        dist2 = (y0 - H[s, 0]) ** 2 + (y1 - H[s, 1]) ** 2 + (y2 - H[s, 2]) ** 2
                        if dist2 >= r2_strict:
                            continue
                        if present.shape[0] > 0:
                            w = 2 * layers + 1
                            inside_set = (abs(s0) <= layers and abs(s1) <= layers and abs(s2) <= layers
                                          and present[j, ((s0 + layers) * w + s1 + layers) * w + s2 + layers])
                        else:
                            inside_set = not (y0 < lo[0] or y0 >= hi[0] or y1 < lo[1] or y1 >= hi[1]
                                              or y2 < lo[2] or y2 >= hi[2])
                        if inside_set:
                            if check_present and not _is_vertex(P, S, t, y0, y1, y2, r2):
                                fatal = True
                            continue
                        bad = True
                        if n_missing == cap:
                            grown = np.empty((2 * cap, 4), dtype=np.int64)
                            grown[:cap] = missing
                            missing = grown
                            cap *= 2
                        missing[n_missing, 0] = j
                        missing[n_missing, 1] = s0
                        missing[n_missing, 2] = s1
                        missing[n_missing, 3] = s2
                        n_missing += 1
        if bad or fatal:
            n_bad += 1
        if fatal:
            n_fatal += 1
    return n_bad, n_fatal, missing[:n_missing].copy()


@njit(cache=True)
def _is_canonical(u, v, N, idx, shifts):
    """Orient the extended edge (u, v) as (a, b) with ``a`` original, if it represents its
    periodic facet; return (-1, -1) for the other edges of the same facet class."""
    if u < N and v < N:
        if u < v:
            return u, v
        return v, u
    if u < N:
        a = u
        b = v
    elif v < N:
        a = v
        b = u
    else:
        return -1, -1
    j = idx[b]
    if j > a:
        return a, b
    if j == a:
        for d in range(3):
            if shifts[b, d] > 0:
                return a, b
            if shifts[b, d] < 0:
                return -1, -1
    return -1, -1


@njit(cache=True)
def facet_rings(S, NB, N, idx, shifts):
    """Enumerate each periodic Voronoi facet once with its ring of tetrahedra in cyclic order.

    The ring of the Delaunay edge (a, b) is walked through face adjacency, so the cyclic order
    is combinatorial and exact (no angular sort, which is ill-posed where vertices coincide).

    Returns
    -------
    fa, fb : (F,) extended indices of the two cells (``fa`` original).
    ptr : (F + 1,) offsets into ``ring``.
    ring : (sum,) tetrahedra around each facet.
    n_open : number of rings that hit the hull (the image shell was too thin).
    """
    K = S.shape[0]
    visited = np.zeros((K, 6), dtype=np.bool_)
    fa = np.empty(2 * K, dtype=np.int64)
    fb = np.empty(2 * K, dtype=np.int64)
    ptr = np.empty(2 * K + 1, dtype=np.int64)
    ptr[0] = 0
    ring = np.empty(6 * K, dtype=np.int64)
    F = 0
    nr = 0
    n_open = 0
    for t in range(K):
        if S[t, 0] >= N and S[t, 1] >= N and S[t, 2] >= N and S[t, 3] >= N:
            continue  # no original vertex: no canonical edge
        for e in range(6):
            if visited[t, e]:
                continue
            pu = _EDGE_A[e]
            pv = _EDGE_B[e]
            u = S[t, pu]
            v = S[t, pv]
            a, b = _is_canonical(u, v, N, idx, shifts)
            if a < 0:
                continue
            # one of the two other local positions of t: where the walk starts
            oth0 = 0
            while oth0 == pu or oth0 == pv:
                oth0 += 1
            cur = t
            back = S[t, oth0]
            start = nr
            ok = True
            uv = u + v
            while True:
                # record cur and mark its copy of the edge; local positions without branches
                ring[nr] = cur
                nr += 1
                lu = _position(S, cur, u)
                lv = _position(S, cur, v)
                lb = _position(S, cur, back)
                visited[cur, _local_edge(min(lu, lv), max(lu, lv))] = True
                # forward vertex: the fourth one (the vertex sums differ by it)
                fwd = S[cur, 0] + S[cur, 1] + S[cur, 2] + S[cur, 3] - uv - back
                nxt = NB[cur, lb]
                if nxt < 0:
                    ok = False
                    break
                back = fwd
                cur = nxt
                if cur == t:
                    break
                if nr - start > K:
                    ok = False
                    break
            if not ok:
                n_open += 1
                nr = start
                continue
            fa[F] = a
            fb[F] = b
            F += 1
            ptr[F] = nr
    return fa[:F], fb[:F], ptr[: F + 1], ring[:nr], n_open


@njit(cache=True, inline="always")
def _position(S, t, x):
    """Local index of vertex ``x`` in tetrahedron ``t`` (which has it), without branches."""
    return (S[t, 1] == x) * 1 + (S[t, 2] == x) * 2 + (S[t, 3] == x) * 3


@njit(cache=True, inline="always")
def _local_edge(p, q):
    # p < q
    if p == 0:
        return q - 1
    if p == 1:
        return q + 1
    return 5


@njit(cache=True, inline="always")
def _ring_mean(H, src, ring, s0, L):
    """Mean of the Voronoi vertices of the ring ``ring[s0:s0 + L]``."""
    m0 = 0.0
    m1 = 0.0
    m2 = 0.0
    for k in range(L):
        h = src[ring[s0 + k]]
        m0 += H[h, 0]
        m1 += H[h, 1]
        m2 += H[h, 2]
    return m0 / L, m1 / L, m2 / L


@njit(cache=True)
def facet_geometry(P, H, src, fa, fb, ptr, ring):
    """Area vector, area, centroid and unit normal (from ``fa`` towards ``fb``) of every facet.

    The polygon's vectors are taken about its own vertex mean. Returns ``avec`` (F, 3) the area
    vector in ring orientation, ``area`` (F,), ``centroid`` (F, 3) in the frame of cell ``fa``
    and ``normal`` (F, 3).
    """
    F = fa.shape[0]
    avec = np.zeros((F, 3))
    area = np.zeros(F)
    cen = np.zeros((F, 3))
    nrm = np.zeros((F, 3))
    for f in range(F):
        s0 = ptr[f]
        L = ptr[f + 1] - s0
        m0, m1, m2 = _ring_mean(H, src, ring, s0, L)
        A0 = 0.0
        A1 = 0.0
        A2 = 0.0
        g = src[ring[s0]]
        for k in range(L):
            # consecutive ring vertices h, g (no modulo: an integer division per vertex)
            h = g
            g = src[ring[s0 + k + 1]] if k + 1 < L else src[ring[s0]]
            x0, x1, x2 = _cross(H[h, 0] - m0, H[h, 1] - m1, H[h, 2] - m2,
                                H[g, 0] - m0, H[g, 1] - m1, H[g, 2] - m2)
            A0 += x0
            A1 += x1
            A2 += x2
        A0 *= 0.5
        A1 *= 0.5
        A2 *= 0.5
        a = np.sqrt(A0 * A0 + A1 * A1 + A2 * A2)
        avec[f, 0] = A0
        avec[f, 1] = A1
        avec[f, 2] = A2
        area[f] = a
        cen[f, 0] = m0
        cen[f, 1] = m1
        cen[f, 2] = m2
        e0 = P[fb[f], 0] - P[fa[f], 0]
        e1 = P[fb[f], 1] - P[fa[f], 1]
        e2 = P[fb[f], 2] - P[fa[f], 2]
        if a > 0.0:
            n0 = A0 / a
            n1 = A1 / a
            n2 = A2 / a
            # centroid of the polygon: area-weighted fan triangles about the mean
            wsum = 0.0
            c0 = 0.0
            c1 = 0.0
            c2 = 0.0
            g = src[ring[s0]]
            for k in range(L):
                h = g
                g = src[ring[s0 + k + 1]] if k + 1 < L else src[ring[s0]]
                x0, x1, x2 = _cross(H[h, 0] - m0, H[h, 1] - m1, H[h, 2] - m2,
                                    H[g, 0] - m0, H[g, 1] - m1, H[g, 2] - m2)
                w = x0 * n0 + x1 * n1 + x2 * n2
                wsum += w
                c0 += w * (H[h, 0] + H[g, 0] - 2.0 * m0)
                c1 += w * (H[h, 1] + H[g, 1] - 2.0 * m1)
                c2 += w * (H[h, 2] + H[g, 2] - 2.0 * m2)
            if wsum > 0.0:
                cen[f, 0] = m0 + c0 / (3.0 * wsum)
                cen[f, 1] = m1 + c1 / (3.0 * wsum)
                cen[f, 2] = m2 + c2 / (3.0 * wsum)
        else:
            el = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            n0 = e0 / el
            n1 = e1 / el
            n2 = e2 / el
        if n0 * e0 + n1 * e1 + n2 * e2 < 0.0:
            n0 = -n0
            n1 = -n1
            n2 = -n2
        nrm[f, 0] = n0
        nrm[f, 1] = n1
        nrm[f, 2] = n2
    return avec, area, cen, nrm


@njit(cache=True)
def cell_moments(P, H, src, idx, fa, fb, ptr, ring, avec, area, cen, N, zero_tol, with_moments):
    """Volume, surface, face count, first and second moments of every cell, exactly.

    With ``with_moments`` False only volumes, surfaces and face counts are computed (m1 and m2
    stay zero): what forces need, at a fraction of the cost.

    Each facet is the base of a pyramid with apex at the cell's centre (``fa`` for one side, the
    image ``fb`` for the other); pyramids are split into tetrahedra (apex, facet mean, h_t,
    h_t+1). Moments are taken about the cell's own point.

    Returns ``vol`` (N,), ``surf`` (N,), ``nfaces`` (N,), ``m1`` (N, 3) = integral of (x - r_i),
    ``m2`` (N, 3, 3) = integral of (x - r_i)(x - r_i)^T.
    """
    vol = np.zeros(N)
    surf = np.zeros(N)
    nf = np.zeros(N, dtype=np.int64)
    m1 = np.zeros((N, 3))
    m2 = np.zeros((N, 3, 3))
    F = fa.shape[0]
    for f in range(F):
        a = area[f]
        if a <= 0.0:
            continue
        s0 = ptr[f]
        L = ptr[f + 1] - s0
        mm0 = mm1 = mm2 = 0.0
        if with_moments:  # the ring's mean, for the second moments only
            mm0, mm1, mm2 = _ring_mean(H, src, ring, s0, L)
        for side in range(2):
            if side == 0:
                apex = fa[f]
                other = fb[f]
            else:
                apex = fb[f]
                other = fa[f]
            c = idx[apex]
            ax = P[apex, 0]
            ay = P[apex, 1]
            az = P[apex, 2]
            dx = P[other, 0] - ax
            dy = P[other, 1] - ay
            dz = P[other, 2] - az
            dist = np.sqrt(dx * dx + dy * dy + dz * dz)
            vp = a * dist / 6.0
            vol[c] += vp
            surf[c] += a
            if a > zero_tol:
                nf[c] += 1
            if not with_moments:
                continue
            m1[c, 0] += vp * 0.75 * (cen[f, 0] - ax)
            m1[c, 1] += vp * 0.75 * (cen[f, 1] - ay)
            m1[c, 2] += vp * 0.75 * (cen[f, 2] - az)
            # orientation: +1 when the ring's area vector points away from the apex
            o = 1.0 if (avec[f, 0] * dx + avec[f, 1] * dy + avec[f, 2] * dz) >= 0.0 else -1.0
            v10 = mm0 - ax
            v11 = mm1 - ay
            v12 = mm2 - az
            for k in range(L):
                h = src[ring[s0 + k]]
                g = src[ring[s0 + (k + 1) % L]]
                v20 = H[h, 0] - ax
                v21 = H[h, 1] - ay
                v22 = H[h, 2] - az
                v30 = H[g, 0] - ax
                v31 = H[g, 1] - ay
                v32 = H[g, 2] - az
                x0, x1, x2 = _cross(v20 - v10, v21 - v11, v22 - v12, v30 - v10, v31 - v11, v32 - v12)
                vt = o * (v10 * x0 + v11 * x1 + v12 * x2) / 6.0
                if vt == 0.0:
                    continue
                s_0 = v10 + v20 + v30
                s_1 = v11 + v21 + v31
                s_2 = v12 + v22 + v32
                w = vt / 20.0
                m2[c, 0, 0] += w * (v10 * v10 + v20 * v20 + v30 * v30 + s_0 * s_0)
                m2[c, 1, 1] += w * (v11 * v11 + v21 * v21 + v31 * v31 + s_1 * s_1)
                m2[c, 2, 2] += w * (v12 * v12 + v22 * v22 + v32 * v32 + s_2 * s_2)
                q01 = w * (v10 * v11 + v20 * v21 + v30 * v31 + s_0 * s_1)
                q02 = w * (v10 * v12 + v20 * v22 + v30 * v32 + s_0 * s_2)
                q12 = w * (v11 * v12 + v21 * v22 + v31 * v32 + s_1 * s_2)
                m2[c, 0, 1] += q01
                m2[c, 1, 0] += q01
                m2[c, 0, 2] += q02
                m2[c, 2, 0] += q02
                m2[c, 1, 2] += q12
                m2[c, 2, 1] += q12
    return vol, surf, nf, m1, m2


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
def facet_area_gradient(P, H, U, S, src, idx, ptr, ring, avec, area, zero_tol):
    """Sparse gradient of every facet area with respect to every original point.

    Chain rule through the ring's circumcentres: ``da/dh_t = (h_{t+1} - h_{t-1}) x A_hat / 2``,
    then ``dh/dp_k = U_k (p_k - h)^T`` (k = 1..3) and ``dh/dp_0 = I - sum_k dh/dp_k``. Images
    are folded onto their originals. Facets of zero area (non-differentiable) get no entries.

    Returns COO arrays ``rows`` (facet), ``cols`` (original point), ``vals`` (nnz, 3).
    """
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


@njit(cache=True)
def volume_gradient(P, idx, fa, fb, area, cen):
    """Closed-form volume gradients, four COO entries per facet.

    ``dv_i/dr_j = a_ij (r_j - c_ij) / |r_j - r_i|`` and ``dv_i/dr_i = -dv_i/dr_j`` per facet, for
    both cells of the facet (positions in one common frame).
    """
    F = fa.shape[0]
    rows = np.empty(4 * F, dtype=np.int64)
    cols = np.empty(4 * F, dtype=np.int64)
    vals = np.empty((4 * F, 3))
    for f in range(F):
        i = idx[fa[f]]
        j = idx[fb[f]]
        d = 0.0
        for x in range(3):
            d += (P[fb[f], x] - P[fa[f], x]) ** 2
        d = np.sqrt(d)
        w = area[f] / d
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
def weighted_gradient(P, H, U, S, src, idx, fa, fb, ptr, ring, avec, area, cen, zero_tol, wv, ws, wf, N):
    """Gradient (N, 3) of ``sum_i wv_i v_i + sum_i ws_i s_i + sum_f wf_f a_f``, accumulated
    straight from the geometry (no sparse matrices).

    The same chain rule as :func:`volume_gradient` and :func:`facet_area_gradient`, with each
    facet entering with ``c_f = wf_f + ws_i + ws_j``; the facet-area part first sums
    ``c_f da_f/dh`` on every Voronoi vertex h, then takes each vertex through ``dh/dp`` once.
    """
    g = np.zeros((N, 3))
    gh = np.zeros((H.shape[0], 3))
    out = np.empty((4, 3))
    F = fa.shape[0]
    for f in range(F):
        i = idx[fa[f]]
        j = idx[fb[f]]
        # volumes: dv_i/dr_j = a (r_j - c) / |r_j - r_i| = -dv_i/dr_i, and the same for v_j
        d = 0.0
        for x in range(3):
            d += (P[fb[f], x] - P[fa[f], x]) ** 2
        w = area[f] / np.sqrt(d)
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
