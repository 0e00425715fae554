"""Verification of a periodic triangulation (numba): no left-out periodic image inside a
circumsphere around an original point.

Arrays as in :mod:`hitgeom.geometry._simplex`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._grid import bin_points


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
    """Grid cell g on a periodic axis of m cells: (cell in 0 .. m-1, box shift). Every sphere the
    image check searches lies within one box of the grid, so the cases are tested first: the
    integer division they avoid is a visible part of the check's cost."""
    if 0 <= g < m:
        return g, 0
    if -m <= g < 0:
        return g + m, -1
    if m <= g < 2 * m:
        return g - m, 1
    w = g % m
    return w, (g - w) // m


@njit(cache=True)
def shell_violations(spheres, region, first, N, max_cells, presence):
    """Check that the Delaunay tetrahedra around the original points are those of the periodic set.

    ``spheres`` (:class:`._arrays.Spheres`: ``P, S, H, src, R2``) are the tetrahedra and their
    circumcentres, ``region`` (:class:`._arrays.Region`: ``X, box, nc, lo, hi``) the periodic
    set, its search grid and the padded region, ``presence`` (:class:`._arrays.Presence`:
    ``check, table, layers``) what is known of the images held.

    A tetrahedron with an original vertex is Delaunay for the infinite periodic point set when
    its circumsphere holds no periodic image that was left out of the extended set ``P`` (the
    images outside the padded region ``[lo, hi)``). Spheres inside the region pass at once; the
    others are searched on a periodic grid of the original points ``X``. The originals are the
    vertices ``first .. first + N - 1``; a tetrahedron that joins one to a vertex below ``first``
    (a Bowyer-Watson super-vertex) is a fatal violation.

    With ``presence.check`` every such sphere is searched, and a present point strictly inside it
    also counts as a (fatal) violation: the tetrahedra around the originals are then verified
    to be Delaunay for the whole periodic set, whatever built them.

    ``presence.table`` (N, (2 layers + 1)^3) bool, when not empty, says which images are in the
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
    P, S, H, src, R2 = spheres.P, spheres.S, spheres.H, spheres.src, spheres.R2
    X, box, nc, lo, hi = region.X, region.box, region.nc, region.lo, region.hi
    check_present, present, layers = presence.check, presence.table, presence.layers
    counts, order = bin_points(X, box, nc)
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
