"""Input validation for the geometry core: points, box, wrapping."""

from __future__ import annotations

import numpy as np


class GeometryError(ValueError):
    """The points cannot be tessellated as given (coincident centres, a failed triangulation).

    A ``ValueError``, so callers that refuse bad input keep working; solvers that move points
    (minimisers, dynamics) catch this one to stop cleanly instead of crashing."""


def as_box(box) -> np.ndarray:
    """Return the periodic box as a (3,) float64 array of side lengths.

    Parameters
    ----------
    box : float or sequence of 3 floats
        Cubic side length, or (Lx, Ly, Lz), in the units of the points.

    Raises
    ------
    ValueError
        If the box is not a scalar or three numbers, or a side is not a positive finite number.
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


def wrap(points: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Wrap points into the half-open box [0, L) along each axis."""
    out = np.mod(points, box)
    # np.mod can return exactly L for tiny negative inputs (rounding): fold those to 0.
    out[out >= box] = 0.0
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
