"""The two Delaunay engines behind tessellate: which one runs where, and that both verify."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import Tessellation, tessellate, wrap
from hitgeom.geometry._triangulate import triangulate


def test_random_points_take_the_periodic_path():
    t = tessellate(*data.random_points(512, seed=0))
    assert t.diagnostics["method"] == "periodic"
    assert t.diagnostics["n_tetrahedra"] == t.n_facets - t.n_cells  # the torus: E = N + K


def test_the_image_shell_engine_finds_missed_neighbours():
    points, box = data.random_points(512, seed=0)
    t = Tessellation(wrap(points, box), box)  # the extended set's engine, as below INSERT_MIN
    assert t.diagnostics["method"] == "bowyer-watson"
    # the thin shell missed some Delaunay neighbours; they were found and inserted
    assert t.diagnostics["n_added_images"] > 0
    assert tessellate(*data.random_points(64, seed=0)).diagnostics["method"] == "bowyer-watson"


def _dense(g):
    m = np.zeros(g.shape + (3,))
    np.add.at(m, (g.rows, g.cols), g.values)
    return m


def test_the_periodic_and_image_shell_engines_give_the_same_cells_facets_and_gradients():
    """Everything a Tessellation offers, from the periodic triangulation and from the extended
    set's (whose rings the sparse gradients are built from, put in the periodic facet order)."""
    points, box = data.random_points(300, seed=5)
    a = tessellate(points, box)
    b = Tessellation(wrap(points, box), box)
    assert (a.diagnostics["method"], b.diagnostics["method"]) == ("periodic", "bowyer-watson")
    key = {(int(i), int(j), *s): f for f, ((i, j), s) in enumerate(zip(a.facet_pairs, a.facet_shifts.tolist()))}
    perm = [key[(int(i), int(j), *s)] for (i, j), s in zip(b.facet_pairs, b.facet_shifts.tolist())]
    assert sorted(perm) == list(range(a.n_facets))
    np.testing.assert_allclose(a.volumes, b.volumes, rtol=0, atol=1e-14)
    np.testing.assert_allclose(a.areas, b.areas, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(a.n_faces, b.n_faces)
    np.testing.assert_allclose(a.facet_areas[perm], b.facet_areas, rtol=0, atol=1e-14)
    np.testing.assert_allclose(a.facet_centroids[perm], b.facet_centroids, rtol=0, atol=1e-10)  # tiny facets
    np.testing.assert_allclose(a.facet_normals[perm], b.facet_normals, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.centroids, b.centroids, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a.gyration_tensors, b.gyration_tensors, rtol=0, atol=1e-13)
    for f, g in zip(perm[:200], range(200)):  # the same polygon, the same way round, from anywhere
        pa, pb = a.facet_polygon(f), b.facet_polygon(g)
        assert len(pa) == len(pb)
        start = int(np.argmin(np.linalg.norm(pa - pb[0], axis=1)))
        np.testing.assert_allclose(np.roll(pa, -start, axis=0), pb, rtol=0, atol=1e-10)
    rng = np.random.default_rng(0)
    wv, ws, wf = rng.normal(size=300), rng.normal(size=300), rng.normal(size=a.n_facets)
    np.testing.assert_allclose(a.gradient(wv, ws, wf), b.gradient(wv, ws, wf[perm]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(_dense(a.volume_gradient), _dense(b.volume_gradient), rtol=0, atol=1e-13)
    np.testing.assert_allclose(_dense(a.facet_area_gradient)[perm], _dense(b.facet_area_gradient), rtol=0, atol=1e-12)
    assert a.diagnostics["method"] == "periodic"  # the sparse gradients kept the periodic facets


def test_degenerate_lattice_falls_back_to_qhull():
    t = tessellate(*data.bcc(3))
    assert t.diagnostics["method"].startswith("qhull")
    np.testing.assert_allclose(t.volumes, 1.0, atol=1e-10)


def test_qhull_on_request():
    t = tessellate(*data.random_points(100, seed=1), method="qhull")
    assert t.diagnostics["method"].startswith("qhull")


def test_bad_method():
    pts, box = data.random_points(10, seed=0)
    with pytest.raises(ValueError, match="method must be"):
        triangulate(pts, box, "voro++")


def test_engines_give_identical_facets():
    points, box = data.random_points(300, seed=9)
    a = tessellate(points, box)
    b = tessellate(points, box, method="qhull")
    key = lambda t: {(int(i), int(j), tuple(s)): x for (i, j), s, x in zip(t.facet_pairs, t.facet_shifts.tolist(), t.facet_areas)}  # noqa: E731
    ka, kb = key(a), key(b)
    assert set(ka) == set(kb)
    assert max(abs(ka[k] - kb[k]) for k in ka) < 1e-12


def test_void_in_the_padding_is_seen():
    """Found by hypothesis: four points at one end of a long thin box leave a void in the image
    padding; the star of the point next to it was open (on the hull), which no circumsphere test
    sees, and two cells came out 25-60 % too small. Volumes from freud (voro++)."""
    p = np.array([[0.5957946, 2.47810522, 0.72723874], [0.23917073, 2.23997067, 0.77053937],
                  [0.64453354, 3.16675473, 0.17573058], [0.03956083, 2.19703062, 0.73611489]])
    box = np.array([0.79370053, 3.1748021, 0.79370053])
    for method in ("auto", "qhull"):
        t = tessellate(p, box, method=method)
        np.testing.assert_allclose(t.volumes, [0.25866641, 0.29426618, 0.91121434, 0.53585299], rtol=1e-6)
        assert t.volumes.sum() == pytest.approx(np.prod(box), rel=1e-12)


def test_a_minimised_state_with_slivers_stays_on_the_fast_path():
    """A minimised bilayer's slivers have circumcentres good to ~1e-10 of their radius only, so
    the verification once saw a sliver's own vertices inside its sphere and sent every such
    state to Qhull (4x slower). The fast path now keeps it, and agrees with Qhull."""
    from pathlib import Path

    d = np.load(Path(__file__).parents[1] / "data" / "minimised_bilayer_216.npz")
    a = tessellate(d["positions"], d["box"])
    b = tessellate(d["positions"], d["box"], method="qhull")
    assert a.diagnostics["method"] in ("periodic", "bowyer-watson")
    assert b.diagnostics["method"].startswith("qhull")
    # near-ties at the many-fold vertices may be split either way: the geometry agrees to the
    # areas of the tiny facets in between (measured 1e-11 in volume, 6e-11 in area)
    np.testing.assert_allclose(a.volumes, b.volumes, atol=1e-9)
    np.testing.assert_allclose(a.areas, b.areas, atol=1e-8)
    assert a.volumes.sum() == pytest.approx(np.prod(d["box"]), rel=1e-12)


def test_a_near_tie_split_the_other_way_gives_the_image_shell_tessellation_whole(monkeypatch):
    """Where the extended set's facets are not the periodic triangulation's (a near-tie at a
    sliver split the other way), the sparse gradients come with the extended set's own facets,
    so that their rows are the facets the tessellation lists."""
    import hitgeom.geometry.tessellation as T

    points, box = data.random_points(200, seed=2)
    t = tessellate(points, box)
    assert t.diagnostics["method"] == "periodic"
    monkeypatch.setattr(T, "matching_order", lambda *keys: None)
    g = t.facet_area_gradient
    assert t.diagnostics["method"] == "bowyer-watson"
    assert g.shape == (t.n_facets, t.n_cells)
    ref = Tessellation(wrap(points, box), box)
    np.testing.assert_array_equal(t.facet_pairs, ref.facet_pairs)
    np.testing.assert_array_equal(t.facet_areas, ref.facet_areas)
    np.testing.assert_array_equal(_dense(g), _dense(ref.facet_area_gradient))
