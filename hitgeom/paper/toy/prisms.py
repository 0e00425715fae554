"""Hexagonal prisms pushed against an interface: how many facets appear (paper SM, fig. "21 cell").

Stacked right hexagonal prisms of unit hexagon area and unit height (s = 5.7224) form a
degenerate Voronoi tessellation: every prism vertex is shared by six cells, so cells of
adjacent layers that are not stacked on each other touch in single points. Pushing one cell by
epsilon breaks the degeneracy; facets open across the horizontal plane above the pushed cell's
layer (the interface). The paper counts 6 of them for a push perpendicular to the interface and 8
for a push parallel to it, towards a lateral neighbour.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ... import data
from ...geometry import tessellate

DIRECTIONS = ("perpendicular", "parallel")


def prism_perturbation(direction: str = "perpendicular", epsilon: float = 1e-2, *, reps=(4, 2, 4),
                       min_area: float = 1e-12) -> pd.DataFrame:
    """New facets across the interface when one prism is pushed by ``epsilon``.

    Parameters
    ----------
    direction : {"perpendicular", "parallel"}
        Along the prism axis, towards the interface plane above the cell's layer, or in the plane,
        towards one of the six lateral neighbours.
    epsilon : float
        Displacement, in units of l0 (the prism height is 1, its hexagon area 1).
    reps : tuple of int
        Lattice repetitions (nx, ny, nz) of the periodic stack (4 cells per (1, 1, 1)... see
        :func:`hitgeom.data.hexagonal_prisms`).
    min_area : float
        Facets smaller than this (in l0^2) count as absent; the unperturbed lattice's contacts
        are exactly zero (to ~1e-16, rounding).

    Returns
    -------
    DataFrame
        One row per new facet across the plane between the pushed cell's layer and the layer
        above: cells ``i`` (below) and ``j`` (above), ``area`` (l0^2), ``with_pushed`` (whether
        the pushed cell is one of the two). ``len()`` is the count the paper reports.
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}; got {direction!r}")
    if not 0 < epsilon < 0.2:
        raise ValueError(f"epsilon must be in (0, 0.2) l0 (a perturbation); got {epsilon}")
    pts, box = data.hexagonal_prisms(tuple(reps))
    c = int(np.argmin(np.linalg.norm(pts - box / 2, axis=1)))
    d = pts - pts[c]
    d -= box * np.round(d / box)
    if direction == "perpendicular":
        push = np.array([0.0, 0.0, 1.0])
    else:
        lateral = np.flatnonzero((np.abs(d[:, 2]) < 1e-9) & (np.linalg.norm(d, axis=1) > 1e-9))
        j = lateral[np.argmin(np.linalg.norm(d[lateral], axis=1))]
        push = d[j] / np.linalg.norm(d[j])
    before = tessellate(pts, box, zero_area_tol=0.0)
    moved = pts.copy()
    moved[c] += epsilon * push
    after = tessellate(moved, box, zero_area_tol=0.0)
    layer = np.round(d[:, 2]).astype(int)  # layers relative to the pushed cell's

    def facets(t):
        out = {}
        for (a, b), s, area in zip(t.facet_pairs, t.facet_shifts, t.facet_areas):
            out[(int(a), int(b), tuple(int(x) for x in s))] = float(area)
        return out

    old, new = facets(before), facets(after)
    rows = []
    for (a, b, s), area in new.items():
        if area < min_area or old.get((a, b, s), 0.0) >= min_area:
            continue
        la, lb = layer[a], layer[b]
        if sorted((la, lb)) != [0, 1]:
            continue
        lo, hi = (a, b) if la == 0 else (b, a)
        rows.append({"i": lo, "j": hi, "area": area, "with_pushed": c in (a, b)})
    return pd.DataFrame(rows, columns=["i", "j", "area", "with_pushed"]).sort_values("area", ignore_index=True)
