"""Estimate the heterotypic interfacial tension of a tissue by inverting calibration curves
(docs/estimate.md)::

    from hitgeom import measure, estimate
    tissue = measure.from_labels(labels, spacing, types="types.csv")
    result = estimate.estimate(tissue)          # the shipped calibration table
    result.sigma["median"], result.sigma["ci95"], result.statement
"""

from .estimate import FEW_INTERFACE_CELLS, MIN_INTERFACE_CELLS, estimate, infer, load_calibration
from .model import SIGMA_FLOOR, CalibrationModel, from_u, to_u
from .posterior import DETECTION_DCHI2, SHRINK, log_likelihood
from .result import UNLIKE_MODEL_P, EstimateResult, TooFewCells

__all__ = ["DETECTION_DCHI2", "FEW_INTERFACE_CELLS", "MIN_INTERFACE_CELLS", "SHRINK", "SIGMA_FLOOR",
           "CalibrationModel", "EstimateResult", "TooFewCells", "UNLIKE_MODEL_P", "estimate", "from_u", "infer", "load_calibration",
           "log_likelihood", "to_u"]
