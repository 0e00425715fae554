"""Tissue-scale behaviour: tension sorts a mixed tissue and keeps a bilayer's interfaces flat."""

import numpy as np
import pytest

from hitgeom.sim import SimParams, demixing, dynamics_generator, heterotypic, initial_state, step


def _run(params, steps):
    s = initial_state(params, seed=params.seed)
    rd = dynamics_generator(params.seed)
    types, box = s.types, s.box
    for _ in range(steps):
        s, info = step(s, params, rd)
    t = info.tessellation
    het = heterotypic(t, types)
    a = t.facet_areas[het]
    flatness = float((np.abs(t.facet_normals[het, 2]) * a).sum() / a.sum())
    return float(demixing(t, types).mean()), flatness, float(a.sum()), box


@pytest.mark.slow
def test_tension_sorts_a_mixed_tissue():
    """N = 128, s0 = 5.5: with sigma = 1 the demixing parameter rises from ~0 to > 0.3 in
    400 steps (measured 0.38); without tension it stays near 0."""
    p = SimParams(n=128, s0=5.5, sigma=1.0, initial="random", seed=1)
    dp, _, _, _ = _run(p, 400)
    dp0, _, _, _ = _run(p.replace(sigma=0.0), 400)
    assert dp > 0.3
    assert abs(dp0) < 0.15


@pytest.mark.slow
def test_bilayer_keeps_two_flat_interfaces():
    """A bilayer under tension flattens its two interfaces: the heterotypic facets turn to face
    z (area-weighted |n_z| -> 0.95, measured) and their area approaches the two planes' 2 L^2.
    Without tension they stay rough (|n_z| ~ 0.62)."""
    p = SimParams(n=128, s0=5.5, sigma=1.0, initial="bilayer", seed=1)
    dp, flat, area, box = _run(p, 500)
    _, flat0, _, _ = _run(p.replace(sigma=0.0), 500)
    assert dp > 0.4
    assert flat > 0.9
    assert area == pytest.approx(2 * box[0] * box[1], rel=0.1)
    assert flat0 < 0.75
