"""Overdamped self-propelled dynamics of the Voronoi model (paper SM eqs. S1-S2).

A time step is a pure function of a frozen :class:`State`, the parameters and an explicit
random generator: ``dr_i = (v0 n_i + F_i) dt`` and the polarity ``n_i`` takes an exact rotation
on the unit sphere by the projected noise (Rodrigues), so ``<n(t).n(0)> = exp(-2 D_r t)``
without the bias of the "add noise and renormalise" update.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from ..geometry import Tessellation, tessellate
from .energy import energy_of
from .params import SimParams


@dataclass(frozen=True)
class State:
    """The state of a simulation at one time.

    Attributes
    ----------
    positions : (N, 3) float ndarray
        Cell centres wrapped into [0, L).
    images : (N, 3) int ndarray
        Box crossings, so that ``positions + images * box`` is the unwrapped trajectory.
    polarity : (N, 3) float ndarray
        Unit self-propulsion directions.
    types : (N,) int ndarray
        Cell types 0 / 1.
    box : (3,) float ndarray
    step : int
    time : float
    """

    positions: np.ndarray
    images: np.ndarray
    polarity: np.ndarray
    types: np.ndarray
    box: np.ndarray
    step: int = 0
    time: float = 0.0

    @classmethod
    def from_configuration(cls, positions, types, box, *, step: int = 0, time: float = 0.0) -> "State":
        """A state at rest from a configuration alone (a minimised or stored one).

        Parameters
        ----------
        positions : (N, 3) array_like
            Cell centres in [0, L), units of the mean cell volume^(1/3).
        types : (N,) array_like of int
        box : (3,) array_like
            Box sides L, same unit.
        step : int, optional
        time : float, optional
            In units of the time step's unit (``step * dt`` for a run).

        Returns
        -------
        State
            No box crossings (``images`` zero) and zero polarity (no self-propulsion drawn).
        """
        p = np.asarray(positions, float).reshape(-1, 3)
        return cls(positions=p, images=np.zeros((len(p), 3), dtype=np.int64), polarity=np.zeros((len(p), 3)),
                   types=np.asarray(types), box=np.asarray(box, float), step=int(step), time=float(time))

    @property
    def unwrapped(self) -> np.ndarray:
        return self.positions + self.images * self.box

    @property
    def n_cells(self) -> int:
        """The number of cells."""
        return int(self.positions.shape[0])


@dataclass(frozen=True)
class StepInfo:
    """What a step computed on the way: the tessellation of the state it started from (None
    without interactions) and its energy."""

    tessellation: Tessellation | None
    energy: float


def random_unit_vectors(n: int, rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def rotate_polarity(polarity: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """Rotate unit vectors by the tangential part of ``noise``, exactly on the sphere.

    With ``w = noise - (noise.n) n`` and ``theta = |w|``: ``n' = n cos(theta) + w/theta sin(theta)``
    (a rotation by theta about ``n x w``).
    """
    out = np.empty_like(polarity, dtype=np.float64)
    _rotate(np.ascontiguousarray(polarity, dtype=np.float64), np.ascontiguousarray(noise, dtype=np.float64), out)
    return out


@njit(cache=True)
def _rotate(polarity, noise, out):
    for i in range(polarity.shape[0]):
        dot = noise[i, 0] * polarity[i, 0] + noise[i, 1] * polarity[i, 1] + noise[i, 2] * polarity[i, 2]
        w0 = noise[i, 0] - dot * polarity[i, 0]
        w1 = noise[i, 1] - dot * polarity[i, 1]
        w2 = noise[i, 2] - dot * polarity[i, 2]
        theta = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        c = np.cos(theta)
        s = np.sin(theta) / theta if theta > 0 else 0.0
        o0 = polarity[i, 0] * c + w0 * s
        o1 = polarity[i, 1] * c + w1 * s
        o2 = polarity[i, 2] * c + w2 * s
        r = np.sqrt(o0 * o0 + o1 * o1 + o2 * o2)  # rounding only
        out[i, 0] = o0 / r
        out[i, 1] = o1 / r
        out[i, 2] = o2 / r


@njit(cache=True)
def _advance(positions, images, polarity, f, v0, dt, box):
    """Euler step of the positions, wrapped into the box, with the box crossings counted."""
    n = positions.shape[0]
    wrapped = np.empty((n, 3))
    crossed = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        for d in range(3):
            x = positions[i, d] + dt * (v0 * polarity[i, d] + f[i, d])
            c = np.floor(x / box[d])
            w = x - c * box[d]
            if w >= box[d]:
                w = 0.0  # rounding of tiny negatives
            wrapped[i, d] = w
            crossed[i, d] = images[i, d] + int(c)
    return wrapped, crossed


def forces(state: State, params: SimParams, engine=None):
    """Forces on every cell, with the tessellation and energy they came from.

    ``engine``: a :class:`~hitgeom.geometry.kinetic.KineticTriangulation` to keep and repair the
    triangulation between calls (same tessellation, less work); None builds afresh.
    """
    if not params.interactions:
        return np.zeros_like(state.positions), StepInfo(None, 0.0)
    if engine is not None:
        tess = engine.tessellate(state.positions)
    else:
        tess = tessellate(state.positions, state.box)
    energy, w = energy_of(tess, state.types, s0=params.s0, sigma=params.sigma, kv=params.kv)
    return -tess.gradient(*w), StepInfo(tess, energy)


def step(state: State, params: SimParams, rng: np.random.Generator, engine=None):
    """One Euler-Maruyama step; returns ``(new_state, info)`` where ``info`` describes the
    state the step started from. ``engine`` as in :func:`forces`."""
    f, info = forces(state, params, engine)
    wrapped, images = _advance(state.positions, np.asarray(state.images, dtype=np.int64), state.polarity, f,
                               float(params.v0), float(params.dt), np.asarray(state.box, dtype=np.float64))
    noise = rng.normal(size=state.polarity.shape) * np.sqrt(2.0 * params.Dr * params.dt)
    new = replace(
        state,
        positions=wrapped,
        images=images,
        polarity=rotate_polarity(state.polarity, noise),
        step=state.step + 1,
        time=(state.step + 1) * params.dt,
    )
    return new, info
