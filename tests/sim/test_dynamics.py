"""Self-propelled dynamics: free particles against the exact MSD, polarity decorrelation."""

import numpy as np
import pytest

from hitgeom.sim import SimParams, State, rotate_polarity, step
from hitgeom.sim.dynamics import random_unit_vectors


def _free_run(n, steps, dt=0.01, seed=0):
    p = SimParams(n=n, interactions=False, dt=dt, steps=steps)
    rng = np.random.default_rng(seed)
    box = np.full(3, n ** (1 / 3))
    s = State(positions=rng.uniform(0, 1, (n, 3)) * box, images=np.zeros((n, 3), dtype=np.int64),
              polarity=random_unit_vectors(n, rng), types=np.zeros(n, dtype=np.int64), box=box)
    r0, n0 = s.unwrapped.copy(), s.polarity.copy()
    msd, corr, times = [], [], []
    for k in range(steps):
        s, _ = step(s, p, rng)
        if (k + 1) % 10 == 0:
            d = s.unwrapped - r0
            msd.append(np.mean(np.sum(d * d, axis=1)))
            corr.append(np.mean(np.sum(s.polarity * n0, axis=1)))
            times.append(s.time)
    return p, np.array(times), np.array(msd), np.array(corr)


def test_free_self_propelled_msd():
    """MSD = (v0^2 / D_r) [t - (1 - exp(-2 D_r t)) / (2 D_r)] within 3 %."""
    p, t, msd, _ = _free_run(4000, 300)
    exact = p.v0**2 / p.Dr * (t - (1 - np.exp(-2 * p.Dr * t)) / (2 * p.Dr))
    sel = t >= 0.1
    assert np.all(np.abs(msd[sel] / exact[sel] - 1) < 0.03)


def _decorrelation_rate(update, n=20000, steps=50, dt=0.01, Dr=1.0, seed=3):
    rng = np.random.default_rng(seed)
    pol = random_unit_vectors(n, rng)
    n0 = pol.copy()
    t, c = [], []
    for k in range(steps):
        pol = update(pol, rng.normal(size=pol.shape) * np.sqrt(2 * Dr * dt))
        t.append((k + 1) * dt)
        c.append(np.mean(np.sum(pol * n0, axis=1)))
    return -np.polyfit(np.array(t), np.log(np.array(c)), 1)[0]


def test_polarity_decorrelates_at_two_Dr():
    """<n(t).n(0)> = exp(-2 D_r t) at dt = 0.01 (fit over t <= 0.5, 20000 polarities)."""
    assert _decorrelation_rate(rotate_polarity) == pytest.approx(2.0, rel=0.02)

    def naive(pol, noise):  # "add noise, renormalise": the update the exact rotation replaces
        pol = pol + noise - np.sum(noise * pol, axis=1)[:, None] * pol
        return pol / np.linalg.norm(pol, axis=1, keepdims=True)

    # the test tells them apart: the naive update decays ~5 % too slowly
    assert _decorrelation_rate(naive) < 0.96 * 2.0


def test_rotation_stays_on_the_sphere_and_is_exact():
    rng = np.random.default_rng(1)
    n = random_unit_vectors(1000, rng)
    noise = rng.normal(size=(1000, 3)) * 0.3
    out = rotate_polarity(n, noise)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-14)
    # the rotation angle is the length of the tangential noise
    w = noise - np.sum(noise * n, axis=1)[:, None] * n
    np.testing.assert_allclose(np.arccos(np.clip(np.sum(out * n, axis=1), -1, 1)),
                               np.linalg.norm(w, axis=1), atol=1e-7)


def test_step_is_a_pure_function():
    p = SimParams(n=32, s0=5.5, sigma=1.0)
    rng = np.random.default_rng(0)
    box = np.full(3, 32 ** (1 / 3))
    s = State(positions=rng.uniform(0, 1, (32, 3)) * box, images=np.zeros((32, 3), dtype=np.int64),
              polarity=random_unit_vectors(32, rng), types=np.arange(32) % 2, box=box)
    a, _ = step(s, p, np.random.default_rng(5))
    b, _ = step(s, p, np.random.default_rng(5))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.polarity, b.polarity)
    assert a.step == 1 and s.step == 0
