"""What every scalar signature is, and how sigma is interpolated: one table that measure,
calibrate and estimate all read.

It sits below every subpackage (it imports only numpy), so the layers above share one
definition: :mod:`hitgeom.measure` computes the signatures named here, :mod:`hitgeom.calibrate`
stores the ``calibrated`` ones for every snapshot and plots them against ``sigma +
SIGMA_FLOOR``, and :mod:`hitgeom.estimate` combines the ``in_estimate`` ones in the posterior of
sigma, interpolated in u = :func:`to_u` (sigma).

To add a signature: compute it in :func:`hitgeom.measure.summary`, add a :class:`Signature`
here (``calibrated=True`` only once a calibration table holds it), then recalibrate.

Examples
--------
>>> from hitgeom.signatures_registry import ESTIMATE_SIGNATURES, SIGNATURES, from_u, to_u
>>> SIGNATURES["delta_z"].unit
'l0'
>>> "delta_z" in ESTIMATE_SIGNATURES
True
>>> float(to_u(0.0)), round(float(from_u(to_u(0.3))), 12)
(-2.0, 0.3)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Signature:
    """One scalar signature of interfacial tension.

    Attributes
    ----------
    name : str
        Its key in :func:`hitgeom.measure.summary`, in calibration tables and in estimate.json.
    unit : str
        ``"1"`` for a dimensionless number, ``"deg"`` for an angle, ``"l0"`` / ``"l0^2"`` for a
        length / an area in units of the cell length l0 = (mean cell volume)^(1/3).
    definition : str
        What it is, in one line.
    calibrated : bool
        Stored for every snapshot of a calibration run (a column of the calibration table).
    in_estimate : bool
        Combined by default in the posterior of sigma (:func:`hitgeom.estimate.estimate`).
    """

    name: str
    unit: str
    definition: str
    calibrated: bool = True
    in_estimate: bool = False


def _table(*rows: Signature) -> dict[str, Signature]:
    return {s.name: s for s in rows}


#: every scalar signature, by name, in the column order of calibration tables
SIGNATURES: dict[str, Signature] = _table(
    Signature("s_boundary", "1", "mean shape index area / volume^(2/3) of the interface cells", in_estimate=True),
    Signature("s_bulk", "1", "mean shape index area / volume^(2/3) of the cells with no heterotypic facet",
              in_estimate=True),
    Signature("nematic_order", "1", "mean (3 cos^2 theta - 1) / 2 of the interface cells' long axes against the "
              "local interface normal", in_estimate=True),
    Signature("mean_theta_deg", "deg", "mean angle between an interface cell's long axis and the local interface "
              "normal (57.3 for isotropic cells)"),
    Signature("elongation", "1", "mean sqrt(largest / smallest gyration eigenvalue) of the interface cells",
              in_estimate=True),
    Signature("registry", "1", "mean 1 - d / l0, d the in-plane distance between an interface cell and its partner "
              "across the interface", in_estimate=True),
    Signature("delta_z", "l0", "spread of the interface cells' heights above the local interface plane, mean over "
              "the two types", in_estimate=True),
    Signature("facet_fraction_below_min", "1", "fraction of heterotypic facets smaller than A_MIN l0^2",
              in_estimate=True),
    Signature("facet_mean_observable_area_l0", "l0^2", "mean area of the heterotypic facets of at least A_MIN l0^2",
              in_estimate=True),
    Signature("facet_bimodality", "1", "Sarle's bimodality coefficient of the heterotypic facet areas"),
    Signature("demixing", "1", "mean demixing parameter 2 (N_same / N_neighbours - 1/2) of the cells"),
    Signature("interface_flatness", "1", "heterotypic contact area projected onto the smooth interface over the "
              "contact area (1 = flat)", calibrated=False),
    Signature("shape_index_excess", "1", "s_boundary - s_bulk", calibrated=False),
    Signature("delta_z_paper", "l0", "the paper's Delta z: spread of the interface cells' z about their interface "
              "plane z = const, mean over the two types (flat periodic bilayers only)", calibrated=False),
    Signature("registry_paper", "1", "the paper's registry: mean 1 - d / l0, d the (x, y) distance between an interface "
              "cell and its partner (flat periodic bilayers only)", calibrated=False),
)

#: the signatures stored for every calibration snapshot, in table order
CALIBRATION_SIGNATURES: tuple[str, ...] = tuple(k for k, s in SIGNATURES.items() if s.calibrated)

#: the signatures an estimate combines by default (``facet_bimodality`` and ``demixing`` are
#: measured but not used: the first is a noisy shape statistic of the same areas, the second
#: says how sorted a tissue is, not how tense its interface is)
ESTIMATE_SIGNATURES: tuple[str, ...] = tuple(k for k, s in SIGNATURES.items() if s.in_estimate)

#: sigma is interpolated in u = log10(sigma + SIGMA_FLOOR): log-like above ~0.05, finite at
#: sigma = 0 (u = -2), where the tension is far below anything the signatures resolve
#: (sigma is in the model's units, energy per l0^2 of heterotypic facet: dimensionless)
SIGMA_FLOOR = 0.01


def to_u(sigma):
    """The interpolation coordinate of a tension.

    Parameters
    ----------
    sigma : float or ndarray
        Heterotypic tension (model units: energy per l0^2, dimensionless), >= 0.

    Returns
    -------
    float ndarray
        u = log10(sigma + SIGMA_FLOOR) (dimensionless; -2 at sigma = 0).
    """
    return np.log10(np.asarray(sigma, float) + SIGMA_FLOOR)


def from_u(u):
    """The tension at interpolation coordinate ``u`` (inverse of :func:`to_u`, clipped at 0).

    Parameters
    ----------
    u : float or ndarray
        log10(sigma + SIGMA_FLOOR).

    Returns
    -------
    float ndarray
        sigma = max(10^u - SIGMA_FLOOR, 0) (model units).
    """
    return np.maximum(10.0 ** np.asarray(u, float) - SIGMA_FLOOR, 0.0)


__all__ = ["CALIBRATION_SIGNATURES", "ESTIMATE_SIGNATURES", "SIGMA_FLOOR", "SIGNATURES", "Signature", "from_u",
           "to_u"]
