"""A kinetic periodic Delaunay triangulation: kept between steps and repaired by flips.

:class:`KineticTriangulation` holds the live Bowyer-Watson state of the extended (imaged) point
set. For new positions it moves every image with its original, repairs the triangulation with
bistellar flips (:mod:`._flips`: first the flips that turn inverted slivers right again, then
the Delaunay flips), re-triangulates the regions that flips cannot mend (an inverted
tetrahedron no single flip mends, a stuck face: :mod:`._local`) and inserts images that have become Delaunay
neighbours. After the repair every face — those on the super-vertices included — is locally
Delaunay and every tetrahedron positively oriented, so the triangulation of the extended set is
its Delaunay triangulation (the Delaunay lemma); what is left to verify is that no periodic image
outside the extended set lies in a circumsphere around an original, which the grid search of a
fresh build checks for the spheres that reach beyond the image padding. Whatever still fails — a local re-triangulation
that does not fit, a point that moved further than the image padding allows — triggers a full
rebuild, so the result is always the triangulation a fresh build would give.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _bowyer_watson as BW
from . import _flips as FL
from . import _local as LR
from ._grid import wrap_points
from ._memory import retain_freed_memory
from ._triangulate import (
    Triangulation,
    _grid,
    build_bowyer_watson,
    check_state,
    insert_images,
    triangulate,
    triangulation_of,
)
from ._validate import as_points, wrap
from .tessellation import Tessellation

#: points may drift this many mean spacings from where the last rebuild put them. The image
#: check searches every circumsphere within the largest drift of the padding's edge, so its cost
#: grows with the drift (N = 512 bilayer: 0.35 ms per step at 0.1 spacing, 0.8 ms at 0.6); a
#: rebuild (~5 ms there) every few hundred steps is cheaper.
DRIFT_LIMIT = 0.3
#: repairs between two renumberings of the tetrahedra along a Morton curve, as after a build
REORDER_EVERY = 25
#: damaged regions re-triangulated per step at most (each followed by more flips)
MAX_LOCAL = 16
#: after k repairs in a row failed, the next 2^(k-1) - 1 steps (at most this many) rebuild
#: without trying: where repairs keep failing (slivers at a tense interface) the engine costs
#: what a fresh build costs instead of a failed repair plus a fresh build
MAX_BACKOFF = 31


@njit(cache=True)
def _follow(points, X, X0, box):
    """Move the followed positions ``X`` (in place) to ``points`` by the nearest periodic
    displacement; returns the largest drift from ``X0`` along any axis."""
    drift = 0.0
    for i in range(X.shape[0]):
        for d in range(3):
            step = points[i, d] - X[i, d]
            step -= box[d] * np.round(step / box[d])
            X[i, d] += step
            drift = max(drift, abs(X[i, d] - X0[i, d]))
    return drift


@njit(cache=True)
def _place_images(V, X, idx, shifts, box):
    """Every extended point (rows 4.. of ``V``) at its original's position plus its shift."""
    for m in range(idx.shape[0]):
        for d in range(3):
            V[4 + m, d] = X[idx[m], d] + shifts[m, d] * box[d]


@njit(cache=True)
def _presence(X, box, idx, shifts):
    """The followed positions wrapped into the box (``xw``, with ``w`` boxes taken off) and which
    of their periodic images the extended set holds: ``table[i, code(s)]`` for the image of
    original i at shift s relative to ``xw`` (codes in a cube of 2 layers + 1 shifts a side)."""
    n = X.shape[0]
    xw, w = wrap_points(X, box)
    layers = 0
    for m in range(idx.shape[0]):
        for d in range(3):
            layers = max(layers, abs(shifts[m, d] + w[idx[m], d]))
    layers += 1
    width = 2 * layers + 1
    table = np.zeros((n, width**3), dtype=np.bool_)
    for m in range(idx.shape[0]):
        i = idx[m]
        s0 = shifts[m, 0] + w[i, 0] + layers
        s1 = shifts[m, 1] + w[i, 1] + layers
        s2 = shifts[m, 2] + w[i, 2] + layers
        table[i, (s0 * width + s1) * width + s2] = True
    return xw, w, table, layers


class KineticTriangulation:
    """Periodic Delaunay triangulation of moving points in a fixed box.

    Parameters
    ----------
    box : (3,) array_like

    Attributes
    ----------
    counters : dict
        ``steps``, ``flips`` (total), ``inserted_images``, ``full_rebuilds`` (the first build
        included), ``qhull_rebuilds``, ``local_rebuilds`` (damaged regions re-triangulated),
        ``unfolded`` (tetrahedra the move turned inside out that one flip mended, counted in
        ``flips`` too).
    reasons : dict
        Why repairs gave up: ``drift``, ``local:k`` (a local re-triangulation failed with
        status k of :mod:`._local`), ``flips:3`` / ``flips:4`` (stuck or out of capacity
        without a region to re-triangulate), ``local-rounds``, ``check``, ``insert``,
        ``rounds``. Steps rebuilt without a try
        (back-off after repeated failures, see ``MAX_BACKOFF``) count as ``skipped``.
    last_flips : int
        Flips of the last call.

    Examples
    --------
    >>> from hitgeom import data
    >>> from hitgeom.geometry.kinetic import KineticTriangulation
    >>> p, box = data.random_points(64, seed=0)
    >>> kt = KineticTriangulation(box)
    >>> t0 = kt.tessellate(p)
    >>> t1 = kt.tessellate(p + 0.001)   # repaired, not rebuilt
    >>> kt.counters["full_rebuilds"]
    1
    """

    def __init__(self, box):
        retain_freed_memory()  # per-step arrays stay paged in (see ._memory)
        self.box = np.asarray(box, float).reshape(3)
        self.state = None
        self.counters = {"steps": 0, "flips": 0, "inserted_images": 0, "full_rebuilds": 0, "qhull_rebuilds": 0,
                         "local_rebuilds": 0, "unfolded": 0}
        self.reasons = {}
        self.last_flips = 0
        self._streak = 0
        self._skip = 0
        self._work = None
        self._stamp = 0
        self._since_order = 0

    def reset(self) -> None:
        """Forget the kept triangulation (and the back-off): the next call rebuilds it from
        scratch, and what follows depends only on the points from here on."""
        self.state = None
        self._streak = 0
        self._skip = 0

    def _rebuild(self, points) -> Triangulation:
        self.counters["full_rebuilds"] += 1
        self._since_order = 0  # a build leaves its tetrahedra in Morton order
        self.X = np.array(points, float)
        self.X0 = self.X.copy()
        self.state = build_bowyer_watson(self.X, self.box)
        self.spacing = float(np.prod(self.box) / len(points)) ** (1.0 / 3.0)
        self._grid = _grid(self.box, len(points))  # of the image check's searches
        if self.state is None:
            self.counters["qhull_rebuilds"] += 1
            return triangulate(self.X, self.box, "qhull")
        return triangulation_of(self.state)

    def _advance(self, points) -> bool:
        st, box = self.state, self.box
        drift = _follow(np.ascontiguousarray(points, dtype=np.float64), self.X, self.X0, box)
        if drift > DRIFT_LIMIT * self.spacing:
            return self._why("drift")
        _place_images(st.V, self.X, st.idx, st.shifts, box)
        status = self._repair()
        if status != FL.OK:
            return self._why(status)
        lo, hi = st.lo + drift, st.hi - drift
        for _ in range(4):
            # images are looked up by their shift relative to the wrapped originals
            xw, w, table, layers = _presence(self.X, box, st.idx, st.shifts)
            n_bad, n_fatal, missing = check_state(st, xw, box, False, table, layers, lo, hi, self._grid)
            if n_fatal:
                return self._why("check")
            if n_bad == 0:
                self._renumber()
                return True
            rows = np.unique(missing, axis=0)
            rows[:, 1:] -= w[rows[:, 0]]  # back to shifts of the unwrapped originals
            if not insert_images(st, self.X, box, rows):
                return self._why("insert")
            self.counters["inserted_images"] += len(rows)
        return self._why("rounds")

    def _renumber(self) -> None:
        """Every REORDER_EVERY repairs, put the tetrahedra back in Morton order: flips scatter
        the new ones over the slots, and the passes over rings and faces then miss the cache."""
        self._since_order += 1
        if self._since_order < REORDER_EVERY:
            return
        st = self.state
        renum = BW.reorder(st.V, st.S, st.NB, st.C, st.R2, st.n_tets, st.lo, st.hi - st.lo)
        st.last = int(renum[st.last]) if st.last < len(renum) else 0
        self._since_order = 0

    def _repair(self):
        """Flip the moved triangulation Delaunay; where flips give up, re-triangulate the damaged
        region and flip on from its tetrahedra. Returns FL.OK or why it failed (a string)."""
        st = self.state
        start = np.empty(0, dtype=np.int64)
        max_flips = 20 * len(self.X) + 1000
        for _ in range(MAX_LOCAL):
            status, st.n_tets, flips, unfolded, damaged = FL.repair(st.V, st.S, st.NB, st.C, st.R2, st.n_tets,
                                                                    max_flips, start)
            self.last_flips += flips
            self.counters["flips"] += flips
            self.counters["unfolded"] += unfolded
            if status == FL.OK:
                return FL.OK
            if len(damaged) == 0:
                return f"flips:{status}"
            tmark, vmark, smark = self._workspace()
            local, st.n_tets, start, self._stamp = LR.retriangulate(st.V, st.S, st.NB, st.C, st.R2, st.n_tets,
                                                                    damaged, tmark, vmark, smark, self._stamp + 2)
            if local != LR.OK:
                return f"local:{local}"
            self.counters["local_rebuilds"] += 1
        return "local-rounds"

    def _workspace(self):
        """The marks of the local re-triangulation, sized to the live state (images inserted
        since the rebuild grow the vertices)."""
        st = self.state
        if self._work is None or len(self._work[0]) < st.S.shape[0] or len(self._work[1]) < len(st.V):
            self._work = LR.workspace(st.S.shape[0], len(st.V) + 256)
            self._stamp = 0
        return self._work

    def _why(self, reason: str) -> bool:
        self.reasons[reason] = self.reasons.get(reason, 0) + 1
        return False

    def triangulate(self, points) -> Triangulation:
        """The Delaunay triangulation of the periodic set of ``points`` (wrapped or not)."""
        self.counters["steps"] += 1
        self.last_flips = 0
        if self.state is not None and self._skip > 0:
            self._skip -= 1
            self._why("skipped")
            return self._rebuild(wrap(as_points(points), self.box))
        if self.state is None or len(points) != len(self.X):
            return self._rebuild(wrap(as_points(points), self.box))
        if not self._advance(points):
            self._streak += 1
            self._skip = min(2 ** (self._streak - 1) - 1, MAX_BACKOFF)
            return self._rebuild(wrap(as_points(points), self.box))
        self._streak = 0
        return triangulation_of(self.state)

    def tessellate(self, points, *, gradients: bool = False) -> Tessellation:
        """The :class:`Tessellation` of ``points``, from the kept triangulation.

        Its ``points`` are the positions in the triangulation's frame: the wrapped positions of
        the last rebuild moved continuously since, so up to DRIFT_LIMIT spacings outside the box;
        facet shifts refer to them. Geometry and forces are those of a fresh build.
        """
        tri = self.triangulate(points)
        frame = self.X if self.state is not None else wrap(as_points(points), self.box)
        t = Tessellation(np.array(frame, dtype=np.float64), self.box, triangulation=tri)  # X moves in place
        if gradients:
            t.compute_gradients()
        return t
