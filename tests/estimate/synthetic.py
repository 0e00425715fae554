"""A calibration table made from known curves, to test the inversion against truth."""

import numpy as np
import pandas as pd

from hitgeom.calibrate.table import TABLE_FORMAT, CalibrationTable
from hitgeom.estimate import to_u

NAMES = ("s_bulk", "a", "b", "c")
S0 = np.array([5.3, 5.4, 5.5, 5.6, 5.7])
SIGMA = np.array([0.0, 0.03, 0.1, 0.3, 0.6, 1.2, 2.4, 4.0])
N_CAL = 250.0


def curves(s0, sigma):
    """Signature means at (s0, sigma): s_bulk follows s0; a, b, c respond to the tension with
    different shapes (sigmoid, saturating, decreasing) and depend on s0 too."""
    u = to_u(sigma)
    return {"s_bulk": s0 + 0.02 * np.tanh(u),
            "a": 0.3 + 0.25 * np.tanh(1.5 * (u + 1.0)) + 0.5 * (s0 - 5.5),
            "b": 0.5 + 0.2 * u - 0.3 * (s0 - 5.5),
            "c": 0.12 - 0.04 * np.tanh(u + 0.5)}


STD = {"s_bulk": 0.02, "a": 0.05, "b": 0.04, "c": 0.01}


def table() -> CalibrationTable:
    rows = []
    for s0 in S0:
        for sg in SIGMA:
            m = curves(s0, sg)
            row = {"s0": s0, "sigma": sg, "n_runs": 2, "n_snapshots": 8, "n_interface_cells": N_CAL}
            for k in NAMES:
                row.update({f"{k}_mean": m[k], f"{k}_std": STD[k], f"{k}_sem": STD[k] / np.sqrt(8) * 0.3,
                            f"{k}_drift": 0.0})
            rows.append(row)
    agg = pd.DataFrame(rows)
    meta = {"format": TABLE_FORMAT, "signatures": list(NAMES), "n_runs": 80, "campaign": None}
    return CalibrationTable(snapshots=pd.DataFrame(), runs=pd.DataFrame(), aggregate=agg, meta=meta)


def draw(rng, s0, sigma, n_interface):
    """Measured signatures of a tissue with n_interface interface cells at the truth, and the
    covariance its bootstrap would report."""
    m = curves(s0, sigma)
    sd = np.array([STD[k] * np.sqrt(N_CAL / n_interface) for k in NAMES])
    mean = np.array([m[k] for k in NAMES])
    return mean + sd * rng.standard_normal(len(NAMES)), np.diag(sd**2)
