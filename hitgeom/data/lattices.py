"""Lattices and random configurations at unit mean cell volume, in periodic boxes.

Every function returns ``(points, box)``: an (N, 3) float array and the (3,) box side lengths,
with ``box.prod() == N`` (mean cell volume 1, so lengths are in units of l0).
"""

from __future__ import annotations

import numpy as np


def _check_reps(name: str, n) -> tuple[int, int, int]:
    reps = np.broadcast_to(np.asarray(n), (3,))
    if not np.issubdtype(reps.dtype, np.integer) or np.any(reps < 1):
        raise ValueError(f"{name} repetitions must be positive integers; got {np.asarray(n).tolist()}")
    return tuple(int(v) for v in reps)


def _tile(basis: np.ndarray, cell: np.ndarray, reps: tuple[int, int, int]):
    grid = np.stack(np.meshgrid(*[np.arange(r) for r in reps], indexing="ij"), axis=-1).reshape(-1, 3)
    pts = (grid[:, None, :] + basis[None, :, :]).reshape(-1, 3) * cell
    box = cell * np.array(reps, dtype=float)
    # scale to unit mean volume
    scale = (len(pts) / np.prod(box)) ** (1.0 / 3.0)
    return np.ascontiguousarray(pts * scale), box * scale


def simple_cubic(n=4):
    """Simple cubic lattice of n^3 (or nx*ny*nz) points; Voronoi cells are unit cubes (s = 6)."""
    return _tile(np.zeros((1, 3)), np.ones(3), _check_reps("simple_cubic", n))


def bcc(n=4):
    """Body-centred cubic lattice, 2 n^3 points; cells are truncated octahedra (s = 5.3147)."""
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]])
    return _tile(basis, np.ones(3), _check_reps("bcc", n))


def fcc(n=3):
    """Face-centred cubic lattice, 4 n^3 points; cells are rhombic dodecahedra (s = 5.3454)."""
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])
    return _tile(basis, np.ones(3), _check_reps("fcc", n))


def hexagonal_prisms(n=(3, 2, 3)):
    """Stacked hexagonal prisms: a simple hexagonal lattice with unit hexagon area and unit
    height (s = 5.7224). ``n = (nx, ny, nz)`` rectangular cells of two points each, so
    N = 2 nx ny nz; the interface normal of the prism stack is z."""
    nx, ny, nz = _check_reps("hexagonal_prisms", n)
    a = np.sqrt(2.0 / np.sqrt(3.0))  # triangular lattice spacing giving unit hexagon area
    cell = np.array([a, a * np.sqrt(3.0), 1.0])
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0]])
    pts, box = _tile(basis, cell, (nx, ny, nz))
    return pts, box


def hcp(n=(3, 2, 2)):
    """Hexagonal close packed lattice: ``n = (nx, ny, nz)`` orthorhombic cells of four points,
    N = 4 nx ny nz, layers stacked ABAB along z."""
    nx, ny, nz = _check_reps("hcp", n)
    c = np.sqrt(8.0 / 3.0)
    cell = np.array([1.0, np.sqrt(3.0), c])
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 1.0 / 6.0, 0.5], [0.0, 2.0 / 3.0, 0.5]])
    return _tile(basis, cell, (nx, ny, nz))


def random_points(n: int, *, seed=None, box=None):
    """``n`` uniform random (Poisson) points in a cube of volume n (or the given box).

    Parameters
    ----------
    n : int
        Number of points.
    seed : int or numpy.random.Generator, optional
    box : float or (3,) array_like, optional
        Box side lengths; default a cube of side n^(1/3).
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer; got {n}")
    rng = np.random.default_rng(seed)
    b = np.full(3, float(n) ** (1.0 / 3.0)) if box is None else np.broadcast_to(np.asarray(box, float), (3,)).copy()
    return rng.uniform(0.0, 1.0, (int(n), 3)) * b, b
