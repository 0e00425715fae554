"""The two Delaunay engines behind tessellate: which one runs where, and that both verify."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate
from hitgeom.geometry._triangulate import triangulate


def test_random_points_take_the_fast_path():
    t = tessellate(*data.random_points(512, seed=0))
    assert t.diagnostics["method"] == "bowyer-watson"
    # the thin shell missed some Delaunay neighbours; they were found and inserted
    assert t.diagnostics["n_added_images"] > 0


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
    assert a.diagnostics["method"] == "bowyer-watson"
    assert b.diagnostics["method"].startswith("qhull")
    # near-ties at the many-fold vertices may be split either way: the geometry agrees to the
    # areas of the tiny facets in between (measured 1e-11 in volume, 6e-11 in area)
    np.testing.assert_allclose(a.volumes, b.volumes, atol=1e-9)
    np.testing.assert_allclose(a.areas, b.areas, atol=1e-8)
    assert a.volumes.sum() == pytest.approx(np.prod(d["box"]), rel=1e-12)
