"""Input validation for the geometry core: points, box, wrapping (:func:`as_box` and :func:`wrap`
are public, as ``hitgeom.geometry.as_box`` and ``hitgeom.geometry.wrap``)."""

from __future__ import annotations

import numpy as np


class GeometryError(ValueError):
    """The points cannot be tessellated as given (coincident centres, a failed triangulation).

    A ``ValueError``, so callers that refuse bad input keep working; solvers that move points
    (minimisers, dynamics) catch this one to stop cleanly instead of crashing."""


def as_box(box) -> np.ndarray:
    """Validate a periodic box and return its side lengths.

    Parameters
    ----------
    box : float or (3,) array_like of float
        Cubic side length L, or the side lengths (Lx, Ly, Lz), in the units of the points.

    Returns
    -------
    (3,) float64 ndarray
        The side lengths (Lx, Ly, Lz).

    Raises
    ------
    ValueError
        If the box is neither one number nor three, or a side is not a positive finite number.

    Examples
    --------
    >>> from hitgeom.geometry import as_box
    >>> as_box(4.0)
    array([4., 4., 4.])
    >>> as_box([2, 3, 4.5])
    array([2. , 3. , 4.5])
    """
    arr = np.asarray(box, dtype=float)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ValueError(
            f"box must be a number (cubic box) or three side lengths (Lx, Ly, Lz); got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"box side lengths must be positive finite numbers; got {arr.tolist()}")
    return arr


def as_points(points) -> np.ndarray:
    """Return points as a C-contiguous (N, 3) float64 array, refusing NaN, inf and bad shapes."""
    arr = np.asarray(points)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ValueError(f"points must be a numeric (N, 3) array; got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise ValueError(
            f"points must have shape (N, 3) with N >= 1 (one row per cell centre, x y z); got {arr.shape}"
        )
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        rows = np.flatnonzero(bad)
        raise ValueError(
            f"points contain NaN or infinite coordinates in {rows.size} row(s), first at row {rows[0]}: "
            "remove or fix those cells"
        )
    return arr


def wrap(points, box) -> np.ndarray:
    """Wrap points into the periodic box, into [0, L) along each axis.

    Parameters
    ----------
    points : (..., 3) array_like of float
        Positions, one row per point (a single (3,) point works too), in the units of the box.
    box : float or (3,) array_like of float
        Cubic side length or (Lx, Ly, Lz), as for :func:`as_box`.

    Returns
    -------
    (..., 3) float64 ndarray
        A new array, every coordinate in [0, L): ``x mod L``, with the values that rounding
        would put exactly on L (tiny negative inputs) folded to 0.

    Raises
    ------
    ValueError
        If the last axis of ``points`` is not 3, or the box is not valid (:func:`as_box`).

    Examples
    --------
    >>> from hitgeom.geometry import wrap
    >>> wrap([[-0.5, 4.5, 2.0]], 4.0)
    array([[3.5, 0.5, 2. ]])
    """
    b = as_box(box)
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise ValueError(f"points must have shape (..., 3), one row per point (x y z); got {p.shape}")
    out = np.mod(p, b)
    # np.mod returns exactly L for tiny negative inputs (rounding): those belong at 0
    out[out >= b] = 0.0
    return out


def find_coincident(points: np.ndarray, box: np.ndarray, tol: float) -> tuple[int, int, float] | None:
    """Return (i, j, distance) of one pair of points closer than ``tol`` (periodic), or None."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points, boxsize=box)
    pairs = tree.query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = (int(v) for v in pairs[0])
    d = points[j] - points[i]
    d -= box * np.round(d / box)
    return i, j, float(np.linalg.norm(d))


def as_weights(w, m: int, name: str) -> np.ndarray:
    """Per-item weights of a weighted gradient as a contiguous float64 (m,) array (zeros when
    None); ValueError naming ``name`` for another shape."""
    if w is None:
        return np.zeros(m)
    w = np.ascontiguousarray(w, dtype=np.float64)
    if w.shape != (m,):
        raise ValueError(f"{name} must have shape ({m},); got {w.shape}")
    return w
