"""The registry of signatures names what measure computes, calibrate stores and estimate combines."""

import numpy as np

from hitgeom import calibrate, estimate, measure
from hitgeom.measure import bootstrap
from hitgeom.signatures_registry import (CALIBRATION_SIGNATURES, ESTIMATE_SIGNATURES, SIGMA_FLOOR, SIGNATURES,
                                         from_u, to_u)


def test_every_registered_signature_is_a_key_of_the_summary(make_tissue):
    summ = measure.summary(make_tissue(n=64, seed=1, sigma=1.0), n_boot=0)
    assert set(SIGNATURES) <= set(summ)
    for s in SIGNATURES.values():
        assert s.unit in {"1", "deg", "l0", "l0^2"} and s.definition and "\n" not in s.definition


def test_the_layers_read_the_registry():
    assert calibrate.SIGNATURES == CALIBRATION_SIGNATURES
    assert bootstrap.ESTIMATE_SIGNATURES is ESTIMATE_SIGNATURES
    assert set(ESTIMATE_SIGNATURES) <= set(CALIBRATION_SIGNATURES)
    assert estimate.SIGMA_FLOOR == SIGMA_FLOOR and estimate.to_u is to_u and estimate.from_u is from_u
    assert set(measure.MODEL_FREE_READINGS) <= set(SIGNATURES)


def test_the_sigma_transform_inverts_and_clips_at_zero():
    sigma = np.array([0.0, 0.01, 0.3, 2.0])
    np.testing.assert_allclose(from_u(to_u(sigma)), sigma, atol=1e-15)
    assert to_u(0.0) == -2.0 and from_u(-3.0) == 0.0
