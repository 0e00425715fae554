"""Tetrahedron primitives of the geometry kernels (numba): local edge numbering, vector
helpers, circumcentres and the stand-ins of flat tetrahedra.

Every kernel of the geometry core takes contiguous float64 / int64 arrays and scalars and
returns arrays; the validating, orchestrating code lives in
:mod:`hitgeom.geometry.tessellation`.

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
def local_index(V, t, v):
    """Local index of vertex ``v`` in tetrahedron ``t`` (which has it), without branches."""
    return (V[t, 1] == v) * 1 + (V[t, 2] == v) * 2 + (V[t, 3] == v) * 3


@njit(cache=True, inline="always")
def local_edge(p, q):
    """The local edge number of the local positions ``p < q`` (numbering of ``_EDGE_A / _EDGE_B``)."""
    if p == 0:
        return q - 1
    if p == 1:
        return q + 1
    return 5


@njit(cache=True, inline="always")
def walk_ring(V, NB, t, u, v, back, ring, nr, mark, value, max_len):
    """Walk the ring of tetrahedra around the edge (u, v) through face adjacency, from ``t``.

    The walk leaves ``t`` across the face opposite its vertex ``back`` (one of the two vertices
    of ``t`` off the edge) and goes on, each step across the face opposite the vertex it came
    from, until it is back at ``t``: the cyclic order is combinatorial and exact. Each
    tetrahedron of the ring is appended to ``ring`` from position ``nr`` and has
    ``mark[tet, local edge of (u, v)]`` set to ``value``.

    Returns the new length of ``ring`` and whether the ring closed; a ring that meets a hull
    face (-1) or grows beyond ``max_len`` is open, and ``nr`` comes back unchanged.
    """
    start = nr
    cur = t
    uv = u + v
    while True:
        ring[nr] = cur
        nr += 1
        lu = local_index(V, cur, u)
        lv = local_index(V, cur, v)
        mark[cur, local_edge(min(lu, lv), max(lu, lv))] = value
        # the vertex the walk goes towards: the fourth one (the vertex sums differ by it)
        fwd = V[cur, 0] + V[cur, 1] + V[cur, 2] + V[cur, 3] - uv - back
        nxt = NB[cur, local_index(V, cur, back)]
        if nxt < 0:
            return start, False
        back = fwd
        cur = nxt
        if cur == t:
            return nr, True
        if nr - start > max_len:
            return start, False


@njit(cache=True, inline="always")
def off_edge_vertex(pu, pv):
    """The smallest local position of a tetrahedron that is neither ``pu`` nor ``pv``."""
    k = 0
    while k == pu or k == pv:
        k += 1
    return k


@njit(cache=True)
def regular_sources(D, E, K, rel_tol):
    """``src`` (K,): ``t`` for a regular tetrahedron, -1 for a flat one (``|D| <= rel_tol E^3``),
    and whether any is flat; the start of the flat tetrahedra's stand-in search."""
    src = np.empty(K, dtype=np.int64)
    any_flat = False
    for t in range(K):
        e = E[t]
        if abs(D[t]) > rel_tol * e * e * e:
            src[t] = t
        else:
            src[t] = -1
            any_flat = True
    return src, any_flat


@njit(cache=True, inline="always")
def orient4(p0, p1, p2, p3):
    """Six times the signed volume of the tetrahedron of the points (3-tuples) p0 .. p3."""
    a0, a1, a2 = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    b0, b1, b2 = p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]
    c0, c1, c2 = p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]
    x0, x1, x2 = _cross(b0, b1, b2, c0, c1, c2)
    return a0 * x0 + a1 * x1 + a2 * x2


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
    src, changed = regular_sources(D, E, K, rel_tol)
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
