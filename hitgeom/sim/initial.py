"""Initial states of the paper's simulations: positions, types and box at unit mean volume."""

from __future__ import annotations


import numpy as np

from .. import data
from .dynamics import State, random_unit_vectors
from ..data import lattices
from .params import SimParams


def cube_box(n: int) -> np.ndarray:
    """The cubic box of volume n (unit mean cell volume)."""
    return np.full(3, float(n) ** (1.0 / 3.0))


def random_points(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Poisson points in the cube of volume n (:func:`hitgeom.data.random_points` with the
    run's generator)."""
    return lattices.random_points(n, seed=rng, box=cube_box(n))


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


def _generators(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The two independent streams of a run: (initial state, dynamics)."""
    init, dyn = np.random.SeedSequence(seed).spawn(2)
    return np.random.Generator(np.random.PCG64(init)), np.random.Generator(np.random.PCG64(dyn))


def dynamics_generator(seed: int) -> np.random.Generator:
    """The random generator a run of seed ``seed`` steps with (independent of the one that drew
    its initial state), as :class:`~hitgeom.sim.Simulation` does.

    Parameters
    ----------
    seed : int
        The run's seed (:attr:`SimParams.seed`).

    Returns
    -------
    numpy.random.Generator
        Pass it to :func:`~hitgeom.sim.step`; stepping :func:`initial_state` with it reproduces
        the run's trajectory.
    """
    return _generators(seed)[1]


def initial_configuration(params: SimParams, rng: np.random.Generator):
    """Positions, types and box of the initial state that ``params`` names.

    Parameters
    ----------
    params : SimParams
    rng : numpy.random.Generator
        Draws the random points (``initial`` "random" / "bilayer") and the random type half.

    Returns
    -------
    positions : (N, 3) float ndarray
        Cell centres in [0, L), lengths in units of the mean cell volume^(1/3).
    types : (N,) int64 ndarray
        0 / 1.
    box : (3,) float ndarray
        Box sides L (same unit); the box volume is N.
    """
    if params.initial in ("bilayer", "random"):
        points, box = random_points(params.n, rng)
    else:
        points, box = lattice(params.initial, params.n)
    rule = params.types
    if rule == "default":
        rule = "slab" if params.initial == "bilayer" else "random"
    return points, assign_types(points, box, rule, rng), box


def initial_state(params: SimParams, seed: int | None = None):
    """The initial :class:`~hitgeom.sim.State` of a run: what :class:`~hitgeom.sim.Simulation`
    starts from.

    Parameters
    ----------
    params : SimParams
        ``initial``, ``types`` and ``n`` choose the configuration.
    seed : int, optional
        Seed of the random points, types and polarities (default ``params.seed``). The same
        seed gives the same state as the simulation, bit for bit.

    Returns
    -------
    State
        Positions in [0, L) (units of the mean cell volume^(1/3)), no box crossings, random unit
        polarities, types 0 / 1, step 0.

    Examples
    --------
    >>> from hitgeom.sim import SimParams, initial_state
    >>> initial_state(SimParams(n=16), seed=1).positions.shape
    (16, 3)
    """
    if isinstance(seed, np.random.Generator):  # the signature of 0.1: (params, rng) -> tuple
        import warnings

        warnings.warn("initial_state(params, rng) is deprecated: use initial_configuration(params, rng) for "
                      "(positions, types, box), or initial_state(params, seed) for a State",
                      DeprecationWarning, stacklevel=2)
        return initial_configuration(params, seed)
    rng = _generators(params.seed if seed is None else int(seed))[0]
    points, types, box = initial_configuration(params, rng)
    return State(positions=points, images=np.zeros((len(points), 3), dtype=np.int64),
                 polarity=random_unit_vectors(len(points), rng), types=types, box=box)
