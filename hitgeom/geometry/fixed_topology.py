"""The Voronoi geometry of moving points with the triangulation of a reference state held fixed.

The Voronoi energy is a smooth function of the cell centres only while their Delaunay
triangulation stays the same: where it changes (a 2-3 flip at five cospherical points) the
facets change, and with them the gradient, which jumps (the kinks of E). :class:`FixedTopology`
keeps the triangulation of a reference state and, for new positions, recomputes the
circumcentres of the same tetrahedra: the polyhedra they bound are the Voronoi cells as long as
the triangulation is still Delaunay, and their energy is a smooth continuation of E beyond. A
minimiser on it (:func:`hitgeom.sim.minimize` with ``method="fixed-topology"``) converges
where a minimiser of E stalls on a kink; :meth:`FixedTopology.violations` then tells whether the
minimum found is one of E (no face violates the Delaunay condition) or lies outside the region
where this topology is the Delaunay one.

Examples
--------
>>> from hitgeom import data
>>> from hitgeom.geometry.fixed_topology import FixedTopology
>>> p, box = data.random_points(64, seed=0)
>>> ft = FixedTopology(p, box)
>>> ft.violations(p)                      # the reference state is Delaunay
0
>>> bool(abs(ft.tessellate(p + 1e-3).volumes.sum() - box.prod()) < 1e-9)
True
"""

from __future__ import annotations

import numpy as np

from . import _simplex
from ._triangulate import FLAT_TOL, _finish, triangulate
from ._validate import GeometryError, as_box, as_points, wrap
from .tessellation import Tessellation

#: relative margin by which a point must lie inside a circumsphere to count as a violation of
#: the Delaunay condition (cospherical points within rounding do not count)
DELAUNAY_RTOL = 1e-9


class FixedTopology:
    """Periodic Voronoi geometry over the fixed Delaunay triangulation of a reference state.

    Parameters
    ----------
    points : (N, 3) array_like
        The reference positions (length units of ``box``), whose Delaunay triangulation is kept.
    box : float or (3,) array_like
        Periodic box sides.

    Attributes
    ----------
    triangulation : hitgeom.geometry._triangulate.Triangulation
        The kept triangulation (tetrahedra, neighbours and image shifts of the reference).
    n_tetrahedra : int
    """

    def __init__(self, points, box):
        self.box = as_box(box)
        self.X = wrap(as_points(points), self.box).copy()  # the frame the triangulation's images refer to
        self.triangulation = triangulate(self.X, self.box)
        t = self.triangulation
        self._images = (t.idx, t.shifts * self.box)
        self.n_tetrahedra = int(len(t.S))

    def _follow(self, points):
        """``points`` in the reference's frame: each moved to its nearest periodic image of the
        reference position."""
        p = np.asarray(as_points(points), float)
        if p.shape != self.X.shape:
            raise ValueError(f"points must have shape {self.X.shape} (the reference's); got {p.shape}")
        return self.X + (p - self.X) - self.box * np.round((p - self.X) / self.box)

    def _extended(self, points):
        x = self._follow(points)
        idx, shift = self._images
        return x, np.ascontiguousarray(x[idx] + shift)

    def tessellate(self, points) -> Tessellation:
        """The geometry of ``points`` over the kept tetrahedra.

        Parameters
        ----------
        points : (N, 3) array_like
            New positions (wrapped or not); each is taken in its image nearest the reference.

        Returns
        -------
        Tessellation
            Volumes, areas, facets and gradients of the polyhedra bounded by the circumcentres of
            the kept tetrahedra: the Voronoi tessellation while the triangulation is Delaunay
            (:meth:`violations` is 0), its smooth continuation beyond.

        Raises
        ------
        GeometryError
            If the kept tetrahedra no longer bound cells that fill the box (a tetrahedron turned
            inside out: the points moved too far from the reference for this topology).
        """
        x, P = self._extended(points)
        t = self.triangulation
        H, U, D, E = _simplex.circumcentres(P, t.S)
        src = _simplex.flat_sources(t.S, t.NB, D, E, FLAT_TOL)
        tri = _finish(P, t.idx, t.shifts, t.S, t.NB, H, U, src, t.width, f"fixed topology ({t.method})")
        if np.any(D[src == np.arange(len(D))] <= 0.0):
            raise GeometryError("a tetrahedron of the fixed topology turned inside out: the points moved too far "
                                "from the reference state for its triangulation (start a new FixedTopology there)")
        tess = Tessellation(x, self.box, triangulation=tri)
        if tess._tri is not tri:
            raise GeometryError("the fixed topology's cells no longer fill the box: the points moved too far from "
                                "the reference state for its triangulation (start a new FixedTopology there)")
        return tess

    def flattest(self, points) -> float:
        """How flat the flattest tetrahedron of the kept triangulation is at ``points``.

        Returns
        -------
        float
            The smallest 6 |volume| / e^3 over the tetrahedra, e the longest edge from the
            first vertex (a regular tetrahedron: 0.71 ... 1); below ~1e-6 a tetrahedron is a
            sliver about to turn inside out, four centres on one circle: a degenerate Voronoi
            vertex, where E has a kink.
        """
        _, P = self._extended(points)
        _, _, D, E = _simplex.circumcentres(P, self.triangulation.S)
        return float(np.min(np.abs(D) / E**3))

    def violations(self, points, *, rtol: float = DELAUNAY_RTOL) -> int:
        """Faces of the kept triangulation that are not Delaunay at ``points``.

        A face between tetrahedra k and m violates the condition where the vertex of m opposite
        it lies inside k's circumsphere by more than ``rtol`` of its squared radius.

        Parameters
        ----------
        points : (N, 3) array_like
        rtol : float
            Relative margin on the squared circumradius.

        Returns
        -------
        int
            The number of such faces (each counted once); 0 means the kept triangulation is a
            Delaunay triangulation of ``points``, so :meth:`tessellate` gives their Voronoi cells.
        """
        _, P = self._extended(points)
        t = self.triangulation
        H, _, D, _ = _simplex.circumcentres(P, t.S)
        k, f = np.nonzero(t.NB >= 0)
        m = t.NB[k, f]
        once = k < m
        k, m = k[once], m[once]
        ok = np.isfinite(H[k]).all(axis=1) & (D[k] > 0)
        k, m = k[ok], m[ok]
        sk, sm = t.S[k], t.S[m]
        outside = ~(sm[:, :, None] == sk[:, None, :]).any(axis=2)  # (n, 4): the vertex of m not in k
        opp = sm[np.arange(len(m)), np.argmax(outside, axis=1)]
        r2 = np.sum((P[sk[:, 0]] - H[k]) ** 2, axis=1)
        d2 = np.sum((P[opp] - H[k]) ** 2, axis=1)
        return int(np.count_nonzero(d2 < r2 * (1.0 - rtol)))
