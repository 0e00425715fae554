"""Overdamped self-propelled dynamics of the Voronoi model (paper SM eqs. S1-S2).

A time step is a pure function of a frozen :class:`State`, the parameters and an explicit
random generator: ``dr_i = (v0 n_i + F_i) dt`` and the polarity ``n_i`` takes an exact rotation
on the unit sphere by the projected noise (Rodrigues), so ``<n(t).n(0)> = exp(-2 D_r t)``
without the bias of the "add noise and renormalise" update.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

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

    @property
    def unwrapped(self) -> np.ndarray:
        return self.positions + self.images * self.box

    @property
    def n(self) -> int:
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
    w = noise - np.einsum("ij,ij->i", noise, polarity)[:, None] * polarity
    theta = np.linalg.norm(w, axis=1)
    safe = np.where(theta > 0, theta, 1.0)
    out = polarity * np.cos(theta)[:, None] + w * (np.sin(theta) / safe)[:, None]
    return out / np.linalg.norm(out, axis=1, keepdims=True)  # rounding only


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
    moved = state.positions + params.dt * (params.v0 * state.polarity + f)
    crossed = np.floor(moved / state.box).astype(np.int64)
    wrapped = moved - crossed * state.box
    wrapped[wrapped >= state.box] = 0.0  # rounding of tiny negatives
    noise = rng.normal(size=state.polarity.shape) * np.sqrt(2.0 * params.Dr * params.dt)
    new = replace(
        state,
        positions=wrapped,
        images=state.images + crossed,
        polarity=rotate_polarity(state.polarity, noise),
        step=state.step + 1,
        time=(state.step + 1) * params.dt,
    )
    return new, info
