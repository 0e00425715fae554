"""Shared helpers for the geometry tests."""

import numpy as np


def facet_dict(t):
    """{(i, j, shift): area} for one tessellation (pairs may repeat with other shifts)."""
    return {
        (int(i), int(j), tuple(int(v) for v in s)): float(a)
        for (i, j), s, a in zip(t.facet_pairs, t.facet_shifts, t.facet_areas)
    }


def pair_areas(pairs, areas, n):
    """Summed facet area per unordered cell pair, as a dense (n, n) array."""
    out = np.zeros((n, n))
    np.add.at(out, (pairs[:, 0], pairs[:, 1]), areas)
    return out + out.T - np.diag(np.diag(out))
