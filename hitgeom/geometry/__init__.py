"""Exact periodic 3D Voronoi geometry with analytic gradients.

The entry point is :func:`tessellate`, which returns a :class:`Tessellation`: per-cell volumes,
surface areas, face counts, centroids and gyration tensors, per-facet pairs, periodic shifts,
areas, centroids, normals and vertex rings, and sparse gradients of volumes, surface areas and
facet areas with respect to every point. :func:`as_box` validates a periodic box and :func:`wrap`
puts points into it.
"""

from ._validate import GeometryError, as_box, wrap
from .sparse import SparseGradient
from .tessellation import ZERO_AREA_TOL, Tessellation
from .voronoi import tessellate

__all__ = ["GeometryError", "SparseGradient", "Tessellation", "ZERO_AREA_TOL", "as_box", "tessellate", "wrap"]
