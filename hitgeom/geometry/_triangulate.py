"""Periodic Delaunay triangulation: Qhull on the points plus a verified shell of images."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.spatial import Delaunay, QhullError

from . import _bowyer_watson as BW
from . import _simplex, _verify
from ._arrays import Presence, Region, Spheres
from ._images import image_shell
from ._validate import GeometryError, find_coincident

#: Relative volume below which a tetrahedron counts as flat (6 V <= tol * longest_edge^3).
FLAT_TOL = 1e-10
#: Qhull options tried in turn; the joggled one only if the exact one reports a precision error.
QHULL_OPTIONS = ("Qbb Qz", "Qbb QJ")
#: Initial image padding, in mean point spacings; grown by GROWTH until the triangulation
#: verifies. Delaunay neighbours of Poisson points near the box faces reach 2.2-2.5 spacings
#: and grow slowly with N (the extreme of more boundary cells). Measured first widths that
#: verify: N = 512, 8 seeds: 2.25 (7), 2.5 (1); N = 4096, 9 seeds: 2.25 (5), 2.5 (3), 2.75 (1);
#: N = 32768: 2.5. Every failed width costs a whole Qhull run, so large N starts wider.
INITIAL_WIDTH = 2.25
LARGE_N = 2048
INITIAL_WIDTH_LARGE_N = 2.75
GROWTH = 0.25
MAX_TRIES = 24


@dataclass(frozen=True)
class Triangulation:
    """The Delaunay triangulation of a periodic point set, as needed by the Voronoi kernels."""

    P: np.ndarray  # (M, 3) extended points
    idx: np.ndarray  # (M,) original index
    shifts: np.ndarray  # (M, 3) image shift
    S: np.ndarray  # (K, 4) tetrahedra
    NB: np.ndarray  # (K, 4) neighbours
    H: np.ndarray  # (K, 3) circumcentres (NaN for flat)
    U: np.ndarray  # (K, 3, 3) circumcentre Jacobian vectors
    src: np.ndarray  # (K,) tetrahedron whose circumcentre each tetrahedron uses
    width: float  # padding used
    n_flat: int  # flat tetrahedra mapped onto a neighbour
    method: str  # "bowyer-watson" or "qhull <options>"
    n_added_images: int = 0  # images added beyond the padding (Bowyer-Watson path)


def _qhull(P: np.ndarray, points: np.ndarray, box: np.ndarray, options=QHULL_OPTIONS):
    last_error = None
    for opts in options:
        try:
            tri = Delaunay(P, qhull_options=opts)
        except QhullError as exc:  # precision trouble on degenerate input: try the next option
            last_error = exc
            continue
        S = np.ascontiguousarray(tri.simplices, dtype=np.int64)
        used = np.zeros(len(P), dtype=bool)
        used[S.ravel()] = True
        n = points.shape[0]
        if not used[:n].all():
            missing = int(np.flatnonzero(~used[:n])[0])
            spacing = float(np.prod(box) / n) ** (1.0 / 3.0)
            hit = find_coincident(points, box, 1e-7 * spacing)
            if hit is not None:
                i, j, d = hit
                raise GeometryError(
                    f"points {i} and {j} coincide (periodic distance {d:.3g}): each cell needs "
                    "its own centre; remove duplicates, e.g. with np.unique(points, axis=0)"
                )
            raise GeometryError(
                f"point {missing} was dropped by the triangulation (it nearly coincides with "
                "another point): remove near-duplicate points"
            )
        return S, np.ascontiguousarray(tri.neighbors, dtype=np.int64), f"qhull {opts}"
    raise GeometryError(f"the Delaunay triangulation failed on these points: {last_error}")


def _grid(box: np.ndarray, n: int) -> np.ndarray:
    spacing = (np.prod(box) / n) ** (1.0 / 3.0)
    return np.maximum(1, np.floor(box / spacing)).astype(np.int64)


NO_TABLE = np.zeros((0, 1), dtype=np.bool_)
NO_RADII = np.zeros(0)
IDENTITY = np.zeros(0, dtype=np.int64)  # as ``src``: every tetrahedron uses its own circumcentre

#: image padding of the Bowyer-Watson path, in mean spacings: thin, since the left-out images
#: that turn out to be Delaunay neighbours are found and inserted afterwards
BW_WIDTH = 1.25
BW_MAX_ROUNDS = 20
#: the super-tetrahedron's vertices lie this many extents of the point cloud away
BW_SUPER = 20.0


def _finish(P, idx, shifts, S, NB, H, U, src, width, method, n_added=0) -> Triangulation:
    return Triangulation(
        P=P, idx=idx, shifts=shifts, S=S, NB=NB, H=H, U=U, src=src, width=width,
        n_flat=int(np.count_nonzero(src != np.arange(len(S)))), method=method, n_added_images=n_added,
    )


@njit(cache=True)
def _strip_super(S, NB, n_tets, n):
    """Keep the tetrahedra with an original vertex (4 .. 4 + n - 1) and none on the
    super-vertices 0..3, renumbering vertices from 0; neighbours left out become -1.

    Every Voronoi facet of an original cell is the ring around an edge from an original point,
    and every tetrahedron of that ring has the original as a vertex, so the rings are complete;
    the tetrahedra between images only (a third of them at N = 512) are not needed."""
    remap = np.full(n_tets, -1, dtype=np.int64)
    m = 0
    hi = 4 + n
    for t in range(n_tets):
        a, b, c, d = S[t, 0], S[t, 1], S[t, 2], S[t, 3]
        if a >= 4 and b >= 4 and c >= 4 and d >= 4 and (a < hi or b < hi or c < hi or d < hi):
            remap[t] = m
            m += 1
    S2 = np.empty((m, 4), dtype=np.int64)
    NB2 = np.empty((m, 4), dtype=np.int64)
    for t in range(n_tets):
        r = remap[t]
        if r < 0:
            continue
        for k in range(4):
            S2[r, k] = S[t, k] - 4
            n = NB[t, k]
            NB2[r, k] = remap[n] if n >= 0 else -1
    return S2, NB2


@dataclass
class BWState:
    """The live Bowyer-Watson triangulation of the extended set, super-vertices 0..3 included
    (what a kinetic tessellation keeps between steps)."""

    V: np.ndarray  # (4 + M, 3) super-vertices then the extended points
    idx: np.ndarray  # (M,) original index of every extended point
    shifts: np.ndarray  # (M, 3) image shifts
    S: np.ndarray  # (cap, 4) tetrahedra, rows 0 .. n_tets-1 alive
    NB: np.ndarray
    C: np.ndarray  # circumcentres
    R2: np.ndarray  # squared circumradii
    n_tets: int
    last: int
    lo: np.ndarray  # padded region at build time
    hi: np.ndarray
    width: float
    n_points: int  # the originals: extended points 0 .. n_points - 1 (V rows 4 ..)
    n_added: int = 0


def check_state(st: BWState, points, box, present: bool, table=NO_TABLE, layers: int = 0,
                lo=None, hi=None, nc=None):
    """The circumsphere verification of a live state (see ``_verify.shell_violations``); ``nc`` is
    the search grid, ``_grid(box, n)`` unless given."""
    n = points.shape[0]
    nc = _grid(box, n) if nc is None else nc
    spheres = Spheres(st.V, st.S[: st.n_tets], st.C[: st.n_tets], IDENTITY, st.R2[: st.n_tets])
    region = Region(points, box, nc, st.lo if lo is None else lo, st.hi if hi is None else hi)
    return _verify.shell_violations(spheres, region, 4, n, int(max(64, 8 * nc.prod())),
                                    Presence(bool(present), table, int(layers)))


def insert_images(st: BWState, points, box, rows) -> bool:
    """Insert images (original index, shift x, y, z) into a live state; False on failure."""
    new_arr = np.asarray(rows, dtype=np.int64).reshape(-1, 4)
    pos = points[new_arr[:, 0]] + box * new_arr[:, 1:]
    first_new = len(st.V)
    st.V = np.ascontiguousarray(np.concatenate([st.V, pos]))
    st.idx = np.concatenate([st.idx, new_arr[:, 0]])
    st.shifts = np.ascontiguousarray(np.concatenate([st.shifts, new_arr[:, 1:]]))
    if st.n_tets + 8 * len(new_arr) + 64 > st.S.shape[0]:
        return False
    # the walk starts where the last insertion ended, unless flips have since freed that slot
    start = st.last if st.last < st.n_tets else 0
    status, st.n_tets, st.last = BW.insert(st.V, np.arange(first_new, len(st.V)), st.S, st.NB, st.C, st.R2,
                                           st.n_tets, start)
    st.n_added += len(new_arr)
    return status == BW.OK


def build_bowyer_watson(points: np.ndarray, box: np.ndarray) -> BWState | None:
    """Numba Bowyer-Watson on a thin image shell, then the left-out images that the verification
    finds inside circumspheres are inserted until none is. None when its floating-point
    predicates could have produced an invalid triangulation (degenerate input) or the result
    does not verify."""
    n = points.shape[0]
    spacing = float(np.prod(box) / n) ** (1.0 / 3.0)
    width = BW_WIDTH * spacing
    P, idx, shifts, lo, hi = image_shell(points, box, width)
    centre = 0.5 * (lo + hi)
    extent = float((hi - lo).max())
    sup = centre + BW_SUPER * extent * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    V = np.ascontiguousarray(np.concatenate([sup, P]))
    cap = 9 * len(V) + 1024
    S, NB, C, R2 = BW.init(V, 0, cap)
    order = BW.morton_order(P, lo, hi - lo, 10) + 4
    status, n_tets, last = BW.insert(V, order, S, NB, C, R2, 1, 0)
    if status != BW.OK:
        return None
    st = BWState(V=V, idx=idx, shifts=shifts, S=S, NB=NB, C=C, R2=R2, n_tets=n_tets, last=last,
                 lo=lo, hi=hi, width=width, n_points=n)
    # the first check searches only the spheres that reach beyond the padding; once the left-out
    # images are in, the full check searches every sphere around an original for any point of the
    # periodic set, present or not, so the stars are Delaunay whatever the predicates did
    added: set[tuple[int, int, int, int]] = set()
    full = False
    for _ in range(BW_MAX_ROUNDS):
        n_bad, n_fatal, missing = check_state(st, points, box, full)
        if n_fatal:
            return None
        if n_bad == 0:
            if full:
                # tetrahedra along a Morton curve: the passes over rings and faces hit the cache
                renum = BW.reorder(st.V, st.S, st.NB, st.C, st.R2, st.n_tets, st.lo, st.hi - st.lo)
                st.last = int(renum[st.last])
                return st
            full = True
            continue
        rows = [tuple(int(v) for v in row) for row in np.unique(missing, axis=0)]
        new = [row for row in rows if row not in added]
        if not new:
            return None  # only present images reported: a rounding-level near-tie, let Qhull decide
        added.update(new)
        if not insert_images(st, points, box, new):
            return None
        full = True
    return None


def triangulation_of(st: BWState) -> Triangulation:
    """The Triangulation of a live Bowyer-Watson state: its tetrahedra around the originals
    (see :func:`_strip_super`)."""
    S2, NB2 = _strip_super(st.S, st.NB, st.n_tets, st.n_points)
    P = st.V[4:].copy()  # the live state moves its points in place: a tessellation keeps its own
    H, U, D, E = _simplex.circumcentres(P, S2)
    src = _simplex.flat_sources(S2, NB2, D, E, FLAT_TOL)
    return _finish(P, st.idx, st.shifts, S2, NB2, H, U, src, st.width, "bowyer-watson", st.n_added)


def triangulate_bowyer_watson(points: np.ndarray, box: np.ndarray) -> Triangulation | None:
    """The fast path (see :func:`build_bowyer_watson`); None where Qhull must take over."""
    st = build_bowyer_watson(points, box)
    return None if st is None else triangulation_of(st)


def triangulate(points: np.ndarray, box: np.ndarray, method: str = "auto") -> Triangulation:
    """Delaunay triangulation of wrapped ``points`` in the periodic ``box``.

    ``method`` is "auto" (hitgeom's Bowyer-Watson, falling back to Qhull where it cannot vouch
    for its result) or "qhull".
    """
    if method not in ("auto", "qhull"):
        raise ValueError(f"method must be 'auto' or 'qhull'; got {method!r}")
    if method == "auto":
        tri = triangulate_bowyer_watson(points, box)
        if tri is not None:
            return tri
    return triangulate_qhull(points, box)


def triangulate_qhull(points: np.ndarray, box: np.ndarray) -> Triangulation:
    """Delaunay triangulation of wrapped ``points`` in the periodic ``box`` by Qhull.

    The padding of periodic images starts at INITIAL_WIDTH mean spacings and grows until every
    tetrahedron with an original vertex has a circumsphere free of the left-out images, which
    makes the star of every original point exactly that of the infinite periodic set.
    """
    n = points.shape[0]
    spacing = float(np.prod(box) / n) ** (1.0 / 3.0)
    width = (INITIAL_WIDTH if n < LARGE_N else INITIAL_WIDTH_LARGE_N) * spacing
    nc = _grid(box, n)
    max_cells = int(max(64, 8 * nc.prod()))
    for _ in range(MAX_TRIES):
        P, idx, shifts, lo, hi = image_shell(points, box, width)
        S, NB, opts = _qhull(P, points, box)
        H, U, D, E = _simplex.circumcentres(P, S)
        src = _simplex.flat_sources(S, NB, D, E, FLAT_TOL)
        n_bad, _, _ = _verify.shell_violations(Spheres(P, S, H, src, NO_RADII), Region(points, box, nc, lo, hi),
                                               0, n, max_cells, Presence(False, NO_TABLE, 0))
        # an original on the hull of the extended set (a void in the padding, as when all points
        # of a tiny box sit at one end) has an open star that no circumsphere test can see
        open_star = bool(((S < n).any(axis=1) & (NB < 0).any(axis=1)).any())
        if n_bad == 0 and not open_star:
            return _finish(P, idx, shifts, S, NB, H, U, src, width, opts)
        width += GROWTH * spacing
    raise GeometryError(  # pragma: no cover - would need a pathological point set
        f"could not build a verified periodic triangulation (image padding grew to {width:.3g})"
    )
