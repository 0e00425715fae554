"""Shared helpers for the geometry tests."""


def facet_dict(t):
    """{(i, j, shift): area} for one tessellation (pairs may repeat with other shifts)."""
    return {
        (int(i), int(j), tuple(int(v) for v in s)): float(a)
        for (i, j), s, a in zip(t.facet_pairs, t.facet_shifts, t.facet_areas)
    }
