"""The energy of the 3D Voronoi model with heterotypic interfacial tension, and its forces."""

from __future__ import annotations

import numpy as np

from ..geometry import Tessellation, tessellate


def as_types(types, n: int) -> np.ndarray:
    """Validate cell types: (N,) integers in {0, 1}."""
    t = np.asarray(types)
    if t.shape != (n,):
        raise ValueError(f"types must have one entry per cell, shape ({n},); got {t.shape}")
    if not np.issubdtype(t.dtype, np.integer) and not np.issubdtype(t.dtype, np.bool_):
        if np.issubdtype(t.dtype, np.floating) and np.all(t == np.round(t)):
            t = t.astype(np.int64)
        else:
            raise ValueError(f"types must be integers 0 or 1; got dtype {t.dtype}")
    t = t.astype(np.int64)
    if not np.isin(t, (0, 1)).all():
        raise ValueError(f"types must be 0 or 1; got values {np.unique(t).tolist()}")
    return t


def heterotypic(tess: Tessellation, types: np.ndarray) -> np.ndarray:
    """(F,) bool: facets between cells of different types."""
    p = tess.facet_pairs
    return types[p[:, 0]] != types[p[:, 1]]


def cell_energies(tess: Tessellation, *, s0: float, kv: float = 1.0) -> np.ndarray:
    """Shape and volume energy of each cell, ``kv (v_i - 1)^2 + (s_i - s0)^2`` (paper eq. 1
    without the tension; V0 = 1).

    Parameters
    ----------
    tess : Tessellation
        Cells in units of the mean cell volume^(1/3).
    s0 : float
        Preferred shape index.
    kv : float, optional
        Volume stiffness.

    Returns
    -------
    (N,) float ndarray
        Energy of each cell (the model's dimensionless energy units).
    """
    v, s = tess.volumes, tess.areas
    return kv * (v - 1.0) ** 2 + (s - s0) ** 2


def energy_of(tess: Tessellation, types: np.ndarray, *, s0: float, sigma: float = 0.0, kv: float = 1.0,
              tensed=None):
    """Energy of a tessellation and the weights that turn geometry gradients into its gradient.

    ``e = sum_i [kv (v_i - 1)^2 + (s_i - s0)^2] + sigma * sum_{tensed facets} a_ij``
    (paper eq. 1; sigma once per tensed facet, no factor 1/2).

    Parameters
    ----------
    tess : Tessellation
    types : (N,) int ndarray
        Cell types 0 / 1.
    s0, sigma, kv : float
        Preferred shape index, interfacial tension (energy per l0^2), volume stiffness.
    tensed : callable, optional
        ``tensed(tess) -> (F,) bool``: the facets that carry sigma. Default: the heterotypic
        ones (:func:`heterotypic`), the model's; a toy model puts the tension on a chosen strip
        of facets instead.

    Returns
    -------
    energy : float
    weights : tuple of (N,), (N,), (F,) arrays
        ``de/dv_i``, ``de/ds_i`` and ``de/da_f``, for :meth:`Tessellation.gradient`.
    """
    v, s = tess.volumes, tess.areas
    het = heterotypic(tess, types) if tensed is None else np.asarray(tensed(tess), bool)
    if het.shape != tess.facet_areas.shape:
        raise ValueError(f"tensed must give one bool per facet, shape {tess.facet_areas.shape}; got {het.shape}")
    energy = float(np.sum(cell_energies(tess, s0=s0, kv=kv)) + sigma * tess.facet_areas[het].sum())
    return energy, (2.0 * kv * (v - 1.0), 2.0 * (s - s0), sigma * het.astype(float))


def energy_and_forces(points, types, box, *, s0: float, sigma: float = 0.0, kv: float = 1.0):
    """Energy of the 3D Voronoi model and the analytic forces on every cell centre.

    Parameters
    ----------
    points : (N, 3) array_like
        Cell centres (wrapped into the box).
    types : (N,) array_like of int
        Cell types, 0 or 1.
    box : float or (3,) array_like
        Periodic box (mean cell volume 1 in the paper's units).
    s0 : float
        Preferred shape index.
    sigma : float, optional
        Heterotypic interfacial tension.
    kv : float, optional
        Volume stiffness.

    Returns
    -------
    energy : float
    forces : (N, 3) ndarray
        ``-de/dr``.

    Examples
    --------
    >>> from hitgeom import data
    >>> from hitgeom.sim import energy_and_forces
    >>> p, box = data.bcc(2)
    >>> e, f = energy_and_forces(p, [0, 1] * 8, box, s0=5.3147)
    >>> bool(abs(f).max() < 1e-9)
    True
    """
    tess = tessellate(points, box)
    t = as_types(types, tess.n_cells)
    energy, w = energy_of(tess, t, s0=s0, sigma=sigma, kv=kv)
    return energy, -tess.gradient(*w)
