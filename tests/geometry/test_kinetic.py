"""The kinetic triangulation gives, step after step, the tessellation of a fresh build."""

from pathlib import Path

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate
from hitgeom.geometry.kinetic import KineticTriangulation
from hitgeom.sim import SimParams, dynamics_generator, energy_of, initial_state, step


def _compare(kt, positions, box, types, s0=5.5, sigma=1.0, ftol=1e-11):
    """The kinetic tessellation of ``positions`` against a fresh build; returns the largest force
    difference over the largest force."""
    a = kt.tessellate(positions, gradients=True)
    b = tessellate(positions, box, gradients=True)
    np.testing.assert_allclose(a.volumes, b.volumes, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(a.areas, b.areas, rtol=1e-11, atol=1e-13)
    np.testing.assert_array_equal(a.n_faces, b.n_faces)
    _, wa = energy_of(a, types, s0=s0, sigma=sigma)
    _, wb = energy_of(b, types, s0=s0, sigma=sigma)
    fa, fb = -a.gradient(*wa), -b.gradient(*wb)
    rel = np.abs(fa - fb).max() / np.abs(fb).max()
    assert rel <= ftol
    return rel


@pytest.mark.parametrize("s0,sigma,initial", [(5.5, 1.0, "bilayer"), (5.2, 0.0, "random"), (5.6, 2.0, "bilayer")])
def test_dynamics_matches_fresh_builds_every_step(s0, sigma, initial):
    """Fluid and solid, with and without tension: 150 steps of the model's dynamics, each
    tessellation compared with a fresh build (forces to 1e-11 of the largest)."""
    p = SimParams(n=96, s0=s0, sigma=sigma, initial=initial, seed=3)
    s = initial_state(p, seed=p.seed)
    rd = dynamics_generator(p.seed)
    types, box = s.types, s.box
    for _ in range(50):  # past the initial transient
        s, _ = step(s, p, rd)
    kt = KineticTriangulation(box)
    for _ in range(150):
        _compare(kt, s.positions, box, types, s0, sigma)
        s, _ = step(s, p, rd, kt)
    c = kt.counters
    assert c["flips"] > 0
    # flips and local re-triangulations do the work: a full rebuild on at most 3 % of steps
    # (the first build included; measured 1-2 of 150)
    assert c["full_rebuilds"] <= 0.03 * c["steps"]


@pytest.mark.slow
@pytest.mark.parametrize("s0,sigma", [(5.5, 1.0), (5.3, 0.3)])
def test_long_runs_match_fresh_builds_every_step(s0, sigma):
    """600 steps of a bilayer at N = 216 (fluid with strong tension; near-solid with weak), each
    step's tessellation and forces compared with a fresh build; the repairs (flips and local
    re-triangulations) carry the run, full rebuilds stay rare.

    Near-degenerate facets make forces ill-conditioned: two fresh builds of the same points in
    another order differ by up to 5e-12 of the largest force here (median 3e-13), and the
    kinetic tessellation by up to 1.3e-11 (median 3e-13). A wrong triangulation would differ at
    the percent level."""
    p = SimParams(n=216, s0=s0, sigma=sigma, initial="bilayer", seed=11)
    s = initial_state(p, seed=p.seed)
    rd = dynamics_generator(p.seed)
    types, box = s.types, s.box
    kt = KineticTriangulation(box)
    for _ in range(100):  # past the initial transient
        s, _ = step(s, p, rd, kt)
    kt = KineticTriangulation(box)
    rel = []
    for _ in range(600):
        rel.append(_compare(kt, s.positions, box, types, s0, sigma, ftol=5e-11))
        s, _ = step(s, p, rd, kt)
    assert np.median(rel) <= 1e-12
    assert kt.counters["full_rebuilds"] <= 0.03 * kt.counters["steps"]


@pytest.mark.slow
def test_steady_state_of_a_tense_bilayer_matches_fresh_builds():
    """The steady state of a bilayer at sigma = 1 (1500 steps in: a registered interface whose
    images make flat slivers on the hull of the image shell, which turn inside out step after
    step) is carried by unfolding flips, Delaunay flips and local re-triangulations that include
    tetrahedra on the super-vertices: 300 steps, each compared with a fresh build, with full
    rebuilds only where the points drifted beyond the image padding."""
    p = SimParams(n=216, s0=5.5, sigma=1.0, initial="bilayer", seed=1)
    s = initial_state(p, seed=p.seed)
    rd = dynamics_generator(p.seed)
    types, box = s.types, s.box
    kt = KineticTriangulation(box)
    for _ in range(1500):
        s, _ = step(s, p, rd, kt)
    kt = KineticTriangulation(box)
    for _ in range(300):
        _compare(kt, s.positions, box, types, ftol=5e-11)
        s, _ = step(s, p, rd, kt)
    c = kt.counters
    # measured: 5394 inverted slivers unfolded by one flip in 300 steps, 110 local
    # re-triangulations for the rest (299 before slivers were unfolded): both paths are taken
    assert c["unfolded"] >= 3000
    assert c["local_rebuilds"] >= 30
    assert set(kt.reasons) <= {"drift"}, kt.reasons
    assert c["full_rebuilds"] <= 1 + 0.02 * c["steps"]


def _single_moves(n_moves=20):
    """A fresh engine per move of one point by a quarter spacing (within the drift limit),
    each result compared with a fresh build; returns the summed counters of the repairs."""
    points, box = data.random_points(200, seed=2)
    rng = np.random.default_rng(1)
    types = np.arange(200) % 2
    total = {"local_rebuilds": 0, "unfolded": 0, "full_rebuilds": 0}
    for _ in range(n_moves):
        kt = KineticTriangulation(box)
        kt.tessellate(points)
        q = points.copy()
        d = rng.normal(size=3)
        q[rng.integers(200)] += 0.25 * d / np.linalg.norm(d)
        _compare(kt, np.mod(q, box), box, types)
        for k in total:
            total[k] += kt.counters[k]
    total["full_rebuilds"] -= n_moves  # each engine's first build is not a repair
    return total


def test_local_retriangulation_mends_what_flips_cannot():
    """One point moved by a quarter spacing turns tetrahedra inside out: where no single flip
    mends them, the damaged region is re-triangulated locally (no full rebuild), and the result
    is that of a fresh build."""
    c = _single_moves()
    # measured 5 of 20 moves (10 before inverted slivers were unfolded by single flips; the
    # others are mended by flips alone)
    assert c["local_rebuilds"] >= 3
    # measured 0 (1 before the unfolding flips: a region that reaches the outer faces of the
    # super-tetrahedron); the result is exact either way (compared above)
    assert c["full_rebuilds"] <= 2


def test_inverted_tetrahedra_are_unfolded_by_single_flips():
    """Most tetrahedra such moves turn inside out are mended by one 2-3 or 3-2 flip whose new
    tetrahedra are all positive (no local re-triangulation), and the result is that of a fresh
    build."""
    c = _single_moves()
    assert c["unfolded"] >= 20  # measured 33 in 20 moves, against 5 local re-triangulations
    assert c["unfolded"] > 3 * c["local_rebuilds"]


def test_flips_never_tie_the_adjacency_in_a_knot():
    """A moved state (N = 512, s0 = 5.3, sigma = 4.0) where Delaunay flips fold a twin onto an
    inverted sliver and a 3-2 flip next to it used to corrupt the neighbour links (and read out
    of bounds, which corrupted the heap of calibration workers): flips whose outer neighbours are
    not distinct are not made, and the repaired arrays stay a consistent triangulation."""
    from hitgeom.geometry import _flips as FL

    d = np.load(Path(__file__).parents[1] / "data" / "twin_state_512.npz")
    V = d["V"]
    n_tets = len(d["S"])
    S = np.full((int(d["cap"]), 4), -1, dtype=np.int64)
    NB = np.full((int(d["cap"]), 4), -1, dtype=np.int64)
    S[:n_tets], NB[:n_tets] = d["S"], d["NB"]
    C = np.zeros((len(S), 3))
    R2 = np.zeros(len(S))
    status, n_tets, flips, unfolded, damaged = FL.repair(V, S, NB, C, R2, n_tets, int(d["max_flips"]),
                                                         np.empty(0, dtype=np.int64))
    assert flips > 1000 and unfolded > 10  # measured 1520 flips, 80 inverted slivers unfolded
    assert len(damaged) > 0  # what no flip may mend is left to the local re-triangulation
    assert S[:n_tets].min() >= 0 and S[:n_tets].max() < len(V)
    for t in range(n_tets):
        for k in range(4):
            n = NB[t, k]
            if n < 0:
                continue
            face = set(S[t]) - {S[t, k]}
            assert 0 <= n < n_tets and face <= set(S[n]) and t in NB[n], (t, k, S[t], n, S[n])


def test_from_a_lattice_and_with_large_moves():
    """A jittered BCC solid (near-degenerate) and moves of a quarter spacing: the engine falls
    back to rebuilds where it must and stays exact."""
    points, box = data.bcc(3)
    rng = np.random.default_rng(0)
    types = np.arange(len(points)) % 2
    kt = KineticTriangulation(box)
    x = points + rng.normal(scale=1e-3, size=points.shape)
    for k in range(30):
        _compare(kt, np.mod(x, box), box, types, s0=5.31, sigma=3.0)
        x = x + rng.normal(scale=0.002 if k < 20 else 0.25, size=x.shape)


def test_simulation_with_kinetic_engine_resumes_bit_for_bit(tmp_path):
    from hitgeom.sim import Simulation

    p = SimParams(n=48, s0=5.5, sigma=1.0, steps=30, log_every=10, trajectory_every=0, checkpoint_every=10,
                  seed=4, kinetic=True)
    Simulation(p, tmp_path / "a", progress=False).run()
    sim = Simulation(p, tmp_path / "b", progress=False)
    sim.run(until=20)
    Simulation(None, tmp_path / "b", resume=True, progress=False).run()
    a = np.load(tmp_path / "a" / "checkpoint.npz")["positions"]
    b = np.load(tmp_path / "b" / "checkpoint.npz")["positions"]
    np.testing.assert_array_equal(a, b)
    # and the same physics as without it, to rounding over 30 steps
    Simulation(p.replace(kinetic=False), tmp_path / "c", progress=False).run()
    c = np.load(tmp_path / "c" / "checkpoint.npz")["positions"]
    np.testing.assert_allclose(a, c, atol=1e-9)


def test_repeated_failures_back_off_to_fresh_builds_and_stay_exact():
    """Moves past the drift limit fail every repair: after k failures in a row the engine
    rebuilds 2^(k-1) - 1 steps without trying (counted as skipped), the geometry stays that of
    a fresh build, and reset() clears the back-off."""
    from hitgeom.geometry import kinetic

    p, box = data.random_points(64, seed=5)
    types = np.arange(64) % 2
    kt = KineticTriangulation(box)
    rng = np.random.default_rng(0)
    kt.tessellate(p)
    for _ in range(12):
        p = p + rng.normal(scale=0.6, size=p.shape)  # beyond DRIFT_LIMIT spacings in a few steps
        _compare(kt, p, box, types)
    tried = kt.reasons.get("drift", 0)
    assert kt.reasons.get("skipped", 0) > 0
    assert tried + kt.reasons["skipped"] == 12  # every step rebuilt; most without a try
    assert tried < 12
    assert kt.counters["full_rebuilds"] == 13
    kt.reset()
    assert kt._skip == 0 and kt._streak == 0
    kt.tessellate(p)
    _compare(kt, p + 1e-4, box, types)  # a small move is repaired again at once
    assert kt.reasons.get("skipped") == 12 - tried
    assert kinetic.MAX_BACKOFF >= 1


def test_a_kept_tessellation_is_not_changed_by_later_steps():
    """The engine moves its points in place; a tessellation it returned earlier keeps its own
    (its lazily computed centroids are those of its own points)."""
    p, box = data.random_points(64, seed=7)
    kt = KineticTriangulation(box)
    first = kt.tessellate(p)
    frozen = first.points.copy()
    kt.tessellate(np.mod(p + 0.01, box))
    np.testing.assert_array_equal(first.points, frozen)
    np.testing.assert_allclose(first.centroids % box, tessellate(p, box).centroids % box, atol=1e-12)


def test_points_are_in_the_engines_drifted_frame_as_documented():
    """A fresh build's points are wrapped into [0, L); a repaired kinetic tessellation's are the
    engine's frame: periodic images of the points passed in, within the drift limit of the box,
    and the frame that facet shifts and facet centroids refer to."""
    from hitgeom.geometry import kinetic, wrap

    p, box = data.random_points(64, seed=3)
    fresh = tessellate(p, box)
    assert ((fresh.points >= 0) & (fresh.points < box)).all()
    kt = KineticTriangulation(box)
    kt.tessellate(p)
    moved = wrap(p - 0.05, box)  # a small move that takes the cells near 0 across the boundary
    t = kt.tessellate(moved)
    assert kt.counters["full_rebuilds"] == 1  # repaired, so in the drifted frame
    assert (t.points < 0).any()
    d = t.points - moved
    np.testing.assert_allclose(d - box * np.round(d / box), 0.0, atol=1e-12)
    reach = kinetic.DRIFT_LIMIT * t.spacing
    assert ((t.points >= -reach) & (t.points < box + reach)).all()
    # the facet relations hold in that frame: each facet's centroid lies on the bisector plane
    # of points[i] and the image points[j] + box * shift
    i, j = t.facet_pairs[:, 0], t.facet_pairs[:, 1]
    rj = t.points[j] + box * t.facet_shifts
    e = rj - t.points[i]
    along = np.einsum("ij,ij->i", t.facet_centroids - 0.5 * (t.points[i] + rj), e)
    assert np.abs(along[~t.facet_zero_area]).max() < 1e-10
    np.testing.assert_allclose(t.volumes, tessellate(moved, box).volumes, rtol=1e-11, atol=1e-13)
