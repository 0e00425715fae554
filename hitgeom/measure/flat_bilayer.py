"""Heights and registry as the paper measured them: against the global planes z = const of a flat
periodic bilayer, beside the local-plane definitions of :mod:`.signatures`.

The paper (Sahu, Schwarz & Manning, figure 3) reads Delta z as the standard deviation of the
heights z of the interface cells' centres and the registry from "the distance between centres
along the interfacial plane", in a bilayer whose interfaces are planes normal to z. Here the
planes are found from the heterotypic facets (one per interface; a periodic bilayer has two),
and every cell is measured against the plane it is nearest to: heights are z - z_plane (signed,
positive on the ``types[1]`` side), the registry distance is the in-plane (x, y) distance. The
statistics are those of :func:`~.signatures.heights` and :func:`~.signatures.registry`, which
are called with these planes in place of the local ones; on a flat interface the two agree.

They need a periodic tissue whose two interfaces are planes normal to z, and refuse any other
(:class:`NotFlatBilayer`): an image (no periodic box), a curved, tilted or folded interface.
They are not calibrated and do not enter an estimate (:data:`hitgeom.signatures_registry`).

Examples
--------
Stacked unit prisms, two layers of each type, are in perfect registry at two flat interfaces:

>>> from hitgeom import data, measure
>>> from hitgeom.geometry import tessellate
>>> points, box = data.hexagonal_prisms((4, 2, 4))
>>> tissue = measure.Tissue.from_tessellation(tessellate(points, box), (points[:, 2] > 1.5).astype(int))
>>> measure.bilayer_planes(tissue)[["z", "orientation"]].values.tolist()
[[1.5, 1.0], [3.5, -1.0]]
>>> round(float(measure.registry_paper(tissue)["registry"].mean()), 12), round(measure.delta_z_paper(tissue), 12)
(1.0, 0.0)
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import signatures as sig
from .tissue import Tissue

#: largest rms angle (degrees) between the smoothed interface normals and z that still counts as
#: an interface normal to z. Poisson bilayers (N = 4096, split at L / 2) read 5-7 deg, the
#: calibration's untensed steady states (N = 512) at most 15 deg; a sphere of one type in the
#: other reads 62 deg, types split along x 86 deg
MAX_TILT_DEG = 30.0
#: largest spread (area-weighted standard deviation of the heterotypic facets' z about their
#: plane) as a fraction of the distance between the two planes (the calibration's untensed
#: states: at most 0.61 l0 about planes 4 l0 apart, 0.15)
MAX_SPREAD = 0.25


class NotFlatBilayer(ValueError):
    """The tissue is not a periodic bilayer with two flat interfaces normal to z."""


def _wrap(d, length):
    """Periodic difference in [-length / 2, length / 2)."""
    return d - length * np.round(d / length)


def bilayer_planes(tissue: Tissue, *, local: pd.DataFrame | None = None,
                   max_tilt_deg: float = MAX_TILT_DEG) -> pd.DataFrame:
    """The two interface planes z = const of a flat periodic bilayer.

    Each heterotypic facet belongs to the interface on which its smoothed normal (the mean of
    its two cells' local normals, :func:`~.signatures.interface_normals`, oriented from
    ``types[0]`` to ``types[1]``) points up (+z) or down (-z); a plane's height is the
    area-weighted periodic mean of its facets' centroid z.

    Parameters
    ----------
    tissue : Tissue
        A periodic tissue (``tissue.box`` set), such as a simulated bilayer.
    local : pandas.DataFrame, optional
        Its :func:`~.signatures.interface_normals`, if already computed.
    max_tilt_deg : float
        Largest rms angle (degrees) between the smoothed facet normals of an interface and z.

    Returns
    -------
    pandas.DataFrame
        One row per interface, by increasing z: ``plane`` (0, 1), ``z`` (tissue unit, in [0,
        Lz)), ``orientation`` (+1 where ``types[1]`` lies above the plane, -1 below), ``area``
        (heterotypic facet area, tissue unit^2), ``n_facets``, ``rms_tilt_deg`` (degrees) and
        ``z_spread`` (area-weighted standard deviation of the facets' z about the plane, tissue
        unit).

    Raises
    ------
    NotFlatBilayer
        If the tissue has no periodic box, no heterotypic contact, not one interface facing up
        and one facing down, an interface whose normals tilt from z by more than
        ``max_tilt_deg`` (curved or tilted), or facets spread about their plane by more than
        :data:`MAX_SPREAD` of the planes' distance (not two planes).
    """
    if tissue.box is None:
        raise NotFlatBilayer(
            "the paper's heights and registry need a periodic bilayer (tissue.box): an image has none; use "
            "measure.heights and measure.registry, which measure against local interface planes")
    het, _, fi, fj = sig._heterotypic(tissue)
    if not het.any():
        raise NotFlatBilayer(f"no heterotypic contact between {tissue.types[0]} and {tissue.types[1]} cells")
    nrm, _ = sig._normals_array(tissue, local)
    m = sig._facet_plane_normals(nrm, fi[het], fj[het])
    f = tissue.facets[het]
    area = f["area"].to_numpy(float)
    lz = float(tissue.box[2])
    z = np.mod(f["z"].to_numpy(float), lz)
    up = m[:, 2] >= 0.0
    rows = []
    for orient, sel in ((1, up), (-1, ~up)):
        w = area[sel]
        if w.sum() <= 0.0:
            raise NotFlatBilayer(
                "the interface does not split into one plane facing +z and one facing -z (a periodic bilayer "
                f"split along z has both): {int(sel.sum())} of {len(sel)} heterotypic facets face "
                f"{'+' if orient > 0 else '-'}z")
        phase = 2.0 * np.pi * z[sel] / lz
        zk = np.mod(lz * np.arctan2(np.sum(w * np.sin(phase)), np.sum(w * np.cos(phase))) / (2.0 * np.pi), lz)
        tilt = np.degrees(np.arccos(np.clip(np.abs(m[sel, 2]), 0.0, 1.0)))
        dz = _wrap(z[sel] - zk, lz)
        rows.append({"z": float(zk), "orientation": orient, "area": float(w.sum()), "n_facets": int(sel.sum()),
                     "rms_tilt_deg": float(np.sqrt(np.average(tilt**2, weights=w))),
                     "z_spread": float(np.sqrt(np.average(dz**2, weights=w)))})
    planes = pd.DataFrame(rows).sort_values("z", ignore_index=True)
    planes.insert(0, "plane", np.arange(len(planes)))
    worst = planes["rms_tilt_deg"].max()
    if worst > max_tilt_deg:
        raise NotFlatBilayer(
            f"the interface is not normal to z: its normals tilt by {worst:.0f} deg rms (at most {max_tilt_deg:g}): "
            "curved, tilted or folded; use measure.heights and measure.registry (local planes)")
    gap = abs(_wrap(planes["z"].iloc[1] - planes["z"].iloc[0], lz))
    spread = planes["z_spread"].max()
    if spread > MAX_SPREAD * gap:
        raise NotFlatBilayer(
            f"the heterotypic facets do not lie on two planes: they spread by {spread:.2f} about planes "
            f"{gap:.2f} apart (at most {MAX_SPREAD:g} of it); use measure.heights and measure.registry (local planes)")
    return planes


def bilayer_normals(tissue: Tissue, *, planes: pd.DataFrame | None = None, local: pd.DataFrame | None = None,
                    max_tilt_deg: float = MAX_TILT_DEG) -> pd.DataFrame:
    """Every cell's nearest interface plane, in the layout of :func:`~.signatures.interface_normals`.

    Parameters
    ----------
    tissue : Tissue
        A flat periodic bilayer (see :func:`bilayer_planes`).
    planes : pandas.DataFrame, optional
        Its :func:`bilayer_planes`, if already computed.
    local, max_tilt_deg
        Passed to :func:`bilayer_planes`.

    Returns
    -------
    pandas.DataFrame
        Per cell: ``label``; ``nx, ny, nz`` = (0, 0, orientation) of the nearest plane (periodic
        distance in z); ``px, py, pz`` its point below the cell's centre (in the centre's
        periodic image, tissue unit); ``n_facets`` (that plane's heterotypic facets) and
        ``plane``. Passed as ``normals`` to :func:`~.signatures.heights` and
        :func:`~.signatures.registry`, it makes them measure against the global planes.

    Raises
    ------
    NotFlatBilayer
        As :func:`bilayer_planes`.
    """
    if planes is None:
        planes = bilayer_planes(tissue, local=local, max_tilt_deg=max_tilt_deg)
    pos = tissue.positions
    lz = float(tissue.box[2])
    to_plane = _wrap(planes["z"].to_numpy()[None, :] - pos[:, 2:3], lz)  # (n, 2)
    k = np.argmin(np.abs(to_plane), axis=1)
    n = len(pos)
    return pd.DataFrame({
        "label": tissue.cells["label"].to_numpy(),
        "nx": np.zeros(n), "ny": np.zeros(n), "nz": planes["orientation"].to_numpy(float)[k],
        "px": pos[:, 0], "py": pos[:, 1], "pz": pos[:, 2] + to_plane[np.arange(n), k],
        "n_facets": planes["n_facets"].to_numpy()[k], "plane": planes["plane"].to_numpy()[k],
    })


def heights_paper(tissue: Tissue, *, normals: pd.DataFrame | None = None) -> pd.DataFrame:
    """The paper's heights: every interface cell's centre z above its interface plane z = const.

    Parameters
    ----------
    tissue : Tissue
        A flat periodic bilayer (see :func:`bilayer_planes`).
    normals : pandas.DataFrame, optional
        Its :func:`bilayer_normals`, if already computed.

    Returns
    -------
    pandas.DataFrame
        As :func:`~.signatures.heights`: ``label, type``, ``height`` (tissue unit, positive on the
        ``types[1]`` side) and ``height_l0`` (units of l0).

    Raises
    ------
    NotFlatBilayer
        If the tissue is not a flat periodic bilayer normal to z.
    """
    return sig.heights(tissue, normals=bilayer_normals(tissue) if normals is None else normals)


def delta_z_paper(tissue: Tissue, *, normals: pd.DataFrame | None = None) -> float:
    """The paper's Delta z: the spread of the interface cells' z about their interface plane.

    Parameters
    ----------
    tissue : Tissue
        A flat periodic bilayer (see :func:`bilayer_planes`).
    normals : pandas.DataFrame, optional
        Its :func:`bilayer_normals`, if already computed.

    Returns
    -------
    float
        The standard deviation of :func:`heights_paper` per type, mean over the two types, in
        units of l0 (the statistic of the local-plane ``delta_z``, :func:`~.signatures.height_spread`).

    Raises
    ------
    NotFlatBilayer
        If the tissue is not a flat periodic bilayer normal to z.
    """
    h = heights_paper(tissue, normals=normals)
    return sig.height_spread(h["height_l0"].to_numpy(), h["type"].astype(str).to_numpy(), tissue.types)


def registry_paper(tissue: Tissue, *, partner: str = "largest_facet",
                   normals: pd.DataFrame | None = None) -> pd.DataFrame:
    """The paper's registry R = 1 - d / l0, d the (x, y) distance between partners' centres.

    Parameters
    ----------
    tissue : Tissue
        A flat periodic bilayer (see :func:`bilayer_planes`).
    partner : {"largest_facet", "all"}
        As :func:`~.signatures.registry` (the paper leaves the pairs open).
    normals : pandas.DataFrame, optional
        Its :func:`bilayer_normals`, if already computed.

    Returns
    -------
    pandas.DataFrame
        As :func:`~.signatures.registry`: ``label, partner, type, shared_area`` (tissue unit^2),
        ``d`` (tissue unit) and ``registry`` (dimensionless).

    Raises
    ------
    NotFlatBilayer
        If the tissue is not a flat periodic bilayer normal to z.
    """
    return sig.registry(tissue, partner=partner, normals=bilayer_normals(tissue) if normals is None else normals)
