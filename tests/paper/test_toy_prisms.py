"""Hexagonal prisms pushed against the interface: 6 new facets perpendicular, 8 parallel (paper)."""

import numpy as np
import pytest

from hitgeom.paper.toy import prism_perturbation


def test_perpendicular_push_opens_six_facets_linear_in_epsilon():
    a = prism_perturbation("perpendicular", 1e-2)
    b = prism_perturbation("perpendicular", 1e-3)
    assert len(a) == len(b) == 6
    assert a["with_pushed"].all()  # all six between the pushed cell and the layer above
    np.testing.assert_allclose(a["area"].to_numpy() / b["area"].to_numpy(), 10.0, rtol=0.02)  # ~ epsilon


def test_parallel_push_opens_eight_facets_six_linear_two_cubic():
    a = prism_perturbation("parallel", 1e-2)
    b = prism_perturbation("parallel", 1e-3)
    assert len(a) == len(b) == 8
    ratio = np.sort(a["area"].to_numpy()) / np.sort(b["area"].to_numpy())
    # two facets grow as epsilon^3, six as epsilon
    np.testing.assert_allclose(ratio[:2], 1000.0, rtol=0.05)
    np.testing.assert_allclose(ratio[2:], 10.0, rtol=0.05)


def test_a_detection_threshold_hides_the_cubic_facets_and_bad_arguments_are_refused():
    assert len(prism_perturbation("parallel", 1e-2, min_area=1e-5)) == 6
    with pytest.raises(ValueError, match="direction"):
        prism_perturbation("diagonal")
    with pytest.raises(ValueError, match="epsilon"):
        prism_perturbation("parallel", 0.5)
