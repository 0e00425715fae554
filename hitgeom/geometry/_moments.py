"""Facet areas, centroids and normals, and cell volumes, surfaces and moments (numba).

The facets are the rings of :mod:`._rings` (``fa``, ``fb``, ``ptr``, ``ring``); ``H`` are the
circumcentres and ``src`` the tetrahedron whose circumcentre each one uses (:mod:`._simplex`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._simplex import _cross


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


@njit(cache=True, inline="always")
def _fan_triangle(H, src, ring, s0, L, k, m0, m1, m2):
    """The k-th triangle of the fan of ring ``ring[s0:s0 + L]`` about the point m: its Voronoi
    vertices h, g (consecutive, the last one closing on the first) and ``(h - m) x (g - m)``."""
    h = src[ring[s0 + k]]
    g = src[ring[s0 + k + 1]] if k + 1 < L else src[ring[s0]]
    x0, x1, x2 = _cross(H[h, 0] - m0, H[h, 1] - m1, H[h, 2] - m2, H[g, 0] - m0, H[g, 1] - m1, H[g, 2] - m2)
    return h, g, x0, x1, x2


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
        for k in range(L):
            h, g, x0, x1, x2 = _fan_triangle(H, src, ring, s0, L, k, m0, m1, m2)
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
            for k in range(L):
                h, g, x0, x1, x2 = _fan_triangle(H, src, ring, s0, L, k, m0, m1, m2)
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
def cell_moments(mesh, facets, N, zero_tol, with_moments):
    """Volume, surface, face count, first and second moments of every cell, exactly.

    With ``with_moments`` False only volumes, surfaces and face counts are computed (m1 and m2
    stay zero): what forces need, at a fraction of the cost.

    Each facet is the base of a pyramid with apex at the cell's centre (``fa`` for one side, the
    image ``fb`` for the other); pyramids are split into tetrahedra (apex, facet mean, h_t,
    h_t+1). Moments are taken about the cell's own point.

    Returns ``vol`` (N,), ``surf`` (N,), ``nfaces`` (N,), ``m1`` (N, 3) = integral of (x - r_i),
    ``m2`` (N, 3, 3) = integral of (x - r_i)(x - r_i)^T. ``mesh`` and ``facets`` as in
    :mod:`._arrays`.
    """
    P, H, src, idx = mesh.P, mesh.H, mesh.src, mesh.idx
    fa, fb, ptr, ring, avec, area, cen = facets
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


def centroids_and_gyration(points, mesh, facets, n_cells: int, zero_tol: float):
    """Cell centroids (in the periodic image of each cell's point) and gyration tensors about
    them per unit volume (length^2), from :func:`cell_moments` (what ``Tessellation`` and
    ``PeriodicVoronoi`` compute on first use)."""
    vol, _, _, m1, m2 = cell_moments(mesh, facets, n_cells, zero_tol, True)
    c = m1 / vol[:, None]
    return points + c, m2 / vol[:, None, None] - c[:, :, None] * c[:, None, :]

