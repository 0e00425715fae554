"""The periodic Delaunay triangulation of the N original points, without an image shell.

:class:`PeriodicTriangulation` holds one tetrahedron per periodic class (about 6.8 N for
Poisson points), each as four vertex indices in ``0 .. N-1`` with a lattice offset per vertex,
four face neighbours and the index of the shared face in each neighbour (the design of CGAL's
``Periodic_3_triangulation_3``, struct-of-arrays). It is built by Bowyer-Watson insertion on
that structure (:mod:`._periodic_insert`: a start triangulation of a few points takes the others
one at a time), or, for small sets and where an insertion declines (near-degenerate lattices),
from a fresh build's triangulation of the extended set (points plus image shell,
:func:`._triangulate.triangulate`), keeping of each periodic tetrahedron the translate whose
vertex of smallest index is the original point and gluing faces by canonical keys; an edge
table names the Voronoi facet of every edge.
:meth:`PeriodicTriangulation.voronoi` computes the Voronoi tessellation from it
(:class:`PeriodicVoronoi`: volumes, areas, face counts, facets with shifts, gradients) by sums
over the Delaunay faces, :meth:`PeriodicTriangulation.check` verifies the structure, and
:meth:`PeriodicTriangulation.repair` flips it Delaunay again after the points move (2-3 and 3-2
flips with their offsets; what flips cannot mend is re-triangulated locally).
:class:`PeriodicEngine` wraps it as a step engine for :func:`hitgeom.sim.step`.

Small or degenerate boxes, where a point meets its own image in one tetrahedron (N below ~30,
or any box thinner than about two Delaunay edges), have no such representation:
:meth:`PeriodicTriangulation.from_points` returns None there and the image-shell engines
(:func:`~hitgeom.geometry.tessellate`, :class:`~hitgeom.geometry.kinetic.KineticTriangulation`)
stay in charge.

A run steps with it under ``SimParams(engine="periodic")`` (see docs/geometry.md, "Periodic
triangulation of the originals").
"""

from __future__ import annotations

import numpy as np

from . import _moments
from . import _periodic_build as PB
from . import _periodic_flips as PF
from . import _periodic_insert as PI
from . import _periodic_voronoi as PV
from ._bowyer_watson import morton_order
from ._arrays import Facets, Mesh
from ._facet_order import facet_keys, matching_order, permute_csr
from ._triangulate import FLAT_TOL, Triangulation, _grid, triangulate
from ._validate import as_box, as_points, as_weights, wrap
from .tessellation import ZERO_AREA_TOL, VoronoiCells

#: the empty-sphere test of :meth:`PeriodicTriangulation.check` counts a point as inside a
#: circumsphere when its squared distance from the centre is below R^2 (1 - this)
SPHERE_RTOL = 1e-10
#: a move whose repair fails is split in two halves, at most this many times over
MAX_BISECTIONS = 3
#: whether repairs re-triangulate what flips cannot mend (:mod:`._periodic_local`); without it
#: such a move is bisected (inverted tetrahedra) or rebuilt (faces no flip removes)
LOCAL_REPAIR = True
#: repairs between two renumberings of the tetrahedra and facets along a Morton curve
REORDER_EVERY = 25

#: which kept triangulation :class:`PeriodicEngine` repairs each step ("auto": the one that
#: has needed fewer flips, the latest or the one of two steps back)
ALTERNATE = "auto"
#: steps of :class:`PeriodicEngine` between two tries of the triangulation it is not repairing
PROBE_EVERY = 64
#: :class:`PeriodicEngine` repairs the triangulation of two steps back while its flips stay
#: below this fraction of the latest's (it costs a copy of the latest to try it)
ALTERNATE_GAIN = 0.75

#: points of the start triangulation of a build by insertion (:mod:`._periodic_insert`), spread
#: over the box; sets of fewer than ``INSERT_MIN`` points are built through the extended set
INSERT_SEED = 64
INSERT_MIN = 128

_STATUS = {PF.OK: "ok", PF.FAIL_STUCK: "stuck", PF.FAIL_CAPACITY: "capacity", PF.FAIL_INVERTED: "inverted"}


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


class PeriodicTriangulation:
    """Periodic Delaunay triangulation of N points in a box, one tetrahedron per periodic class.

    Build it with :meth:`from_points` (or :meth:`from_triangulation`). Arrays have a capacity
    larger than the live count ``n_tets`` (flips add and free tetrahedra); the properties return
    the live rows.

    Attributes
    ----------
    points : (N, 3) float64 ndarray
        The points in the triangulation's frame (wrapped into [0, L) by :meth:`from_points`; a
        repair follows moved points continuously, see :meth:`repair`). A vertex ``k`` of
        tetrahedron ``t`` sits at ``points[V[t, k]] + box * O[t, k]``.
    box : (3,) float64 ndarray
        Box side lengths (units of the points).
    n_tets : int
        Live tetrahedra, rows ``0 .. n_tets - 1``.
    local_repair : bool
        Whether :meth:`repair` re-triangulates what flips cannot mend (``LOCAL_REPAIR``).
    counters : dict
        ``repairs``, ``failed_repairs``, ``rebuilds``, ``flips`` (``flips23`` + ``flips32``),
        ``local_repairs`` (regions re-triangulated) and ``bisections`` (moves split in halves).

    Examples
    --------
    >>> from hitgeom import data
    >>> from hitgeom.geometry.periodic import PeriodicTriangulation
    >>> p, box = data.random_points(512, seed=0)
    >>> pt = PeriodicTriangulation.from_points(p, box)
    >>> report = pt.check()
    >>> report["euler"], report["n_sphere_violations"]
    (0, 0)
    >>> round(float(pt.voronoi().volumes.sum()), 10)
    512.0
    """

    def __init__(self, points, box, V, O, NB, NF, n_tets: int, E, FE, n_facets: int):
        self._X = points
        self._box = box
        self._V, self._O, self._NB, self._NF = V, O, NB, NF
        self.n_tets = int(n_tets)
        # the edge table (._periodic_voronoi): facet slot of every local edge, the facets, the
        # freed slots and (number freed, next unused)
        self._E, self._FE = E, FE
        self._ffree = np.empty(FE.shape[0], dtype=np.int64)
        self._fstate = np.array([0, n_facets], dtype=np.int64)
        self.version = 0  # bumped by every change of the arrays (a PeriodicVoronoi is a view of one)
        self._since_order = 0
        self.local_repair = LOCAL_REPAIR
        self.counters = {"repairs": 0, "failed_repairs": 0, "rebuilds": 0, "flips": 0, "flips23": 0, "flips32": 0,
                         "local_repairs": 0, "bisections": 0}
        self.reasons = {}
        self.last_status = None

    # ------------------------------------------------------------------ building
    @classmethod
    def from_points(cls, points, box, *, method: str = "auto") -> "PeriodicTriangulation | None":
        """Build the triangulation of ``points`` (wrapped into the box first): by insertion
        (:meth:`by_insertion`) from ``INSERT_MIN`` points on with ``method="auto"``, otherwise
        (or where that declines) from a fresh triangulation of the extended set
        (:meth:`from_triangulation`). Both give the same tetrahedra.

        Parameters
        ----------
        points : (N, 3) array_like of float
            The points (units of length).
        box : float or (3,) array_like of float
            Box side lengths.
        method : {"auto", "qhull"}, optional
            "auto": by insertion, else the extended set's numba Bowyer-Watson (with its Qhull
            fall-back); "qhull": the extended set through Qhull (:func:`~hitgeom.geometry.tessellate`).

        Returns
        -------
        PeriodicTriangulation or None
            None where the periodic representation does not exist (a point meets its own image
            in one tetrahedron: small boxes) or the fresh build's tetrahedra do not glue into a
            closed periodic triangulation (degenerate lattices, whose cospherical clusters Qhull
            triangulates differently in different translates); the image-shell engines are the
            fall-back there.
        """
        b = as_box(box)
        p = wrap(as_points(points), b)
        if method == "auto" and p.shape[0] >= INSERT_MIN:
            tri = cls.by_insertion(p, b)
            if tri is not None:
                return tri
        return cls.from_triangulation(triangulate(p, b, method), p, b)

    @classmethod
    def by_insertion(cls, points: np.ndarray, box: np.ndarray) -> "PeriodicTriangulation | None":
        """Build by Bowyer-Watson insertion on the periodic structure (:mod:`._periodic_insert`):
        ``INSERT_SEED`` of the wrapped ``points`` (float64), spread along a Morton curve, are
        triangulated through the extended set, and the others are inserted in Morton order. None
        where the start or an insertion fails (:meth:`from_points` then builds through the
        extended set) or the result does not check out as :meth:`from_triangulation`'s does."""
        n = points.shape[0]
        X = np.ascontiguousarray(points, dtype=np.float64)
        order = morton_order(X, np.zeros(3), box, 10)
        pick = np.zeros(n, dtype=bool)
        pick[order[np.linspace(0, n - 1, INSERT_SEED).round().astype(np.int64)]] = True
        seed = np.flatnonzero(pick)  # increasing: the canonical offsets stay canonical
        start = cls.from_triangulation(triangulate(X[seed], box, "auto"), X[seed], box)
        if start is None:
            return None
        cap = int(8 * n + 64)
        K = start.n_tets
        V = np.empty((cap, 4), dtype=np.int64)
        O = np.zeros((cap, 4, 3), dtype=np.int8)
        NB = np.full((cap, 4), -1, dtype=np.int64)
        NF = np.full((cap, 4), -1, dtype=np.int8)
        V[:K] = seed[start._V[:K]]
        O[:K], NB[:K], NF[:K] = start._O[:K], start._NB[:K], start._NF[:K]
        C = np.empty((cap, 3))
        R2 = np.empty(cap)
        if not PI.spheres(X, box, V, O, C, R2, K):
            return None
        status, K = PI.insert(X, box, V, O, NB, NF, C, R2, K, order[~pick[order]], 0)
        if status != PI.OK:
            return None
        if any(PB.structure_errors(X, box, V, O, NB, NF, K, n)):
            return None
        if not np.bincount(V[:K].ravel(), minlength=n).all():
            return None
        E, FE, F = PV.edge_table(V, O, NB, K, n, cap)
        if F != n + K:
            return None
        tri = cls(X.copy(), np.asarray(box, dtype=np.float64), V, O, NB, NF, K, E, FE, F)
        # every face's empty-sphere test once more, as a repair would (the insertions' predicates
        # are not exact): a near-tie that came out the wrong way is flipped here
        if PF.needs_repair(tri._X, tri._box, V, O, NB, NF, K) and tri._flip() != PF.OK:
            return None
        tri.counters.update({k: 0 for k in tri.counters})
        return tri

    @classmethod
    def from_triangulation(cls, tri: Triangulation, points: np.ndarray, box: np.ndarray
                           ) -> "PeriodicTriangulation | None":
        """Build from the triangulation of the extended set of ``points`` (wrapped, float64)
        that :func:`._triangulate.triangulate` made; None as in :meth:`from_points`."""
        n = points.shape[0]
        cap = int(8 * n + 64)
        status, V, O, K = PB.representatives(tri.P, tri.S, tri.idx, tri.shifts, n, cap)
        if status != PB.OK or K == 0:
            return None
        NB = np.full((cap, 4), -1, dtype=np.int64)
        NF = np.full((cap, 4), -1, dtype=np.int8)
        key1, key2 = PB.face_keys(V, O, K, n)
        if n < 8192:  # key1 < n^2, key2 < n 2^24: key1 n 2^24 + key2 < n^3 2^24 < 2^63, one argsort
            order = np.argsort(key1 * (n << 24) + key2)
        else:
            order = np.lexsort((key2, key1))
        if PB.link_faces(order, key1, key2, NB, NF):
            return None
        X = np.ascontiguousarray(points, dtype=np.float64)
        if any(PB.structure_errors(X, box, V, O, NB, NF, K, n)):
            return None
        if not np.bincount(V[:K].ravel(), minlength=n).all():
            return None  # a point without a tetrahedron
        E, FE, F = PV.edge_table(V, O, NB, K, n, cap)
        if F != n + K:
            return None  # not the Euler characteristic of the torus
        return cls(X.copy(), np.asarray(box, dtype=np.float64), V, O, NB, NF, K, E, FE, F)

    # ------------------------------------------------------------------ data
    @property
    def points(self) -> np.ndarray:
        return self._X

    @property
    def box(self) -> np.ndarray:
        return self._box

    @property
    def n_points(self) -> int:
        return int(self._X.shape[0])

    @property
    def vertices(self) -> np.ndarray:
        """(K, 4) int64: the vertex indices of every tetrahedron, positively oriented."""
        return self._V[: self.n_tets]

    @property
    def offsets(self) -> np.ndarray:
        """(K, 4, 3) int8: the lattice offset of every vertex (0 for the vertex of smallest
        index)."""
        return self._O[: self.n_tets]

    @property
    def neighbors(self) -> np.ndarray:
        """(K, 4) int64: the tetrahedron across the face opposite each vertex."""
        return self._NB[: self.n_tets]

    @property
    def mirror(self) -> np.ndarray:
        """(K, 4) int8: the index of the shared face in the neighbour."""
        return self._NF[: self.n_tets]

    def positions(self) -> np.ndarray:
        """(K, 4, 3) float: the vertices of every tetrahedron with their offsets applied."""
        K = self.n_tets
        return self._X[self._V[:K]] + self._box * self._O[:K]

    def canonical_keys(self, frame_shift=None) -> np.ndarray:
        """One row per tetrahedron that identifies its periodic class, rows sorted.

        A row is the four vertex indices in increasing order and the offsets of the last three
        relative to the first (13 integers). Two triangulations of the same points are equal
        exactly when their key arrays are.

        Parameters
        ----------
        frame_shift : (N, 3) int array_like, optional
            Lattice shifts ``w`` that take this triangulation's frame to another:
            ``points = other_points + box * w``. The keys are then those of the other frame
            (offsets ``o + w[v]``), e.g. a fresh build's on wrapped points.
        """
        K = self.n_tets
        V = self._V[:K]
        O = self._O[:K].astype(np.int64)
        if frame_shift is not None:
            O = O + np.asarray(frame_shift, dtype=np.int64)[V]
        order = np.argsort(V, axis=1, kind="stable")
        Vs = np.take_along_axis(V, order, axis=1)
        Os = np.take_along_axis(O, order[:, :, None], axis=1)
        Os = Os - Os[:, :1]
        rows = np.concatenate([Vs, Os[:, 1:].reshape(K, 9)], axis=1)
        return rows[np.lexsort(rows.T[::-1])]

    # ------------------------------------------------------------------ verification
    def check(self, *, spheres: bool = True) -> dict:
        """Verify the structure (and, with ``spheres``, the Delaunay property).

        Returns
        -------
        dict
            ``n_negative`` (tetrahedra not positively oriented with offsets applied),
            ``n_asymmetric`` (faces whose neighbour does not point back), ``n_mismatched``
            (glued faces that are not the same three points at one lattice translation, or whose
            apices are not on opposite sides), ``n_bad_offsets`` (offsets not canonical, a vertex
            twice), ``n_bad_edge_table`` (local edges whose facet slot is free or names another
            edge, live facet slots no tetrahedron names), ``n_vertices``, ``n_edges``,
            ``n_faces`` and ``n_tets`` (distinct periodic simplices), ``euler`` (V - E + F - T,
            0 on the 3-torus), ``n_sphere_violations`` (tetrahedra whose circumsphere holds
            another point of the periodic set, by more than ``SPHERE_RTOL`` of R^2) and
            ``worst_violation`` (the largest ``1 - d^2 / R^2``).
        """
        K, n = self.n_tets, self.n_points
        V, O, NB, NF = self._V, self._O, self._NB, self._NF
        neg, asym, mis, off = PB.structure_errors(self._X, self._box, V, O, NB, NF, K, n)
        n_edges = int(np.unique(PB.edge_keys(V, O, K, n)).size)
        key1, key2 = PB.face_keys(V, O, K, n)
        n_faces = int(np.unique(np.stack([key1, key2], axis=1), axis=0).shape[0])
        n_vertices = int(np.unique(V[:K]).size)
        wrong, unused, live = PV.edge_table_errors(V, O, self._E, self._FE, K)
        out = {
            "n_negative": int(neg), "n_asymmetric": int(asym), "n_mismatched": int(mis), "n_bad_offsets": int(off),
            "n_bad_edge_table": int(wrong + unused + abs(live - n_edges)),
            "n_vertices": n_vertices, "n_edges": n_edges, "n_faces": n_faces, "n_tets": K,
            "euler": n_vertices - n_edges + n_faces - K,
        }
        if spheres:
            H, R2, _, _, _ = PB.circumcentres(self._X, self._box, V, O, K)
            nb, worst = PB.sphere_violations(self._X, self._box, V, O, H, R2, K, _grid(self._box, n), SPHERE_RTOL)
            out["n_sphere_violations"] = int(nb)
            out["worst_violation"] = float(worst)
        return out

    # ------------------------------------------------------------------ Voronoi
    def voronoi(self, *, zero_area_tol: float = ZERO_AREA_TOL) -> "PeriodicVoronoi":
        """The Voronoi tessellation of the points, from this triangulation.

        Parameters
        ----------
        zero_area_tol : float, optional
            Facets with area at most ``zero_area_tol * l0**2`` count as zero-area facets (as in
            :func:`~hitgeom.geometry.tessellate`).
        """
        return PeriodicVoronoi(self, zero_area_tol)

    def copy(self) -> "PeriodicTriangulation":
        """An independent copy (arrays, counters and renumbering clock), e.g. to keep the
        triangulation of an earlier step while this one is repaired."""
        new = PeriodicTriangulation.__new__(PeriodicTriangulation)
        new.__dict__.update(self.__dict__)
        for name in ("_X", "_V", "_O", "_NB", "_NF", "_E", "_FE", "_ffree", "_fstate"):
            setattr(new, name, getattr(self, name).copy())
        new.counters = dict(self.counters)
        new.reasons = dict(self.reasons)
        return new

    # ------------------------------------------------------------------ moving points
    def repair(self, points, *, max_flips: int | None = None) -> bool:
        """Move the points to ``points`` and flip the triangulation Delaunay again.

        The points are followed continuously (each moves by the nearest periodic displacement
        from where it was), so the offsets stay valid and :attr:`points` may leave the box.
        Tetrahedra the move turned inside out are first flipped away where one flip mends them;
        then faces that violate the empty-sphere test are flipped away (2-3 and 3-2 flips, with
        their offsets) until none does (:func:`._periodic_flips.repair`), the edge table
        following every flip. What flips cannot mend — tetrahedra still inverted or flat, faces
        that no 2-3 / 3-2 flip removes — is cut out with its surroundings and filled with the
        Delaunay tetrahedra of its own vertices (:mod:`._periodic_local`; counted in
        ``counters["local_repairs"]``), and the flips go on from there. Where an inverted
        tetrahedron is left and that fails, the repair undoes all it did (it is journaled) and
        the move is made in two halves, each repaired in turn, down to ``2^MAX_BISECTIONS``
        parts (``counters["bisections"]``). With :attr:`local_repair` False (default
        ``LOCAL_REPAIR``) nothing is re-triangulated: inverted tetrahedra that no flip unfolds
        go straight to the bisection, stuck faces to a failure. Every ``REORDER_EVERY`` repairs
        the arrays are renumbered (:meth:`renumber`).

        Returns True on success; False when even the parts fail, or damage is left that the
        local re-triangulation does not mend: the triangulation is then combinatorially valid
        but not Delaunay and must not be used; :meth:`update` rebuilds then.

        Parameters
        ----------
        points : (N, 3) array_like of float
            The new positions (wrapped or not).
        max_flips : int, optional
            Give up a part after this many flips (default 20 N + 1000).
        """
        p = np.ascontiguousarray(points, dtype=np.float64)
        if p.shape != self._X.shape:
            raise ValueError(f"points must have shape {self._X.shape}; got {p.shape}")
        target = p + self._box * np.round((self._X - p) / self._box)
        limit = 20 * self.n_points + 1000 if max_flips is None else int(max_flips)
        self.version += 1
        status = self._move_to(target, limit, 0)
        self.counters["repairs"] += 1
        self._since_order += 1
        if status == PF.OK and self._since_order >= REORDER_EVERY:
            self.renumber()
        self.last_status = _STATUS[status]
        if status != PF.OK:
            self.counters["failed_repairs"] += 1
            self.reasons[self.last_status] = self.reasons.get(self.last_status, 0) + 1
        return status == PF.OK

    def _move_to(self, target: np.ndarray, limit: int, depth: int) -> int:
        """Repair for the move to ``target`` (continuous positions), bisecting it where a
        tetrahedron turned inside out can be neither unfolded nor re-triangulated (the repair then
        undoes all it did)."""
        X0 = self._X.copy()
        self._X[:] = target
        status = self._flip(limit)
        if status != PF.FAIL_INVERTED:
            return status
        self._X[:] = X0  # the arrays are as before the call
        if depth >= MAX_BISECTIONS:
            return status
        self.counters["bisections"] += 1
        status = self._move_to(0.5 * (X0 + target), limit, depth + 1)
        if status != PF.OK:
            return status
        return self._move_to(target, limit, depth + 1)

    def _flip(self, limit: int | None = None) -> int:
        """One run of the flip repair at the present positions (growing the arrays if full)."""
        limit = 20 * self.n_points + 1000 if limit is None else limit
        while True:
            et = (self._E, self._FE, self._ffree, self._fstate)
            status, K, n23, n32, n_local = PF.repair(self._X, self._box, self._V, self._O, self._NB, self._NF, et,
                                                     self.n_tets, limit, self.local_repair)
            self.n_tets = K
            self.counters["local_repairs"] += n_local
            self.counters["flips23"] += n23
            self.counters["flips32"] += n32
            self.counters["flips"] += n23 + n32
            if status != PF.FAIL_CAPACITY or self._V.shape[0] >= 32 * self.n_points + 1024:
                return status
            self._grow()

    def renumber(self) -> None:
        """Put the tetrahedra back in Morton order of their centroids and the facets in the order
        the tetrahedra name them, as after a build (:func:`._periodic_flips.renumber`): flips
        scatter new ones over free slots, and the passes over faces then miss the cache. The
        repair does it every ``REORDER_EVERY`` repairs."""
        F = PF.renumber(self._X, self._box, self._V, self._O, self._NB, self._NF, self._E, self._FE, self.n_tets)
        self._fstate[:] = (0, F)
        self._since_order = 0
        self.version += 1

    def update(self, points) -> bool:
        """Move the points to ``points`` and make this the Delaunay triangulation of their
        periodic set: by flips (:meth:`repair`) or, where they fail, a fresh build (the frame
        then starts afresh from the wrapped points). Returns True when flips sufficed.

        Raises
        ------
        RuntimeError
            If the new points have no periodic triangulation of the originals (a point meets
            its own image): the image-shell engines must take over.
        """
        if self.repair(points):
            return True
        fresh = PeriodicTriangulation.from_points(points, self._box)
        if fresh is None:
            raise RuntimeError("these points have no periodic triangulation of the originals (small or "
                               "degenerate box): use hitgeom.geometry.tessellate or KineticTriangulation")
        self._X, self._V, self._O, self._NB, self._NF = fresh._X, fresh._V, fresh._O, fresh._NB, fresh._NF
        self._E, self._FE, self._ffree, self._fstate = fresh._E, fresh._FE, fresh._ffree, fresh._fstate
        self.n_tets = fresh.n_tets
        self.version += 1
        self._since_order = 0
        self.counters["rebuilds"] += 1
        return False

    def _grow(self) -> None:
        cap = self._V.shape[0]
        new = 2 * cap
        V = np.empty((new, 4), dtype=np.int64)
        O = np.zeros((new, 4, 3), dtype=np.int8)
        NB = np.full((new, 4), -1, dtype=np.int64)
        NF = np.full((new, 4), -1, dtype=np.int8)
        V[:cap], O[:cap], NB[:cap], NF[:cap] = self._V, self._O, self._NB, self._NF
        self._V, self._O, self._NB, self._NF = V, O, NB, NF
        E = np.full((new, 6), -1, dtype=np.int64)
        E[:cap] = self._E
        FE = np.full((self.n_points + new + 8, 5), -1, dtype=np.int64)
        FE[: self._FE.shape[0]] = self._FE
        ffree = np.empty(FE.shape[0], dtype=np.int64)
        ffree[: self._ffree.shape[0]] = self._ffree
        self._E, self._FE, self._ffree = E, FE, ffree

    def __repr__(self) -> str:
        L = ", ".join(f"{v:g}" for v in self._box)
        return f"<PeriodicTriangulation of {self.n_points} points, {self.n_tets} tetrahedra, box ({L})>"


class PeriodicVoronoi(VoronoiCells):
    """The Voronoi tessellation of a :class:`PeriodicTriangulation` (build it with
    :meth:`PeriodicTriangulation.voronoi`).

    The quantities and conventions of :class:`~hitgeom.geometry.Tessellation`: each periodic
    facet once, separating cell ``i`` from the image of cell ``j`` at
    ``points[j] + box * shift``, here always with ``i < j`` (a cell never meets its own image:
    that is the fall-back's case). Lengths in the units of the points.

    Attributes
    ----------
    points : (N, 3) float ndarray
        The triangulation's frame, to which facet shifts and centroids refer.
    volumes, areas : (N,) float ndarrays
        Cell volumes (length^3; they sum to the box volume) and surfaces (length^2).
    n_faces : (N,) int64 ndarray
        Facets of non-zero area of each cell.
    facet_pairs : (F, 2) int64 ndarray
    facet_shifts : (F, 3) int64 ndarray
    facet_areas : (F,) float ndarray
        Length^2.
    facet_centroids : (F, 3) float ndarray
        In the frame of cell i.
    facet_normals : (F, 3) float ndarray
        Unit normals from cell i towards cell j.
    facet_zero_area : (F,) bool ndarray
        Facets of area at most ``zero_area_tol`` l0^2.

    Cell and facet arrays are computed at once (summed over the Delaunay faces, from the
    triangulation's edge table); :meth:`gradient`, :attr:`centroids` and
    :attr:`gyration_tensors` read the triangulation, so they must be taken before it is repaired
    again (a RuntimeError says so otherwise). Facets are in the order of the edge table's slots.
    """

    def __init__(self, tri: PeriodicTriangulation, zero_area_tol: float = ZERO_AREA_TOL):
        X, box = tri.points, tri.box
        n, K = tri.n_points, tri.n_tets
        V, O, NB, NF, E, FE = tri._V, tri._O, tri._NB, tri._NF, tri._E, tri._FE
        self._points, self._box = X, box
        self.spacing = float(np.prod(box) / n) ** (1.0 / 3.0)
        self._zero_tol = zero_area_tol * self.spacing**2
        H, _, U, D, Ed = PB.circumcentres(X, box, V, O, K)
        src = PB.flat_sources(box, V, O, NB, NF, H, U, D, Ed, K, FLAT_TOL)
        avec, cnum, wsum, vol = PV.face_geometry(X, box, V, O, NB, NF, H, E, FE, K, n)
        slot, pairs, shifts, area, cen, nrm, surf, nf = PV.facet_table(X, box, FE, avec, cnum, wsum, self._zero_tol, n)
        # the arrays are the triangulation's, which later repairs change: a tessellation is a
        # view of the step it was made at (its gradient must be taken before the next repair)
        self._owner, self._version = tri, tri.version
        self._tri = (X, box, V, O, NB, NF, H, U, src, E, K)
        self._table = (FE, slot, area, cen, nrm)
        self._n = n
        self.volumes = _readonly(vol)
        self.areas = _readonly(surf)
        self.n_faces = _readonly(nf)
        self.facet_pairs = _readonly(pairs)
        self.facet_shifts = _readonly(shifts)
        self.facet_areas = _readonly(area)
        self.facet_centroids = _readonly(cen)
        self.facet_normals = _readonly(nrm)
        self._moments = None
        self._neighbors = None
        self._ring_data = None

    @property
    def points(self) -> np.ndarray:
        return self._points

    @property
    def box(self) -> np.ndarray:
        return self._box

    @property
    def n_cells(self) -> int:
        return self._n

    @property
    def n_facets(self) -> int:
        return int(self.facet_areas.shape[0])

    @property
    def facet_zero_area(self) -> np.ndarray:
        return self.facet_areas <= self._zero_tol

    @property
    def diagnostics(self) -> dict:
        """How it was built, in the keys of :attr:`Tessellation.diagnostics` that apply:
        ``method`` ("periodic"), ``n_tetrahedra`` and ``n_flat_tetrahedra`` (those whose
        circumcentre is a neighbour's)."""
        src, K = self._tri[8], int(self._tri[10])
        return {"method": "periodic", "n_tetrahedra": K,
                "n_flat_tetrahedra": int(np.count_nonzero(src[:K] != np.arange(K)))}

    def _rings(self):
        """The facet rings (:func:`._periodic_voronoi.facet_rings`), walked on first use
        (dynamics does not need them)."""
        if self._ring_data is None:
            self._require_current()
            X, box, V, O, NB, NF, H, U, src, E, K = self._tri
            rings = PV.facet_rings(X, box, V, O, NB, H, K, self._n)
            if rings[-1]:
                raise RuntimeError(f"{rings[-1]} facet rings did not close: the periodic triangulation is broken "
                                   "(PeriodicTriangulation.check() says where)")
            self._ring_data = rings[:-1]
        return self._ring_data

    def ring_vertices(self) -> tuple[np.ndarray, np.ndarray]:
        """Every facet's ring of Voronoi vertices in cyclic order, in the facets' order.

        Returns
        -------
        ptr : (F + 1,) int64 ndarray
            Offsets into ``coords``.
        coords : (R, 3) float64 ndarray
            The ring's vertices (circumcentres, length units) in the frame of the facet's cell
            ``i``; coincident circumcentres (cospherical clusters) appear once per tetrahedron.
        """
        fa, fb, fs, ptr, ring, Hr, P2 = self._rings()
        keys = facet_keys(np.stack([fa, fb], axis=1), fs, self._n)
        perm = matching_order(keys, facet_keys(self.facet_pairs, self.facet_shifts, self._n))
        if perm is None:  # pragma: no cover - both list the edge table's facets
            raise RuntimeError("the facet rings and the edge table list different facets: the periodic "
                               "triangulation is broken (PeriodicTriangulation.check() says where)")
        return permute_csr(ptr, Hr, perm)

    def _cell_moments(self):
        """Centroids and gyration tensors, from the facet rings and the integrals of
        :func:`._moments.cell_moments`."""
        if self._moments is None:
            fa, fb, fs, ptr, ring, Hr, P2 = self._rings()
            n = self._n
            F, R = fa.shape[0], ring.shape[0]
            # the rings laid out for the kernels of ._moments: ring k's vertex is Hr[k], facet f's
            # centres are rows 2 f, 2 f + 1 of P2
            ident = np.arange(R, dtype=np.int64)
            f2 = np.arange(0, 2 * F, 2, dtype=np.int64)
            idx2 = np.empty(2 * F, dtype=np.int64)
            idx2[0::2] = fa
            idx2[1::2] = fb
            avec, area, cen, _ = _moments.facet_geometry(P2, Hr, ident, f2, f2 + 1, ptr, ident)
            mesh = Mesh(P2, idx2, np.zeros((0, 4), dtype=np.int64), Hr, np.zeros((0, 3, 3)), ident)
            facets = Facets(f2, f2 + 1, ptr, ident, avec, area, cen)
            cen, gyr = _moments.centroids_and_gyration(self._points, mesh, facets, n, self._zero_tol)
            self._moments = (_readonly(cen), _readonly(gyr))
        return self._moments

    def gradient(self, volume_weights=None, area_weights=None, facet_weights=None) -> np.ndarray:
        """Gradient (N, 3) of ``sum_i wv_i v_i + sum_i ws_i s_i + sum_f wf_f a_f``, as
        :meth:`Tessellation.gradient <hitgeom.geometry.Tessellation.gradient>` (forces of an
        energy are minus the gradient with its weights, ``hitgeom.sim.energy_of``).

        Parameters
        ----------
        volume_weights, area_weights : (N,) array_like, optional
        facet_weights : (F,) array_like, optional
        """
        n, f = self._n, self.n_facets

        wv = as_weights(volume_weights, n, "volume_weights")
        ws = as_weights(area_weights, n, "area_weights")
        wf = as_weights(facet_weights, f, "facet_weights")
        self._require_current()
        return PV.face_gradient(self._tri, self._table, self._zero_tol, wv, ws, wf, n)

    def _require_current(self) -> None:
        if self._owner.version != self._version:
            raise RuntimeError("the periodic triangulation has been repaired since this tessellation was made: "
                               "take gradients, centroids and gyration tensors before the next step")

    def __repr__(self) -> str:
        return f"<PeriodicVoronoi of {self.n_cells} cells, {self.n_facets} facets>"


class PeriodicEngine:
    """An engine for :func:`hitgeom.sim.step` on the periodic triangulation: what a run with
    ``SimParams(engine="periodic")`` steps with.

    ``tessellate(points)`` returns the :class:`PeriodicVoronoi` of the points from a kept
    triangulation, repaired by flips or, where they fail, rebuilt (:meth:`PeriodicTriangulation.update`),
    so every result is a fresh build's. Where the points have no periodic triangulation of the
    originals (small or degenerate boxes) it hands over to a
    :class:`~hitgeom.geometry.kinetic.KineticTriangulation` for good.

    Two triangulations are kept: the latest step's and the one before. Where the dynamics
    oscillates with period two (an Euler step that overshoots the cusps of the energy at
    degenerate vertices goes back and forth between two topologies: at the interface from
    sigma ~ 0.5 at dt = 0.0025, and in the melted bulk at dt = 0.01), the triangulation of two
    steps back is the closer one, and repairing it takes a fraction of the flips (N = 512,
    sigma = 2.4, dt = 0.0025: 107 flips instead of 606 per step). With ``alternate="auto"`` the
    engine repairs whichever of the two has needed fewer flips, trying the other after 2, 4, 8
    ... steps and then every ``PROBE_EVERY`` steps (with a copy of the latest triangulation,
    where it has been repairing that one). Both end at the same Delaunay triangulation; only the order of the facets, and
    so the last bits of sums over them, depends on the choice, which depends only on the points
    since the last :meth:`reset`.

    Parameters
    ----------
    box : float or (3,) array_like of float
    alternate : {"auto", "always", "never"}, optional
        Which kept triangulation each step repairs: chosen by the flips it took (default
        ``ALTERNATE``), always the one of two steps back, or always the latest.

    Attributes
    ----------
    tri : PeriodicTriangulation or None
        The triangulation of the last call's points (None before the first call, or once
        handed over).
    counters : dict
        ``steps``, ``repairs`` (steps mended by flips and local re-triangulation),
        ``full_rebuilds`` (fresh builds, the first one included, the image-shell engine's once
        handed over), ``local_rebuilds`` (regions re-triangulated where flips could not mend the
        triangulation), ``handed_over`` (steps done by the image-shell engine) and ``flips``: the
        keys :class:`hitgeom.sim.Simulation` logs, as for
        :class:`~hitgeom.geometry.kinetic.KineticTriangulation`; also ``bisections`` (moves
        split in halves because a re-triangulation failed) and ``from_previous`` (steps that
        repaired the triangulation of two steps back).
    reasons : dict
        Why repairs failed (``inverted``, ``stuck``, ``capacity``: see
        :meth:`PeriodicTriangulation.repair`), counted per failed step.
    last_flips : int
        Flips of the last call.
    """

    def __init__(self, box, *, alternate: str = ALTERNATE):
        if alternate not in ("auto", "always", "never"):
            raise ValueError(f"alternate must be 'auto', 'always' or 'never'; got {alternate!r}")
        self.box = as_box(box)
        self.alternate = alternate
        self.tri = None
        self._fallback = None
        self.counters = {"steps": 0, "repairs": 0, "full_rebuilds": 0, "local_rebuilds": 0, "bisections": 0,
                         "handed_over": 0, "flips": 0, "from_previous": 0}
        self.reasons = {}
        self.last_flips = 0
        self._reset_choice()

    def _reset_choice(self) -> None:
        self._previous = None  # the triangulation of the step before tri's, where kept
        self._from_previous = self.alternate == "always"  # what the steps repair
        self._mean = {False: 0.0, True: 0.0}  # running mean of the flips of each choice
        self._count = {False: 0, True: 0}
        # steps between tries of the other choice: 2, 4, 8 ... up to PROBE_EVERY, so that a run
        # settles early (the first repair keeps a copy and the second tries it)
        self._interval = 1
        self._since_probe = 1

    def reset(self) -> None:
        """Forget the kept triangulations: the next call builds afresh, so what follows depends
        only on the points from here on (as :meth:`KineticTriangulation.reset`; a run resets at
        every checkpoint, which keeps a resumed run bit for bit the same)."""
        self.tri = None
        self._reset_choice()
        if self._fallback is not None:
            self._fallback.reset()

    def tessellate(self, points, *, gradients: bool = False):
        """The Voronoi tessellation of ``points`` (:class:`PeriodicVoronoi`, or a
        :class:`~hitgeom.geometry.Tessellation` once handed over). ``gradients`` is accepted for
        the kinetic engine's signature; the periodic tessellation computes its gradient on call."""
        self.counters["steps"] += 1
        self.last_flips = 0
        if self._fallback is not None:
            return self._handed_over(points, gradients)
        if self.tri is not None and self.tri.n_points == len(points):
            use_previous = self._choose()
            target = self._previous if use_previous else self.tri
            if not use_previous:
                # a copy of the latest where the next step repairs (or tries) it as the previous
                keep = self.alternate != "never" and (self._from_previous or self._since_probe >= self._interval)
                self._previous = self.tri.copy() if keep else None
            ok, flips = self._repair(target, points)
            self._record(use_previous, flips)
            if use_previous:
                self.counters["from_previous"] += 1
                self._previous = self.tri if ok else None
                self.tri = target
            if ok:
                self.counters["repairs"] += 1
                return self.tri.voronoi()
            self.reasons[target.last_status] = self.reasons.get(target.last_status, 0) + 1
        self.tri = PeriodicTriangulation.from_points(points, self.box)
        self._previous = None
        if self.tri is None:
            from .kinetic import KineticTriangulation

            self._fallback = KineticTriangulation(self.box)
            return self._handed_over(points, gradients)
        self.counters["full_rebuilds"] += 1
        return self.tri.voronoi()

    def _choose(self) -> bool:
        """Whether this step repairs the triangulation of two steps back."""
        self._since_probe += 1
        if self._previous is None or self.alternate == "never":
            return False
        if self.alternate == "always":
            return True
        if self._since_probe > self._interval:  # try the choice not taken
            self._since_probe = 0
            self._interval = min(2 * self._interval, PROBE_EVERY)
            return not self._from_previous
        return self._from_previous

    def _repair(self, tri: PeriodicTriangulation, points) -> tuple[bool, int]:
        """Repair ``tri`` for ``points``, counting its flips, local repairs and bisections."""
        c = tri.counters
        before = c["flips"], c["local_repairs"], c["bisections"]
        ok = tri.repair(points)
        flips = c["flips"] - before[0]
        self.last_flips = flips
        self.counters["flips"] += flips
        self.counters["local_rebuilds"] += c["local_repairs"] - before[1]
        self.counters["bisections"] += c["bisections"] - before[2]
        return ok, flips

    def _record(self, from_previous: bool, flips: int) -> None:
        """Update the running mean of the flips of the choice just made, and the choice."""
        self._count[from_previous] += 1
        # the mean of the first few, then a running mean of the last few
        self._mean[from_previous] += max(0.25, 1.0 / self._count[from_previous]) * (flips - self._mean[from_previous])
        if self.alternate != "auto" or 0 in self._count.values():
            return
        self._from_previous = self._mean[True] < ALTERNATE_GAIN * self._mean[False]

    def _handed_over(self, points, gradients):
        fb = self._fallback
        before = fb.counters["full_rebuilds"], fb.counters["local_rebuilds"]
        tess = fb.tessellate(points, gradients=gradients)
        self.counters["handed_over"] += 1
        self.counters["full_rebuilds"] += fb.counters["full_rebuilds"] - before[0]
        self.counters["local_rebuilds"] += fb.counters["local_rebuilds"] - before[1]
        self.last_flips = fb.last_flips
        self.counters["flips"] += fb.last_flips
        return tess
