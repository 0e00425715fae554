"""The periodic triangulation of the originals (no image shell): its structure, its Voronoi
tessellation against a fresh build's, and its flip repair after the points move."""

from pathlib import Path

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import _periodic_flips as PF
from hitgeom.geometry import periodic, tessellate
from hitgeom.geometry.periodic import PeriodicEngine, PeriodicTriangulation
from hitgeom.sim import SimParams, dynamics_generator, energy_of, initial_state, step

from .helpers import facet_dict

DATA = Path(__file__).resolve().parents[1] / "data"
CLEAN = {"n_negative": 0, "n_asymmetric": 0, "n_mismatched": 0, "n_bad_offsets": 0, "n_bad_edge_table": 0,
         "euler": 0, "n_sphere_violations": 0}


def _assert_clean(report, n):
    for key, value in CLEAN.items():
        assert report[key] == value, (key, report)
    assert report["n_vertices"] == n
    assert report["n_faces"] == 2 * report["n_tets"]  # every face glued to exactly one other
    assert report["n_edges"] == n + report["n_tets"]  # V - E + F - T = 0 with F = 2 T


def _assert_same_tessellation(v, t, *, types=None, ftol=1e-11):
    """The periodic Voronoi ``v`` against the Tessellation ``t`` of the same points, in the same
    frame: cells to 1e-12, every facet (pair, shift) with its area, forces of the model."""
    np.testing.assert_allclose(v.volumes, t.volumes, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v.areas, t.areas, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(v.n_faces, t.n_faces)
    a, b = facet_dict(v), facet_dict(t)
    assert a.keys() == b.keys()
    assert max(abs(a[k] - b[k]) for k in a) <= 1e-12
    if types is None:
        types = np.arange(t.n_cells) % 2
    _, wa = energy_of(v, types, s0=5.5, sigma=1.0)
    _, wb = energy_of(t, types, s0=5.5, sigma=1.0)
    fa, fb = v.gradient(*wa), t.gradient(*wb)
    assert np.abs(fa - fb).max() <= ftol * np.abs(fb).max()


@pytest.mark.parametrize("n", [64, 512, 4096])
def test_structure_of_random_points(n):
    """One tetrahedron per periodic class: positive, glued symmetrically with consistent
    offsets, the Euler characteristic of the 3-torus, about 6.77 N tetrahedra (the Poisson mean),
    every circumsphere empty over the whole periodic set."""
    p, box = data.random_points(n, seed=n)
    pt = PeriodicTriangulation.from_points(p, box)
    assert pt is not None
    report = pt.check()
    _assert_clean(report, n)
    assert 6.3 * n <= pt.n_tets <= 7.2 * n
    # canonical offsets: the vertex of smallest index sits at offset 0
    first = np.argmin(pt.vertices, axis=1)
    assert not pt.offsets[np.arange(pt.n_tets), first].any()
    # every tetrahedron once: no two rows of the same periodic class
    keys = pt.canonical_keys()
    assert np.unique(keys, axis=0).shape[0] == pt.n_tets
    # and the extended set's Delaunay tetrahedra, less the images: a fresh build with Qhull
    # gives the same classes
    q = PeriodicTriangulation.from_points(p, box, method="qhull")
    np.testing.assert_array_equal(q.canonical_keys(), keys)


@pytest.mark.parametrize("n", [64, 512, 4096])
def test_voronoi_equals_tessellate(n):
    p, box = data.random_points(n, seed=7 * n)
    pt = PeriodicTriangulation.from_points(p, box)
    v, t = pt.voronoi(), tessellate(p, box)
    _assert_same_tessellation(v, t)
    assert abs(v.volumes.sum() - np.prod(box)) <= 1e-9 * np.prod(box)
    if n == 512:
        np.testing.assert_allclose(v.centroids, t.centroids, rtol=0, atol=1e-12)
        np.testing.assert_allclose(v.gyration_tensors, t.gyration_tensors, rtol=0, atol=1e-12)
        np.testing.assert_allclose(v.facet_normals[np.argsort(v.facet_areas)][-100:],
                                   t.facet_normals[np.argsort(t.facet_areas)][-100:], rtol=0, atol=1e-9)


@pytest.mark.parametrize("case", ["random", "anisotropic", "bilayer", "slab"])
def test_insertion_build_equals_the_extended_set_build(case):
    """Bowyer-Watson on the periodic structure (PeriodicTriangulation.by_insertion, what
    from_points uses from INSERT_MIN points on) gives the same periodic tetrahedra as the build
    through the extended set, on random points, a 2:1:1 box, the simulator's bilayer and points
    crowded into a slab (cavities along the dense layer)."""
    rng = np.random.default_rng(11)
    if case == "random":
        p, box = data.random_points(700, seed=5)
    elif case == "anisotropic":
        box = np.array([12.0, 6.0, 5.0])
        p = rng.uniform(0, 1, (360, 3)) * box
    elif case == "bilayer":
        s = initial_state(SimParams(n=512, s0=5.5, sigma=1.0, initial="bilayer", seed=2), seed=2)
        p, box = s.positions, s.box
    else:
        box = np.array([8.0, 8.0, 8.0])
        p = rng.uniform(0, 1, (400, 3)) * box
        p[:250, 2] = 3.0 + 0.4 * rng.uniform(0, 1, 250)
    box = np.asarray(box, dtype=float) * np.ones(3)
    x = np.ascontiguousarray(p, dtype=float)
    a = PeriodicTriangulation.by_insertion(x, box)
    assert a is not None
    _assert_clean(a.check(), len(x))
    b = PeriodicTriangulation.from_triangulation(periodic.triangulate(x, box, "auto"), x, box)
    np.testing.assert_array_equal(a.canonical_keys(), b.canonical_keys())
    assert a.counters["flips"] == 0  # the closing sweep found nothing to flip
    _assert_same_tessellation(a.voronoi(), tessellate(x, box))


def test_insertion_build_on_near_lattices_is_exact_or_declines():
    """Perturbed BCC and FCC lattices (cospherical to 1e-12 .. 1e-6 of a spacing): the build by
    insertion either gives a clean Delaunay triangulation or None, and from_points then builds
    through the extended set; exact lattices of 128 and more points decline."""
    rng = np.random.default_rng(2)
    built = declined = 0
    for lattice in (data.bcc(5), data.fcc(4)):
        p, box = lattice
        box = np.asarray(box, dtype=float) * np.ones(3)
        assert PeriodicTriangulation.by_insertion(np.ascontiguousarray(p, dtype=float), box) is None
        for eps in (1e-12, 1e-9, 1e-6):
            x = np.ascontiguousarray(periodic.wrap(p + eps * rng.standard_normal(p.shape), box))
            a = PeriodicTriangulation.by_insertion(x, box)
            if a is None:
                declined += 1
                a = PeriodicTriangulation.from_points(x, box)
                if a is None:
                    continue
            else:
                built += 1
            _assert_clean(a.check(), len(x))
            np.testing.assert_allclose(a.voronoi().volumes, tessellate(x, box).volumes, atol=1e-9)
    assert built >= 3


def test_bilayer_state_and_anisotropic_box():
    """The simulator's initial bilayer, and random points in a 2:1:1 box."""
    s = initial_state(SimParams(n=512, s0=5.5, sigma=1.0, initial="bilayer", seed=1), seed=1)
    pt = PeriodicTriangulation.from_points(s.positions, s.box)
    _assert_clean(pt.check(), 512)
    _assert_same_tessellation(pt.voronoi(), tessellate(s.positions, s.box), types=s.types)
    rng = np.random.default_rng(3)
    box = np.array([10.0, 5.0, 5.0])
    p = rng.uniform(0, 1, (250, 3)) * box
    pt = PeriodicTriangulation.from_points(p, box)
    _assert_clean(pt.check(), 250)
    _assert_same_tessellation(pt.voronoi(), tessellate(p, box))


def test_small_and_degenerate_boxes_fall_back_or_are_exact():
    """Where a point meets its own image in one tetrahedron (tiny boxes) or Qhull's
    triangulation of cospherical clusters differs between translates (FCC), there is no
    periodic triangulation of the originals: None, the image-shell engines' case. Where one is
    built, even at N = 8, it is exact."""
    assert PeriodicTriangulation.from_points(*data.random_points(4, seed=0)) is None
    assert PeriodicTriangulation.from_points(*data.fcc(3)) is None
    built = 0
    for seed in range(12):
        p, box = data.random_points(8, seed=seed)
        pt = PeriodicTriangulation.from_points(p, box)
        if pt is None:
            continue
        built += 1
        _assert_clean(pt.check(), 8)
        _assert_same_tessellation(pt.voronoi(), tessellate(p, box))
    assert built >= 3
    # BCC: Qhull's triangulation, cospherical but consistent between translates
    p, box = data.bcc(3)
    pt = PeriodicTriangulation.from_points(p, box)
    _assert_clean(pt.check(), len(p))
    np.testing.assert_allclose(pt.voronoi().volumes, tessellate(p, box).volumes, atol=1e-12)


def test_check_sees_broken_structures():
    """The verification is not vacuous: each kind of damage is reported."""
    p, box = data.random_points(64, seed=1)
    pt = PeriodicTriangulation.from_points(p, box)
    t = 5
    V, O, NB = pt._V, pt._O, pt._NB
    V[t, [0, 1]] = V[t, [1, 0]]  # inverted (and its faces' neighbours no longer match up)
    O[t, [0, 1]] = O[t, [1, 0]]
    assert pt.check(spheres=False)["n_negative"] == 1
    V[t, [0, 1]] = V[t, [1, 0]]
    O[t, [0, 1]] = O[t, [1, 0]]
    k = int(np.argmax(V[t] != V[t].min()))
    O[t, k, 0] += 1  # one vertex shifted by a box: faces no longer match their neighbours'
    r = pt.check()
    assert r["n_mismatched"] > 0 and r["n_sphere_violations"] > 0
    O[t, k, 0] -= 1
    NB[t, 0], NB[t, 1] = NB[t, 1], NB[t, 0]
    assert pt.check(spheres=False)["n_asymmetric"] > 0
    NB[t, 0], NB[t, 1] = NB[t, 1], NB[t, 0]
    _assert_clean(pt.check(), 64)
    pt._X[3] += 0.4  # a point moved without a repair: the triangulation is no longer Delaunay
    assert pt.check()["n_sphere_violations"] > 0


@pytest.mark.parametrize("eps", [0.01, 0.05])
def test_repair_after_random_displacements_equals_fresh_build(eps):
    """Every point displaced at random (eps spacings per axis, many across the box faces), ten
    times in a row: after each repair the triangulation has the fresh build's tetrahedra (by
    periodic class) and its tessellation the fresh build's."""
    n = 512
    p, box = data.random_points(n, seed=5)
    pt = PeriodicTriangulation.from_points(p, box)
    rng = np.random.default_rng(11)
    crossed = np.zeros(n, dtype=bool)
    for _ in range(10):
        p = p + rng.normal(scale=eps, size=p.shape)
        assert pt.repair(p)
        assert pt.counters["flips"] > 0
        wrapped = p % box
        shift = np.round((pt.points - wrapped) / box).astype(np.int64)
        crossed |= shift.any(axis=1)
        fresh = PeriodicTriangulation.from_points(wrapped, box)
        np.testing.assert_array_equal(pt.canonical_keys(frame_shift=shift), fresh.canonical_keys())
    _assert_clean(pt.check(), n)
    assert crossed.sum() >= 5
    # renumbering (tetrahedra along a Morton curve, facets compacted) changes no periodic class
    before = pt.canonical_keys()
    vol_before = pt.voronoi().volumes
    pt.renumber()
    _assert_clean(pt.check(), n)
    np.testing.assert_array_equal(pt.canonical_keys(), before)
    np.testing.assert_allclose(pt.voronoi().volumes, vol_before, rtol=0, atol=1e-13)
    # the tessellation, in the fresh build's frame: volumes and areas do not depend on the frame,
    # facet shifts change by the frame shifts of their two cells
    v, t = pt.voronoi(), tessellate(wrapped, box)
    i, j = v.facet_pairs.T
    moved = v.facet_shifts + shift[j] - shift[i]
    lhs = {(int(a), int(b), tuple(s)): x for a, b, s, x in zip(i, j, moved.tolist(), v.facet_areas)}
    assert lhs.keys() == facet_dict(t).keys()
    np.testing.assert_allclose(v.volumes, t.volumes, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(v.n_faces, t.n_faces)


def test_needs_repair_says_what_the_repair_would_do():
    """The light check a fresh build runs instead of the repair (whose kernel takes minutes to
    compile): False on a Delaunay triangulation, True after a move that needs flips, and
    False again once they are made."""
    p, box = data.random_points(300, seed=4)
    pt = PeriodicTriangulation.from_points(p, box)

    def needs(tri):
        return PF.needs_repair(tri._X, tri._box, tri._V, tri._O, tri._NB, tri._NF, tri.n_tets)

    assert not needs(pt)
    moved = pt.copy()
    moved._X[:] = moved._X + np.random.default_rng(3).normal(scale=0.05, size=moved._X.shape)
    assert needs(moved)
    flips = moved.counters["flips"]
    assert moved._flip() == PF.OK and moved.counters["flips"] > flips
    assert not needs(moved)


def test_failed_repair_is_reported_and_update_rebuilds():
    """A move too large for flips (a third of a spacing per axis) fails, even bisected; update
    then rebuilds, and the result is the fresh build's."""
    p, box = data.random_points(512, seed=2)
    pt = PeriodicTriangulation.from_points(p, box)
    q = p + np.random.default_rng(1).normal(scale=0.35, size=p.shape)
    assert not pt.repair(q)
    assert pt.last_status in ("inverted", "stuck")
    pt = PeriodicTriangulation.from_points(p, box)
    assert not pt.update(q)
    assert pt.counters["rebuilds"] == 1
    np.testing.assert_array_equal(pt.canonical_keys(), PeriodicTriangulation.from_points(q, box).canonical_keys())


def test_engine_steps_equal_fresh_builds():
    """The model's dynamics (a tense bilayer, N = 216) driven by the periodic engine: every step's
    tessellation and forces are a fresh build's, and flips carry the run."""
    p = SimParams(n=216, s0=5.5, sigma=1.0, initial="bilayer", seed=4)
    s = initial_state(p, seed=p.seed)
    rd = dynamics_generator(p.seed)
    for _ in range(30):
        s, _ = step(s, p, rd)
    engine = PeriodicEngine(s.box)
    for _ in range(40):
        v = engine.tessellate(s.positions)
        t = tessellate(s.positions, s.box)
        np.testing.assert_allclose(v.volumes, t.volumes, rtol=0, atol=1e-12)
        np.testing.assert_allclose(v.areas, t.areas, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(v.n_faces, t.n_faces)
        _, wa = energy_of(v, s.types, s0=p.s0, sigma=p.sigma)
        _, wb = energy_of(t, s.types, s0=p.s0, sigma=p.sigma)
        fa, fb = v.gradient(*wa), t.gradient(*wb)
        assert np.abs(fa - fb).max() <= 1e-11 * np.abs(fb).max()
        s, _ = step(s, p, rd, engine)
    c = engine.counters
    assert c["handed_over"] == 0
    assert c["repairs"] >= 0.9 * (c["steps"] - 1)


def _oscillating_and_drifting(n=216, steps=40, seed=3):
    """Two sequences of points: one that jumps back and forth between two configurations (a
    tenth of a spacing apart, with a little noise, as an Euler step that overshoots), one that
    drifts the same distance smoothly."""
    p, box = data.random_points(n, seed=seed)
    rng = np.random.default_rng(seed)
    jump = rng.normal(scale=0.1, size=p.shape)
    osc = [p + (k % 2) * jump + rng.normal(scale=1e-3, size=p.shape) for k in range(steps)]
    drift = [p + (k / steps) * 3 * jump for k in range(steps)]
    return box, osc, drift


@pytest.mark.parametrize("alternate", ["auto", "always", "never"])
def test_engine_equals_fresh_builds_whichever_triangulation_it_repairs(alternate):
    """Every choice of what to repair (the latest triangulation or that of two steps back) gives
    a fresh build's tessellation and forces at every step, on points that oscillate and on
    points that drift."""
    box, osc, drift = _oscillating_and_drifting()
    types = np.arange(len(osc[0])) % 2
    for seq in (osc, drift):
        engine = PeriodicEngine(box, alternate=alternate)
        for q in seq:
            v = engine.tessellate(q)
            t = tessellate(q % box, box)
            np.testing.assert_allclose(v.volumes, t.volumes, rtol=0, atol=1e-12)
            np.testing.assert_allclose(v.areas, t.areas, rtol=0, atol=1e-12)
            np.testing.assert_array_equal(v.n_faces, t.n_faces)
            _, wa = energy_of(v, types, s0=5.5, sigma=1.0)
            _, wb = energy_of(t, types, s0=5.5, sigma=1.0)
            assert np.abs(v.gradient(*wa) - t.gradient(*wb)).max() <= 1e-11 * np.abs(t.gradient(*wb)).max()
        c = engine.counters
        assert c["full_rebuilds"] == 1 and c["repairs"] == len(seq) - 1
        if alternate == "never":
            assert c["from_previous"] == 0
        if alternate == "always":
            assert c["from_previous"] == len(seq) - 2  # all but the first repair, which keeps a copy


def test_auto_repairs_the_previous_triangulation_where_the_points_oscillate():
    """``alternate="auto"`` settles on the triangulation of two steps back where the points
    go back and forth (and needs far fewer flips there than the latest), and on the latest
    where they drift (trying the other only at its probes)."""
    box, osc, drift = _oscillating_and_drifting(steps=3 * periodic.PROBE_EVERY)
    flips = {}
    for name, seq in (("osc", osc), ("drift", drift)):
        for alternate in ("auto", "never"):
            engine = PeriodicEngine(box, alternate=alternate)
            for q in seq:
                engine.tessellate(q)
            flips[name, alternate] = engine.counters["flips"]
            if alternate == "auto":
                flips[name, "from_previous"] = engine.counters["from_previous"]
    repairs = len(osc) - 1
    # tries of the other choice: after 2, 4, 8 ... steps, then every PROBE_EVERY
    tries = int(np.log2(periodic.PROBE_EVERY)) + repairs // periodic.PROBE_EVERY + 1
    assert flips["osc", "from_previous"] >= repairs - tries
    assert flips["osc", "auto"] < 0.2 * flips["osc", "never"]
    assert flips["drift", "from_previous"] <= tries
    assert flips["drift", "auto"] < 1.1 * flips["drift", "never"]


def test_engine_choice_is_reproducible_from_a_reset_and_checked():
    """The choice depends only on the points since the last reset (what a resumed run needs), a
    copy of a triangulation is independent of it, and an unknown choice is refused."""
    box, osc, _ = _oscillating_and_drifting(steps=20)
    runs = []
    engine = PeriodicEngine(box)
    for _ in range(2):
        engine.reset()
        runs.append([engine.tessellate(q).facet_areas.copy() for q in osc])
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)
    pt = PeriodicTriangulation.from_points(osc[0], box)
    keys = pt.canonical_keys().copy()
    other = pt.copy()
    assert other.repair(osc[1])
    np.testing.assert_array_equal(pt.canonical_keys(), keys)
    assert pt.counters["repairs"] == 0 and other.counters["repairs"] == 1
    with pytest.raises(ValueError, match="alternate must be"):
        PeriodicEngine(box, alternate="sometimes")


def _assert_equals_fresh(pt, types=None):
    """The repaired triangulation ``pt`` against a fresh build of its points (wrapped): the same
    tetrahedra by periodic class, a clean structure, and the fresh tessellation (facet shifts
    moved by the frame shifts of their cells) with the same forces."""
    box = pt.box
    wrapped = pt.points % box
    shift = np.round((pt.points - wrapped) / box).astype(np.int64)
    fresh = PeriodicTriangulation.from_points(wrapped, box)
    np.testing.assert_array_equal(pt.canonical_keys(frame_shift=shift), fresh.canonical_keys())
    _assert_clean(pt.check(), pt.n_points)
    v, t = pt.voronoi(), tessellate(wrapped, box)
    np.testing.assert_allclose(v.volumes, t.volumes, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v.areas, t.areas, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(v.n_faces, t.n_faces)
    i, j = v.facet_pairs.T
    moved = v.facet_shifts + shift[j] - shift[i]
    lhs = {(int(a), int(b), tuple(s)): x for a, b, s, x in zip(i, j, moved.tolist(), v.facet_areas)}
    rhs = facet_dict(t)
    assert lhs.keys() == rhs.keys()
    assert max(abs(lhs[k] - rhs[k]) for k in lhs) <= 1e-12
    types = np.arange(pt.n_points) % 2 if types is None else types
    _, wa = energy_of(v, types, s0=5.5, sigma=1.0)
    _, wb = energy_of(t, types, s0=5.5, sigma=1.0)
    fa, fb = v.gradient(*wa), t.gradient(*wb)
    assert np.abs(fa - fb).max() <= 1e-11 * np.abs(fb).max()


def _arrays(pt):
    K = pt.n_tets
    return (pt.points.copy(), K, pt._V[:K].copy(), pt._O[:K].copy(), pt._NB[:K].copy(), pt._NF[:K].copy(),
            pt._E[:K].copy(), pt._FE.copy(), pt._fstate.copy())


def test_local_repair_mends_a_move_that_no_flip_unfolds(monkeypatch):
    """One step of the melted bilayer (N = 512, sigma = 1, dt = 0.01, 1500 steps in) that turns
    a tetrahedron inside out which no single flip unfolds. Without the local re-triangulation
    the repair gives up and undoes everything (the move would be bisected); with it the move is
    repaired in one go, by re-triangulated regions, into the fresh build."""
    d = np.load(DATA / "periodic_unfold_512.npz")
    p0, p1, box = d["p0"], d["p1"], d["box"]
    monkeypatch.setattr(periodic, "MAX_BISECTIONS", 0)
    off = PeriodicTriangulation.from_points(p0, box)
    off.local_repair = False
    before = _arrays(off)
    assert not off.repair(p1)
    assert off.last_status == "inverted"
    for a, b in zip(before, _arrays(off)):
        np.testing.assert_array_equal(a, b)  # rolled back: the triangulation of p0, bit for bit
    pt = PeriodicTriangulation.from_points(p0, box)
    assert pt.repair(p1)
    assert pt.counters["local_repairs"] >= 1 and pt.counters["bisections"] == 0
    _assert_equals_fresh(pt)


def test_local_repair_after_random_displacements(monkeypatch):
    """Every point displaced by 0.05 spacings per axis, five times: slivers turn inside out that
    no flip unfolds, and the regions around them are re-triangulated (no bisection); each repair
    gives the fresh build. At 0.1 spacings some regions reach around the box and fail: the
    journal then undoes the whole repair, regions already written included, and the bisected
    move is exact."""
    n = 512
    p, box = data.random_points(n, seed=5)
    pt = PeriodicTriangulation.from_points(p, box)
    rng = np.random.default_rng(1)
    for _ in range(5):
        p = p + rng.normal(scale=0.05, size=p.shape)
        assert pt.repair(p)
        _assert_equals_fresh(pt)
    assert pt.counters["local_repairs"] >= 5
    assert pt.counters["bisections"] == 0
    q = p + rng.normal(scale=0.1, size=p.shape)
    monkeypatch.setattr(periodic, "MAX_BISECTIONS", 0)
    before = _arrays(pt)
    assert not pt.repair(q)
    assert pt.last_status == "inverted"
    for a, b in zip(before, _arrays(pt)):
        np.testing.assert_array_equal(a, b)
    monkeypatch.setattr(periodic, "MAX_BISECTIONS", 3)
    assert pt.repair(q)
    assert pt.counters["bisections"] >= 1
    _assert_equals_fresh(pt)


def test_retriangulated_regions_are_the_delaunay_triangulation():
    """Regions of every size (a tetrahedron with its neighbours, the stars of its vertices, of
    theirs) cut out of a Delaunay triangulation and filled again give the same triangulation:
    the same classes, canonical offsets, neighbours and mirrors, and an edge table whose freed
    and new facet slots keep every edge once."""
    n = 512
    p, box = data.random_points(n, seed=9)
    pt = PeriodicTriangulation.from_points(p, box)
    keys = pt.canonical_keys()
    rng = np.random.default_rng(2)
    for size in (1, 3, 12):
        seeds = rng.choice(pt.n_tets, size=size, replace=False).astype(np.int64)
        et = (pt._E, pt._FE, pt._ffree, pt._fstate)
        status, K, n_regions = PF.retriangulate(pt.points, box, pt._V, pt._O, pt._NB, pt._NF, et, pt.n_tets, seeds)
        assert status == PF.OK and n_regions >= 1
        pt.n_tets = K
        pt.version += 1
        np.testing.assert_array_equal(pt.canonical_keys(), keys)
        _assert_clean(pt.check(), n)
    _assert_equals_fresh(pt)


def test_damage_along_an_interface_that_reaches_around_the_box():
    """One step of a tense bilayer (N = 512, sigma = 4, dt = 0.0025, 20000 steps in) whose damage
    after the flips (51 tetrahedra along the interface) makes one cluster, and its regions reach
    around the box: re-triangulated one seed at a time instead, with no bisection, into the fresh
    build."""
    d = np.load(DATA / "periodic_wrap_512.npz")
    pt = PeriodicTriangulation.from_points(d["p0"], d["box"])
    assert pt.repair(d["p1"])
    assert pt.counters["local_repairs"] >= 2 and pt.counters["bisections"] == 0
    _assert_equals_fresh(pt)
