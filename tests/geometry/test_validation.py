"""Bad input gets a clear ValueError naming the problem."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate


@pytest.mark.parametrize(
    "points,box,match",
    [
        (np.zeros((5, 2)), 2.0, r"shape \(N, 3\)"),
        (np.zeros((0, 3)), 2.0, r"N >= 1"),
        (np.array([[0.1, 0.2, np.nan], [1, 1, 1]]), 2.0, "NaN or infinite"),
        (np.array([[0.1, 0.2, np.inf], [1, 1, 1]]), 2.0, "NaN or infinite"),
        (np.array([["a", "b", "c"]]), 2.0, "numeric"),
        (np.random.default_rng(0).uniform(0, 2, (8, 3)), 0.0, "positive finite"),
        (np.random.default_rng(0).uniform(0, 2, (8, 3)), -2.0, "positive finite"),
        (np.random.default_rng(0).uniform(0, 2, (8, 3)), (2.0, 2.0), "three side lengths"),
        (np.random.default_rng(0).uniform(0, 2, (8, 3)), (2.0, np.nan, 2.0), "positive finite"),
    ],
)
def test_bad_input(points, box, match):
    with pytest.raises(ValueError, match=match):
        tessellate(points, box)


def test_duplicate_points_named():
    pts, box = data.random_points(20, seed=1)
    pts[7] = pts[3]
    with pytest.raises(ValueError, match=r"points 3 and 7 coincide"):
        tessellate(pts, box)


def test_periodic_duplicate_named():
    """A point and its periodic image are the same cell centre."""
    pts, box = data.random_points(20, seed=2)
    pts[5] = pts[11] + box * np.array([1, 0, -2])
    with pytest.raises(ValueError, match=r"points 5 and 11 coincide"):
        tessellate(pts, box)


def test_results_are_read_only():
    t = tessellate(*data.random_points(10, seed=0))
    with pytest.raises(ValueError):
        t.volumes[0] = 3.0


def test_public_box_and_wrap():
    """``as_box`` and ``wrap`` are the public box validator and wrapper: a cube from one number,
    coordinates into [0, L) (rounding onto L folds to 0), bad shapes and boxes refused."""
    from hitgeom.geometry import as_box, wrap

    np.testing.assert_array_equal(as_box(3), [3.0, 3.0, 3.0])
    np.testing.assert_array_equal(as_box([1, 2, 3]), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="positive finite"):
        as_box([1, 0, 3])
    box = np.array([2.0, 3.0, 4.0])
    w = wrap([[-0.5, 3.5, 8.25], [-1e-300, 0.0, 1.0]], box)
    np.testing.assert_array_equal(w, [[1.5, 0.5, 0.25], [0.0, 0.0, 1.0]])
    assert ((w >= 0) & (w < box)).all()
    np.testing.assert_array_equal(wrap([5.0, -1.0, 2.0], 4.0), [1.0, 3.0, 2.0])  # one point
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        wrap(np.zeros((4, 2)), 2.0)
    with pytest.raises(ValueError, match="three side lengths"):
        wrap(np.zeros((4, 3)), (1.0, 2.0))
