"""Energy minimisation of the Voronoi model: FIRE, and scipy's CG and L-BFGS.

:func:`fire` minimises any objective that returns (energy, forces); :class:`VoronoiObjective` is
the model's energy as one, and :func:`minimize` puts the two together.

Every minimiser stops when the largest force component is at most ``ftol`` and says why it
stopped. A configuration the geometry cannot handle (e.g. a step that makes two centres
coincide) never raises: the minimiser stops there, keeps the last good state and reports it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import GeometryError, as_box, tessellate, wrap
from .energy import as_types, energy_of

METHODS = ("fire", "cg", "lbfgs")


@dataclass(frozen=True)
class MinimizeResult:
    """Outcome of a minimisation.

    Attributes
    ----------
    points : (N, 3) ndarray
        The final (lowest-energy good) configuration, wrapped.
    energy : float
    max_force : float
        Largest |force component| at ``points``.
    converged : bool
        ``max_force <= ftol``.
    message : str
        Why it stopped.
    n_evaluations : int
        Energy-and-force evaluations (each one a tessellation).
    method : str
    """

    points: np.ndarray
    energy: float
    max_force: float
    converged: bool
    message: str
    n_evaluations: int
    method: str

    @property
    def energy_per_cell(self) -> float:
        return self.energy / len(self.points)


class VoronoiObjective:
    """The Voronoi energy as an objective for :func:`fire` (or any minimiser of (energy, forces)):
    counts evaluations and remembers the last and the lowest-energy state.

    Parameters
    ----------
    types : (N,) int ndarray
        Cell types 0 / 1.
    box : (3,) float ndarray
        Box sides L, units of the mean cell volume^(1/3).
    s0, sigma, kv : float
        Model parameters (see :func:`hitgeom.sim.energy_and_forces`).
    kinetic : bool, optional
        Keep the triangulation between evaluations and repair it
        (:class:`~hitgeom.geometry.kinetic.KineticTriangulation`); False builds it afresh each time.
    tensed : callable, optional
        ``tensed(tess) -> (F,) bool``, the facets that carry sigma (see
        :func:`hitgeom.sim.energy_of`); default the heterotypic ones.
    progress_bar : tqdm progress bar, optional
        Advanced once per evaluation.

    Attributes
    ----------
    n_evaluations : int
        Evaluations so far (each one a tessellation).
    last, best : tuple (energy, points, forces) or None
        The last evaluation and the lowest-energy one; ``points`` wrapped, (N, 3).

    Notes
    -----
    Calling it with a flat (3N,) or (N, 3) array of positions returns ``(energy, forces)``,
    forces as (N, 3) (minus the gradient, energy per l0). A configuration the geometry refuses
    raises :class:`~hitgeom.geometry.GeometryError` (and resets the kinetic triangulation).
    """

    def __init__(self, types, box, *, s0: float, sigma: float = 0.0, kv: float = 1.0, kinetic: bool = True,
                 tensed=None, progress_bar=None):
        self.types, self.box, self.bar = types, box, progress_bar
        self.s0, self.sigma, self.kv, self.tensed = s0, sigma, kv, tensed
        self.engine = None
        if kinetic:
            from ..geometry.kinetic import KineticTriangulation

            self.engine = KineticTriangulation(box)
        self.n_evaluations = 0
        self.best = None  # (energy, points, forces) of the lowest energy seen
        self.last = None  # the same for the last evaluation

    def __call__(self, x):
        self.n_evaluations += 1
        p = wrap(np.asarray(x, float).reshape(-1, 3), self.box)
        if self.engine is not None:
            try:
                tess = self.engine.tessellate(p)
            except GeometryError:
                self.engine.reset()  # whatever it kept, the next evaluation starts afresh
                raise
        else:
            tess = tessellate(p, self.box)
        e, w = energy_of(tess, self.types, s0=self.s0, sigma=self.sigma, kv=self.kv, tensed=self.tensed)
        f = -tess.gradient(*w)
        self.last = (e, p, f)
        if self.best is None or e <= self.best[0]:
            self.best = self.last
        if self.bar is not None:
            self.bar.update(1)
            if self.n_evaluations % 25 == 0:
                self.bar.set_postfix_str(f"e/N={e / len(p):.3g} max|F|={np.abs(f).max():.2e}")
        return e, f


@dataclass(frozen=True)
class FireResult:
    """Where :func:`fire` stopped.

    Attributes
    ----------
    x : ndarray
        The last coordinates, the shape of ``x0``.
    energy : float
        The objective there.
    forces : ndarray
        Minus its gradient there, flat (same size as ``x``).
    converged : bool
        The largest |force component| reached ``ftol``.
    message : str
        Why it stopped.
    n_iterations : int
    """

    x: np.ndarray
    energy: float
    forces: np.ndarray
    converged: bool
    message: str
    n_iterations: int


def fire(objective, x0, *, ftol: float = 1e-9, max_iter: int = 100_000, dt0: float = 0.01,
         dtmax: float = 0.1) -> FireResult:
    """Minimise any objective with FIRE 2.0 (Guenole et al. 2020): semi-implicit Euler steps,
    unit masses. It needs forces only, not energy decreases, so it converges where line searches
    stall in double precision.

    Parameters
    ----------
    objective : callable
        ``objective(x) -> (energy, forces)``, forces = minus the gradient, of any shape with the
        size of ``x`` (e.g. a :class:`VoronoiObjective`). Exceptions it raises propagate.
    x0 : ndarray
        Starting coordinates (flat or not; the result keeps the shape).
    ftol : float, optional
        Stop when the largest |force component| is at most this (energy per unit of ``x``).
    max_iter : int, optional
        Iterations at most (one evaluation each, plus the first).
    dt0, dtmax : float, optional
        Initial and largest time step (unit masses: a step from rest moves ``x`` by dt^2 times
        the force).

    Returns
    -------
    FireResult

    Examples
    --------
    >>> import numpy as np
    >>> from hitgeom.sim import fire
    >>> res = fire(lambda x: (float(x @ x), -2 * x), np.array([1.0, -2.0]), ftol=1e-8)
    >>> res.converged, bool(np.abs(res.x).max() < 1e-8)
    (True, True)
    """
    n_min, f_inc, f_dec, a0, f_a, dtmin = 5, 1.1, 0.5, 0.1, 0.99, 1e-6
    shape = np.shape(x0)
    x = np.asarray(x0, float).ravel()
    v = np.zeros_like(x)
    dt, alpha, n_pos = dt0, a0, 0
    e, f = objective(x.reshape(shape))
    f = np.asarray(f, float).ravel()
    for it in range(max_iter):
        if np.abs(f).max() <= ftol:
            return FireResult(x.reshape(shape), float(e), f, True, f"max |F| <= {ftol:g} after {it} iterations", it)
        power = float(np.sum(f * v))
        if power > 0:
            n_pos += 1
            if n_pos > n_min:
                dt = min(dt * f_inc, dtmax)
                alpha *= f_a
        else:
            n_pos = 0
            dt = max(dt * f_dec, dtmin)
            alpha = a0
            x = x - 0.5 * dt * v
            v[:] = 0.0
        v = v + dt * f
        fn = np.linalg.norm(f)
        if fn > 0:
            v = (1 - alpha) * v + alpha * np.linalg.norm(v) * f / fn
        x = x + dt * v
        e, f = objective(x.reshape(shape))
        f = np.asarray(f, float).ravel()
    return FireResult(x.reshape(shape), float(e), f, False, f"reached max_iter = {max_iter}", max_iter)


def minimize(points, types, box, *, s0: float, sigma: float = 0.0, kv: float = 1.0,
             method: str = "fire", ftol: float = 1e-9, max_iter: int = 100_000,
             polish: bool = True, kinetic: bool = True, progress: bool = False) -> MinimizeResult:
    """Minimise the Voronoi energy from ``points``.

    Parameters
    ----------
    points : (N, 3) array_like
    types : (N,) array_like of int (0 / 1)
    box : float or (3,) array_like
    s0, sigma, kv : float
        Model parameters (see :func:`hitgeom.sim.energy_and_forces`).
    method : {"fire", "cg", "lbfgs"}
        FIRE, or scipy's conjugate gradient / L-BFGS-B on (energy, gradient).
    ftol : float
        Stop when the largest force component is at most this.
    max_iter : int
        Iteration cap (for scipy: its ``maxiter``; evaluations are capped at 10x).
    polish : bool
        When CG or L-BFGS stop short of ``ftol`` because the energy no longer changes in double
        precision (their line searches need energy decreases, which vanish as ~|F|^2), continue
        with FIRE, which only needs forces, from their best state.
    kinetic : bool
        Keep the triangulation between evaluations and repair it
        (:class:`~hitgeom.geometry.kinetic.KineticTriangulation`), as the dynamics does: the same
        tessellation as a fresh build, at a fraction of the cost (a FIRE iteration of a minimised
        N = 216 bilayer: ~1.5 ms instead of ~7). False builds afresh at every evaluation.
    progress : bool
        Show a progress bar (evaluations, energy per cell, max |F|) on stderr.

    Returns
    -------
    MinimizeResult
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    if not ftol > 0:
        raise ValueError(f"ftol must be positive; got {ftol}")
    b = as_box(box)
    p0 = wrap(np.asarray(points, float).reshape(-1, 3), b)
    t = as_types(types, len(p0))
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(desc=f"minimize ({method})", unit="eval", dynamic_ncols=True)
    obj = VoronoiObjective(t, b, s0=s0, sigma=sigma, kv=kv, kinetic=kinetic, progress_bar=bar)
    try:
        if method == "fire":
            message = fire(obj, p0.ravel(), ftol=ftol, max_iter=max_iter).message
        else:
            from scipy.optimize import minimize as sp_minimize

            def fun(x):
                e, f = obj(x)
                return e, -f.ravel()

            if method == "cg":
                opts = {"gtol": ftol, "maxiter": max_iter, "norm": np.inf}
                res = sp_minimize(fun, p0.ravel(), jac=True, method="CG", options=opts)
            else:
                opts = {"gtol": ftol, "maxiter": max_iter, "maxfun": 10 * max_iter, "ftol": 0.0,
                        "maxcor": 20}
                res = sp_minimize(fun, p0.ravel(), jac=True, method="L-BFGS-B", options=opts)
            message = f"scipy {method}: {res.message}"
            e, p, f = obj.best
            if polish and np.abs(f).max() > ftol:
                message += f"; then FIRE: {fire(obj, p.ravel(), ftol=ftol, max_iter=max_iter).message}"
    except GeometryError as exc:  # the geometry refused a configuration (e.g. coincident centres)
        message = f"stopped: {exc}"
    finally:
        if bar is not None:
            bar.close()
    if obj.best is None:
        raise ValueError("the starting configuration could not be tessellated")
    # the last state if it meets the tolerance, else the lowest-energy one seen
    e, p, f = obj.last if np.abs(obj.last[2]).max() <= ftol else obj.best
    fmax = float(np.abs(f).max())
    return MinimizeResult(points=p, energy=float(e), max_force=fmax, converged=fmax <= ftol,
                          message=message, n_evaluations=obj.n_evaluations, method=method)
