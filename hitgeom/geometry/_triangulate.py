"""Periodic Delaunay triangulation: Qhull on the points plus a verified shell of images."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import Delaunay, QhullError

from . import _kernels as K
from ._images import image_shell
from ._validate import find_coincident

#: Relative volume below which a tetrahedron counts as flat (6 V <= tol * longest_edge^3).
FLAT_TOL = 1e-10
#: Qhull options tried in turn; the joggled one only if the exact one reports a precision error.
QHULL_OPTIONS = ("Qbb Qz", "Qbb Qz QJ")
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
    qhull_options: str


def _qhull(P: np.ndarray, points: np.ndarray, box: np.ndarray):
    last_error = None
    for opts in QHULL_OPTIONS:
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
                raise ValueError(
                    f"points {i} and {j} coincide (periodic distance {d:.3g}): each cell needs "
                    "its own centre; remove duplicates, e.g. with np.unique(points, axis=0)"
                )
            raise ValueError(
                f"point {missing} was dropped by the triangulation (it nearly coincides with "
                "another point): remove near-duplicate points"
            )
        return S, np.ascontiguousarray(tri.neighbors, dtype=np.int64), opts
    raise ValueError(f"the Delaunay triangulation failed on these points: {last_error}")


def _grid(box: np.ndarray, n: int) -> np.ndarray:
    spacing = (np.prod(box) / n) ** (1.0 / 3.0)
    return np.maximum(1, np.floor(box / spacing)).astype(np.int64)


def triangulate(points: np.ndarray, box: np.ndarray) -> Triangulation:
    """Delaunay triangulation of wrapped ``points`` in the periodic ``box``.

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
        H, U, D, E = K.circumcentres(P, S)
        src = K.flat_sources(S, NB, D, E, FLAT_TOL)
        n_bad, _ = K.shell_violations(P, points, box, nc, lo, hi, S, H, src, n, max_cells)
        if n_bad == 0:
            return Triangulation(
                P=P, idx=idx, shifts=shifts, S=S, NB=NB, H=H, U=U, src=src, width=width,
                n_flat=int(np.count_nonzero(src != np.arange(len(S)))), qhull_options=opts,
            )
        width += GROWTH * spacing
    raise ValueError(  # pragma: no cover - would need a pathological point set
        f"could not build a verified periodic triangulation (image padding grew to {width:.3g})"
    )
