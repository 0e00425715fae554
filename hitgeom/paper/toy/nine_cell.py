"""The supplement's 2D nine-cell calculation: a cell beside a tension cable pushed along it.

Nine cells on a unit square lattice fill the box [0, 3]^2 (Voronoi cells clipped to the box, so
every cell is a unit square with perimeter 4); the top row is of the other type, so the three
edges between the top and the middle row carry the tension gamma0. The 2D energy is

    E = sum_i [ k_A (a_i - 1)^2 + (p_i - 4)^2 ] + gamma0 * (heterotypic edge length),

E = 3 gamma0 in the ground state. Displacing the centre cell by epsilon along the cable, the
paper's leading-order result (SM eq. S5) is

    E_f = 3 gamma0 + gamma0 (sqrt 2 - 1) eps + (3 k_A / 2 + 22 - 14 sqrt 2
          + gamma0 (20 sqrt 2 - 8) / (32 sqrt 2)) eps^2,

a cusp: the energy rises linearly in |eps|. :func:`nine_cell_energy` computes E exactly (half-plane
clipping of the box by the perpendicular bisectors), so both coefficients can be checked.
"""

from __future__ import annotations

import math

import numpy as np

SQRT2 = math.sqrt(2.0)


def _clip(poly, labels, a, b, c, label):
    """Clip polygon (vertices, edge labels) by the half-plane a x + b y <= c; the new edge along
    the line gets ``label``. Edge k runs from vertex k to vertex k+1 and carries labels[k]."""
    out, out_labels = [], []
    n = len(poly)
    for k in range(n):
        p, q = poly[k], poly[(k + 1) % n]
        fp, fq = a * p[0] + b * p[1] - c, a * q[0] + b * q[1] - c
        if fp <= 0:
            out.append(p)
            if fq <= 0:
                out_labels.append(labels[k])
            else:  # leaving: cut point, then the new boundary edge starts there
                t = fp / (fp - fq)
                out_labels.append(labels[k])
                out.append(p + t * (q - p))
                out_labels.append(label)
        elif fq <= 0:  # entering
            t = fp / (fp - fq)
            out.append(p + t * (q - p))
            out_labels.append(labels[k])
    return out, out_labels


def voronoi_cells_in_box(points, size: float):
    """Voronoi cells of 2D ``points`` clipped to [0, size]^2: a list of (vertices, edge labels),
    label j for the edge shared with point j, -1 for the box."""
    pts = np.asarray(points, float)
    cells = []
    for i, p in enumerate(pts):
        poly = [np.array(v, float) for v in ((0, 0), (size, 0), (size, size), (0, size))]
        labels = [-1, -1, -1, -1]
        for j, q in enumerate(pts):
            if j == i:
                continue
            n = q - p
            poly, labels = _clip(poly, labels, n[0], n[1], 0.5 * (q @ q - p @ p), j)
        cells.append((np.array(poly), labels))
    return cells


def _measure(cells):
    areas, perims, shared = [], [], {}
    for i, (poly, labels) in enumerate(cells):
        x, y = poly[:, 0], poly[:, 1]
        areas.append(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        seg = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
        perims.append(seg.sum())
        for length, j in zip(seg, labels):
            if j >= 0:
                shared[(min(i, j), max(i, j))] = shared.get((min(i, j), max(i, j)), 0.0) + 0.5 * length
    return np.array(areas), np.array(perims), shared


def nine_cell_energy(epsilon: float, gamma0: float, *, kA: float = 1.0, direction: str = "parallel") -> dict:
    """Energy of the nine-cell system with the centre cell displaced by ``epsilon``.

    Parameters
    ----------
    epsilon : float
        Displacement of the centre cell (lattice units).
    gamma0 : float
        Tension of the heterotypic edges (between the top row and the middle row).
    kA : float
        Area stiffness (a0 = 1, p0 = 4).
    direction : {"parallel", "perpendicular"}
        Along the cable (x) or towards it (y).

    Returns
    -------
    dict
        ``energy``, ``heterotypic_length``, ``shape_energy`` (area and perimeter terms).
    """
    if direction not in ("parallel", "perpendicular"):
        raise ValueError(f"direction must be 'parallel' or 'perpendicular'; got {direction!r}")
    if not abs(epsilon) < 0.5:
        raise ValueError(f"|epsilon| must be below 0.5 (half a lattice spacing); got {epsilon}")
    xs, ys = np.meshgrid([0.5, 1.5, 2.5], [0.5, 1.5, 2.5])
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    types = (pts[:, 1] > 2.0).astype(int)  # top row
    centre = 4
    pts[centre] += (epsilon, 0.0) if direction == "parallel" else (0.0, epsilon)
    areas, perims, shared = _measure(voronoi_cells_in_box(pts, 3.0))
    het = sum(length for (i, j), length in shared.items() if types[i] != types[j])
    shape = float(np.sum(kA * (areas - 1.0) ** 2 + (perims - 4.0) ** 2))
    return {"energy": shape + gamma0 * het, "heterotypic_length": float(het), "shape_energy": shape}


def paper_expansion(epsilon, gamma0: float, *, kA: float = 1.0):
    """The paper's leading-order energy (SM eq. S5) for a displacement along the cable."""
    e = np.asarray(epsilon, float)
    quad = 1.5 * kA + (22.0 - 14.0 * SQRT2 + gamma0 * (20.0 * SQRT2 - 8.0) / (32.0 * SQRT2))
    return 3.0 * gamma0 + gamma0 * (SQRT2 - 1.0) * e + quad * e**2
