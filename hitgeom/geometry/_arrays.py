"""The arrays the geometry kernels share, grouped so that a kernel takes a handful of arguments.

Both are NamedTuples of contiguous arrays, which numba passes to a compiled function as one
argument (a tuple of array references: no copy, no attribute lookup at run time).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Mesh(NamedTuple):
    """The Delaunay triangulation of the extended (periodically imaged) point set.

    Attributes
    ----------
    P : (M, 3) float64 ndarray
        The extended points; rows 0 .. N-1 are the originals.
    idx : (M,) int64 ndarray
        The original index of every extended point.
    S : (K, 4) int64 ndarray
        The tetrahedra (indices into ``P``).
    H : (K, 3) float64 ndarray
        Their circumcentres, the Voronoi vertices (NaN for flat tetrahedra).
    U : (K, 3, 3) float64 ndarray
        The circumcentres' Jacobian vectors (:func:`._simplex.circumcentres`).
    src : (K,) int64 ndarray
        The tetrahedron whose circumcentre each tetrahedron uses (:func:`._simplex.flat_sources`).
    """

    P: np.ndarray
    idx: np.ndarray
    S: np.ndarray
    H: np.ndarray
    U: np.ndarray
    src: np.ndarray


class Facets(NamedTuple):
    """The Voronoi facets as rings of tetrahedra (:func:`._rings.facet_rings`) and their geometry
    (:func:`._moments.facet_geometry`).

    Attributes
    ----------
    fa, fb : (F,) int64 ndarray
        Extended indices of the two cells of every facet (``fa`` an original).
    ptr : (F + 1,) int64 ndarray
        Offsets into ``ring``.
    ring : (R,) int64 ndarray
        The tetrahedra around every facet, in cyclic order.
    avec : (F, 3) float64 ndarray
        Area vectors in ring orientation.
    area : (F,) float64 ndarray
        Facet areas.
    cen : (F, 3) float64 ndarray
        Facet centroids, in the frame of cell ``fa``.
    """

    fa: np.ndarray
    fb: np.ndarray
    ptr: np.ndarray
    ring: np.ndarray
    avec: np.ndarray
    area: np.ndarray
    cen: np.ndarray


class Spheres(NamedTuple):
    """Tetrahedra whose circumspheres :func:`._verify.shell_violations` checks.

    Attributes
    ----------
    P : (M, 3) float64 ndarray
        The vertices (extended points; a Bowyer-Watson state's rows below ``first`` are its
        super-vertices).
    S : (K, 4) int64 ndarray
        The tetrahedra.
    H : (K, 3) float64 ndarray
        Their circumcentres.
    src : (K,) int64 ndarray
        The tetrahedron whose circumcentre each uses (empty: its own).
    R2 : (K,) float64 ndarray
        Squared circumradii that go with ``H`` (empty: recomputed from a vertex).
    """

    P: np.ndarray
    S: np.ndarray
    H: np.ndarray
    src: np.ndarray
    R2: np.ndarray


class Region(NamedTuple):
    """The periodic point set and the padded region an extended set covers.

    Attributes
    ----------
    X : (N, 3) float64 ndarray
        The original points.
    box : (3,) float64 ndarray
        Box lengths.
    nc : (3,) int64 ndarray
        Cells of the search grid along each axis.
    lo, hi : (3,) float64 ndarray
        The padded region ``[lo, hi)`` whose images the extended set holds.
    """

    X: np.ndarray
    box: np.ndarray
    nc: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


class Presence(NamedTuple):
    """Which images an extended set holds, for points that moved since it was built.

    Attributes
    ----------
    check : bool
        Search every sphere that leaves the region and count a present point inside it too.
    table : (N, (2 layers + 1)^3) bool ndarray
        Whether each image is in the extended set (empty: by the region alone).
    layers : int
        Image layers the table spans.
    """

    check: bool
    table: np.ndarray
    layers: int
