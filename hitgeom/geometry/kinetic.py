"""A kinetic periodic Delaunay triangulation: kept between steps and repaired by flips.

:class:`KineticTriangulation` holds the live Bowyer-Watson state of the extended (imaged) point
set. For new positions it moves every image with its original, repairs the triangulation with
bistellar flips (:mod:`._flips`), inserts images that have become Delaunay neighbours, and
verifies the result with the same circumsphere search as a fresh build (present and absent
points of the periodic set alike). Whatever fails — an inverted tetrahedron, a degenerate or
stuck flip, a point that moved further than the image padding allows — triggers a full
rebuild, so the result is always the triangulation a fresh build would give.
"""

from __future__ import annotations

import numpy as np

from . import _flips as FL
from ._triangulate import (Triangulation, build_bowyer_watson, check_state, insert_images, triangulate,
                           triangulation_of)
from ._validate import as_points, wrap
from .tessellation import Tessellation

#: points may drift this many mean spacings from where the last rebuild put them
DRIFT_LIMIT = 1.0
#: a move that would invert a tetrahedron is halved at most this many times
MAX_HALVINGS = 5
#: after k repairs in a row failed, the next 2^(k-1) - 1 steps (at most this many) rebuild
#: without trying: where repairs keep failing (slivers at a tense interface) the engine costs
#: what a fresh build costs instead of a failed repair plus a fresh build
MAX_BACKOFF = 31


class KineticTriangulation:
    """Periodic Delaunay triangulation of moving points in a fixed box.

    Parameters
    ----------
    box : (3,) array_like

    Attributes
    ----------
    counters : dict
        ``steps``, ``flips`` (total), ``inserted_images``, ``full_rebuilds`` (the first build
        included), ``qhull_rebuilds``, ``halvings`` (moves split to save a sliver).
    reasons : dict
        Why repairs gave up: ``drift``, ``flips:1`` (inverted), ``flips:2`` (degenerate),
        ``flips:3`` (stuck), ``check``, ``insert``, ``rounds``. Steps rebuilt without a try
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
        self.box = np.asarray(box, float).reshape(3)
        self.state = None
        self.counters = {"steps": 0, "flips": 0, "inserted_images": 0, "full_rebuilds": 0, "qhull_rebuilds": 0,
                         "halvings": 0}
        self.reasons = {}
        self.last_flips = 0
        self._streak = 0
        self._skip = 0

    def reset(self) -> None:
        """Forget the kept triangulation (and the back-off): the next call rebuilds it from
        scratch, and what follows depends only on the points from here on."""
        self.state = None
        self._streak = 0
        self._skip = 0

    def _rebuild(self, points) -> Triangulation:
        self.counters["full_rebuilds"] += 1
        self.X = np.array(points, float)
        self.X0 = self.X.copy()
        self.state = build_bowyer_watson(self.X, self.box)
        self.spacing = float(np.prod(self.box) / len(points)) ** (1.0 / 3.0)
        if self.state is None:
            self.counters["qhull_rebuilds"] += 1
            return triangulate(self.X, self.box, "qhull")
        return triangulation_of(self.state)

    def _table(self, w):
        st = self.state
        s = st.shifts + w[st.idx]
        layers = int(np.abs(s).max()) + 1
        width = 2 * layers + 1
        table = np.zeros((len(self.X), width**3), dtype=np.bool_)
        code = ((s[:, 0] + layers) * width + s[:, 1] + layers) * width + s[:, 2] + layers
        table[st.idx, code] = True
        return table, layers

    def _advance(self, points) -> bool:
        st, box = self.state, self.box
        d = np.asarray(points, float) - self.X
        d -= box * np.round(d / box)
        self.X = self.X + d
        drift = float(np.abs(self.X - self.X0).max())
        if drift > DRIFT_LIMIT * self.spacing:
            return self._why("drift")
        target = self.X[st.idx] + st.shifts * box
        status = self._move(st.V[4:].copy(), target, 0)
        if status != FL.OK:
            return self._why(f"flips:{status}")
        # images are looked up by their shift relative to the wrapped originals
        w = np.floor(self.X / box).astype(np.int64)
        xw = self.X - w * box
        lo, hi = st.lo + drift, st.hi - drift
        for _ in range(4):
            table, layers = self._table(w)
            n_bad, n_fatal, missing = check_state(st, xw, box, True, table, layers, lo, hi)
            if n_fatal:
                return self._why("check")
            if n_bad == 0:
                return True
            rows = np.unique(missing, axis=0)
            rows[:, 1:] -= w[rows[:, 0]]  # back to shifts of the unwrapped originals
            if not insert_images(st, self.X, box, rows):
                return self._why("insert")
            self.counters["inserted_images"] += len(rows)
        return self._why("rounds")

    def _move(self, start, target, depth) -> int:
        """Move the extended points from ``start`` (where the triangulation is valid) to
        ``target`` and repair; a tetrahedron that would turn inside out on the way (a sliver
        passing through flat) is met by halving the move, up to MAX_HALVINGS times."""
        st = self.state
        st.V[4:] = target
        status, st.n_tets, flips = FL.repair(st.V, st.S, st.NB, st.C, st.R2, st.n_tets, 20 * len(self.X) + 1000)
        self.last_flips += flips
        self.counters["flips"] += flips
        if status == FL.FAIL_INVERTED and depth < MAX_HALVINGS:
            mid = 0.5 * (start + target)
            status = self._move(start, mid, depth + 1)
            if status == FL.OK:
                self.counters["halvings"] += 1
                status = self._move(mid, target, depth + 1)
        return status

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
        t = Tessellation(np.ascontiguousarray(frame), self.box, triangulation=tri)
        if gradients:
            t.compute_gradients()
        return t
