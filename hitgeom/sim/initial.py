"""Initial states of the paper's simulations: positions, types and box at unit mean volume."""

from __future__ import annotations


import numpy as np

from .. import data
from .params import SimParams


def cube_box(n: int) -> np.ndarray:
    """The cubic box of volume n (unit mean cell volume)."""
    return np.full(3, float(n) ** (1.0 / 3.0))


def random_points(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Poisson points in the cube of volume n."""
    box = cube_box(n)
    return rng.uniform(0.0, 1.0, (n, 3)) * box, box


def _best_reps(count: int, cell: np.ndarray):
    """Repetitions (nx, ny, nz) with nx*ny*nz == count whose box is closest to a cube."""
    best, score = None, np.inf
    for nx in range(1, count + 1):
        if count % nx:
            continue
        for ny in range(1, count // nx + 1):
            if (count // nx) % ny:
                continue
            nz = count // nx // ny
            sides = cell * (nx, ny, nz)
            s = sides.max() / sides.min()
            if s < score - 1e-12:
                best, score = (nx, ny, nz), s
    return best


def lattice(kind: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A lattice of exactly ``n`` cells in a periodic box, at unit mean volume.

    kind: "bcc" (n = 2 m^3), "fcc" (n = 4 m^3), "hexagonal_prisms" (n = 2 nx ny nz) or "hcp"
    (n = 4 nx ny nz); the box is chosen as close to a cube as n allows.
    """
    if kind in ("bcc", "fcc"):
        per = 2 if kind == "bcc" else 4
        m = round((n / per) ** (1.0 / 3.0))
        if per * m**3 != n:
            ok = ", ".join(str(per * k**3) for k in range(1, 9))
            raise ValueError(f"a {kind} lattice in a cubic box has n = {per} m^3 cells ({ok}, ...); got {n}")
        return getattr(data, kind)(m)
    if kind in ("hexagonal_prisms", "hcp"):
        per = 2 if kind == "hexagonal_prisms" else 4
        if n % per:
            raise ValueError(f"a {kind} lattice has a multiple of {per} cells; got {n}")
        a = np.sqrt(2.0 / np.sqrt(3.0))
        cell = np.array([a, a * np.sqrt(3.0), 1.0]) if kind == "hexagonal_prisms" else np.array(
            [1.0, np.sqrt(3.0), np.sqrt(8.0 / 3.0)])
        reps = _best_reps(n // per, cell)
        return getattr(data, kind)(reps)
    raise ValueError(f"unknown lattice {kind!r}; use bcc, fcc, hexagonal_prisms or hcp")


def assign_types(points: np.ndarray, box: np.ndarray, rule: str, rng: np.random.Generator) -> np.ndarray:
    """Two cell types, half of each (type 1 gets the extra cell for odd n).

    rule: "random" (a random half), "slab" (the upper half in z: a periodic box then has two
    flat interfaces) or "sphere" (the half nearest the box centre: a spherical aggregate).
    """
    n = len(points)
    types = np.zeros(n, dtype=np.int64)
    if rule == "random":
        types[rng.permutation(n)[: n - n // 2]] = 1
    elif rule == "slab":
        types[np.argsort(points[:, 2], kind="stable")[n // 2 :]] = 1
    elif rule == "sphere":
        d = points - box / 2
        types[np.argsort((d**2).sum(axis=1), kind="stable")[: n - n // 2]] = 1
    else:
        raise ValueError(f"unknown type rule {rule!r}; use random, slab or sphere")
    return types


def initial_state(params: SimParams, rng: np.random.Generator):
    """Positions, types and box of the initial state that ``params`` names."""
    if params.initial in ("bilayer", "random"):
        points, box = random_points(params.n, rng)
    else:
        points, box = lattice(params.initial, params.n)
    rule = params.types
    if rule == "default":
        rule = "slab" if params.initial == "bilayer" else "random"
    return points, assign_types(points, box, rule, rng), box
