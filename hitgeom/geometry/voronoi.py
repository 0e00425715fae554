"""The fresh periodic Voronoi tessellation of points: :func:`tessellate` picks the engine."""

from __future__ import annotations

import numpy as np

from ._validate import as_box, as_points, wrap
from .periodic import INSERT_MIN, PeriodicTriangulation
from .tessellation import VOLUME_RTOL, ZERO_AREA_TOL, Tessellation


def _periodic_cells(points: np.ndarray, box: np.ndarray, zero_area_tol: float):
    """The cells from the periodic triangulation of ``points`` (wrapped), or None where it
    declines, has zero-area facets, or its cells do not fill the box."""
    tri = PeriodicTriangulation.by_insertion(np.ascontiguousarray(points, dtype=np.float64), box)
    if tri is None:
        return None
    cells = tri.voronoi(zero_area_tol=zero_area_tol)
    box_volume = float(np.prod(box))
    if cells.facet_zero_area.any() or not (cells.volumes > 0).all() \
            or abs(cells.volumes.sum() - box_volume) > VOLUME_RTOL * box_volume:
        return None
    return cells


def tessellate(points, box, *, gradients: bool = False, zero_area_tol: float = ZERO_AREA_TOL,
               method: str = "auto") -> Tessellation:
    """Periodic 3D Voronoi tessellation of ``points`` in ``box``.

    Parameters
    ----------
    points : (N, 3) array_like of float
        Cell centres. Points outside [0, L) are wrapped into the box.
    box : float or (3,) array_like of float
        Cubic side length or (Lx, Ly, Lz).
    gradients : bool, optional
        Compute the sparse volume, surface and facet-area gradients now (they are otherwise
        computed on first use). They are computed on the triangulation of the points and an
        image shell, so with ``gradients=True`` that is the one built (the "auto" engines below
        the periodic one); :meth:`Tessellation.gradient`, the weighted sum that forces need,
        is computed on either.
    zero_area_tol : float, optional
        Facets with area at most ``zero_area_tol * l0**2`` count as zero-area facets.
    method : {"auto", "qhull"}, optional
        Delaunay engine. "auto": from ``INSERT_MIN`` points on, the periodic triangulation of
        the points themselves, built by insertion (:class:`~hitgeom.geometry.periodic.PeriodicTriangulation`;
        ``diagnostics["method"]`` "periodic"); where that declines (small boxes, where a point
        meets its own image) or the tessellation has zero-area facets (degenerate lattices,
        whose cospherical clusters the image-shell engines resolve as documented), hitgeom's
        numba Bowyer-Watson on the periodically imaged set, which falls back to Qhull
        (``scipy.spatial.Delaunay``) wherever its floating-point predicates cannot vouch for
        the result. "qhull" always uses Qhull. All give the same tessellation; only the order
        of the facets differs.

    Returns
    -------
    Tessellation

    Raises
    ------
    ValueError
        For a bad shape, NaN or infinite coordinates, a non-positive box or coincident points.

    Examples
    --------
    >>> import numpy as np
    >>> from hitgeom.geometry import tessellate
    >>> rng = np.random.default_rng(0)
    >>> t = tessellate(rng.uniform(0, 4, (64, 3)), 4.0)
    >>> round(float(t.volumes.sum()), 10)
    64.0
    """
    if method not in ("auto", "qhull"):
        raise ValueError(f"method must be 'auto' or 'qhull'; got {method!r}")
    b = as_box(box)
    p = wrap(as_points(points), b)
    # the sparse gradients are computed on the image shell's triangulation: asked for now, it is
    # the one built
    periodic = method == "auto" and not gradients and p.shape[0] >= INSERT_MIN
    cells = _periodic_cells(p, b, zero_area_tol) if periodic else None
    t = Tessellation(p, b, zero_area_tol=zero_area_tol, method=method, periodic=cells)
    if gradients:
        t.compute_gradients()
    return t
