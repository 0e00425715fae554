"""Energy minimisation of the Voronoi model: FIRE, steepest descent, scipy's CG and L-BFGS, and
minimisation at fixed topology.

:func:`fire` and :func:`steepest_descent` minimise any objective that returns (energy, forces);
:class:`VoronoiObjective` is the model's energy as one, and :func:`minimize` puts them together.
``method="fixed-topology"`` minimises the smooth energy of one Delaunay triangulation
(:class:`~hitgeom.geometry.fixed_topology.FixedTopology`) and moves to the next where its minimum
is not Delaunay, which tells a minimum of E from one pinned on a kink of E.

Every minimiser stops when the largest force component is at most ``ftol`` and says why it
stopped. A configuration the geometry cannot handle (e.g. a step that makes two centres
coincide) never raises: the minimiser stops there, keeps the last good state and reports it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import GeometryError, as_box, tessellate, wrap
from .energy import as_types, energy_of

METHODS = ("fire", "cg", "lbfgs", "steepest", "fixed-topology")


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
    rounds : tuple of dict
        ``method="fixed-topology"`` only: one record per triangulation minimised on (see
        :func:`minimize`).
    """

    points: np.ndarray
    energy: float
    max_force: float
    converged: bool
    message: str
    n_evaluations: int
    method: str
    rounds: tuple = ()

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
    engine : object, optional
        Anything with ``tessellate(points) -> Tessellation`` to evaluate with instead, e.g. a
        :class:`~hitgeom.geometry.fixed_topology.FixedTopology` (the smooth energy of one
        triangulation); overrides ``kinetic``.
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
                 engine=None, tensed=None, progress_bar=None):
        self.types, self.box, self.bar = types, box, progress_bar
        self.s0, self.sigma, self.kv, self.tensed = s0, sigma, kv, tensed
        self.engine = engine
        if engine is None and kinetic:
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
                if hasattr(self.engine, "reset"):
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


def steepest_descent(objective, x0, *, dt: float = 0.001, ftol: float = 1e-9, max_iter: int = 1_000_000,
                     callback=None) -> FireResult:
    """Minimise any objective by steepest descent, x <- x + dt F (unit mobility): the paper's
    minimiser (overdamped dynamics without activity; SM: dt = 0.001, up to 1e6 steps).

    Parameters
    ----------
    objective : callable
        ``objective(x) -> (energy, forces)``, as for :func:`fire`.
    x0 : ndarray
        Starting coordinates (the result keeps their shape).
    dt : float, optional
        Step (units of x per unit force).
    ftol : float, optional
        Stop when the largest |force component| is at most this.
    max_iter : int, optional
        Steps at most.
    callback : callable, optional
        ``callback(iteration, energy, forces)`` before every step (and at the end), e.g. to
        record a trace.

    Returns
    -------
    FireResult
        The same record as :func:`fire`: last coordinates, energy, forces, and why it stopped.

    Examples
    --------
    >>> import numpy as np
    >>> from hitgeom.sim import steepest_descent
    >>> res = steepest_descent(lambda x: (float(x @ x), -2 * x), np.array([1.0, -2.0]), dt=0.1, ftol=1e-8)
    >>> res.converged, res.n_iterations
    (True, 89)
    """
    if not dt > 0:
        raise ValueError(f"dt must be positive; got {dt}")
    shape = np.shape(x0)
    x = np.asarray(x0, float).ravel().copy()
    e, f = objective(x.reshape(shape))
    f = np.asarray(f, float).ravel()
    for it in range(max_iter):
        if callback is not None:
            callback(it, e, f)
        if np.abs(f).max() <= ftol:
            return FireResult(x.reshape(shape), float(e), f, True, f"max |F| <= {ftol:g} after {it} steps", it)
        x = x + dt * f
        e, f = objective(x.reshape(shape))
        f = np.asarray(f, float).ravel()
    if callback is not None:
        callback(max_iter, e, f)
    done = bool(np.abs(f).max() <= ftol)
    return FireResult(x.reshape(shape), float(e), f, done, f"reached max_iter = {max_iter}", max_iter)


def minimize(points, types, box, *, s0: float, sigma: float = 0.0, kv: float = 1.0,
             method: str = "fire", ftol: float = 1e-9, max_iter: int = 100_000,
             polish: bool = True, kinetic: bool = True, dt: float = 0.001, max_rounds: int = 20,
             progress: bool = False) -> MinimizeResult:
    """Minimise the Voronoi energy from ``points``.

    Parameters
    ----------
    points : (N, 3) array_like
    types : (N,) array_like of int (0 / 1)
    box : float or (3,) array_like
    s0, sigma, kv : float
        Model parameters (see :func:`hitgeom.sim.energy_and_forces`).
    method : {"fire", "cg", "lbfgs", "steepest", "fixed-topology"}
        FIRE; scipy's conjugate gradient / L-BFGS-B on (energy, gradient); steepest descent with
        step ``dt`` (:func:`steepest_descent`, the paper's minimiser); or "fixed-topology":
        FIRE on E, then rounds of L-BFGS-B and FIRE on the smooth energy of the Delaunay
        triangulation FIRE ended in (:class:`~hitgeom.geometry.fixed_topology.FixedTopology`;
        from a state far from a minimum its slivers would invert at the first steps). Where that minimum is not
        Delaunay (some face violates the empty-sphere condition) the minimum of E is not in this
        topology's region: the next round triangulates the minimum found and minimises again,
        up to ``max_rounds`` rounds or until a triangulation comes back (a cycle: the minimum of
        E sits on a kink between them, where no force tolerance below its one-sided gradients
        can be met).
    ftol : float
        Stop when the largest force component is at most this (for "fixed-topology": the force
        of the fixed triangulation's energy, per round).
    max_iter : int
        Iteration cap (for scipy: its ``maxiter``; evaluations are capped at 10x; for
        "fixed-topology": per round).
    polish : bool
        When CG or L-BFGS stop short of ``ftol`` because the energy no longer changes in double
        precision (their line searches need energy decreases, which vanish as ~|F|^2), continue
        with FIRE, which only needs forces, from their best state.
    kinetic : bool
        Keep the triangulation between evaluations and repair it
        (:class:`~hitgeom.geometry.kinetic.KineticTriangulation`), as the dynamics does: the same
        tessellation as a fresh build, at a fraction of the cost (a FIRE iteration of a minimised
        N = 216 bilayer: ~1.5 ms instead of ~7). False builds afresh at every evaluation.
    dt : float
        Step of "steepest" (l0 per unit force).
    max_rounds : int
        Triangulations "fixed-topology" minimises on at most.
    progress : bool
        Show a progress bar (evaluations, energy per cell, max |F|) on stderr.

    Returns
    -------
    MinimizeResult
        ``max_force`` and ``converged`` are those of the Voronoi energy E (a fresh
        tessellation) at the final points, for every method. For "fixed-topology" ``rounds``
        holds per round: ``round``, ``energy``, ``max_force_fixed`` (the fixed triangulation's
        force at its minimum), ``max_force`` (E's there), ``violations`` (faces not Delaunay),
        ``converged``, ``flattest`` (:meth:`FixedTopology.flattest` where the round began),
        ``n_evaluations`` and ``message``.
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
    model = {"s0": s0, "sigma": sigma, "kv": kv}
    try:
        if method == "fixed-topology":
            return _fixed_topology(p0, t, b, model, ftol=ftol, max_iter=max_iter, max_rounds=max_rounds, bar=bar)
        obj = VoronoiObjective(t, b, **model, kinetic=kinetic, progress_bar=bar)
        message = _run(method, obj, p0, ftol=ftol, max_iter=max_iter, polish=polish, dt=dt)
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


def _run(method, obj, p0, *, ftol, max_iter, polish, dt):
    """Run one minimiser on ``obj`` from ``p0``; returns why it stopped (a geometry the
    objective refuses stops it, its best state kept)."""
    try:
        if method == "fire":
            return fire(obj, p0.ravel(), ftol=ftol, max_iter=max_iter).message
        if method == "steepest":
            return steepest_descent(obj, p0.ravel(), dt=dt, ftol=ftol, max_iter=max_iter).message
        from scipy.optimize import minimize as sp_minimize

        def fun(x):
            e, f = obj(x)
            return e, -f.ravel()

        if method == "cg":
            opts = {"gtol": ftol, "maxiter": max_iter, "norm": np.inf}
            res = sp_minimize(fun, p0.ravel(), jac=True, method="CG", options=opts)
        else:
            opts = {"gtol": ftol, "maxiter": max_iter, "maxfun": 10 * max_iter, "ftol": 0.0, "maxcor": 20}
            res = sp_minimize(fun, p0.ravel(), jac=True, method="L-BFGS-B", options=opts)
        message = f"scipy {method}: {res.message}"
        e, p, f = obj.best
        if polish and np.abs(f).max() > ftol:
            message += f"; then FIRE: {fire(obj, p.ravel(), ftol=ftol, max_iter=max_iter).message}"
        return message
    except GeometryError as exc:  # the geometry refused a configuration (e.g. coincident centres)
        return f"stopped: {exc}"


def _topology_key(tess):
    """A hashable identity of a tessellation's topology: its facets with nonzero area, as
    (cell, neighbour, periodic shift)."""
    keep = ~tess.facet_zero_area
    rows = np.concatenate([tess.facet_pairs[keep], tess.facet_shifts[keep]], axis=1)
    return np.unique(rows, axis=0).tobytes()


def _fixed_topology(p0, t, b, model, *, ftol, max_iter, max_rounds, bar):
    """``minimize(method="fixed-topology")``: FIRE on E (to ``ftol`` or ``max_iter``), then the
    rounds, per triangulation L-BFGS-B and then FIRE (whose first steps are small, where a long
    L-BFGS step turns a tetrahedron inside out)."""
    from ..geometry.fixed_topology import FixedTopology

    if max_rounds < 1:
        raise ValueError(f"max_rounds must be at least 1; got {max_rounds}")
    pre = VoronoiObjective(t, b, **model, progress_bar=bar)  # FIRE on E first: the rounds refine a minimum
    first = _run("fire", pre, p0, ftol=ftol, max_iter=max_iter, polish=False, dt=None)
    if pre.best is None:
        raise ValueError("the starting configuration could not be tessellated")
    x = wrap((pre.last if np.abs(pre.last[2]).max() <= ftol else pre.best)[1], b)
    fresh = VoronoiObjective(t, b, **model, kinetic=False)
    rounds, seen, n_eval = [], set(), pre.n_evaluations
    message = f"no Delaunay minimum within {max_rounds} rounds"
    for r in range(max_rounds):
        key = _topology_key(tessellate(x, b))
        if key in seen:
            message = f"round {r}: a triangulation of an earlier round came back (a cycle): the minimum of E is on a kink"
            break
        seen.add(key)
        try:
            engine = FixedTopology(x, b)
        except GeometryError as exc:
            message = f"round {r}: stopped: {exc}"
            break
        flat = engine.flattest(x)
        obj = VoronoiObjective(t, b, **model, engine=engine, progress_bar=bar)
        why = _run("lbfgs", obj, x, ftol=ftol, max_iter=max_iter, polish=True, dt=None)
        if obj.best is not None and np.abs(obj.best[2]).max() > ftol:
            why += f"; then FIRE: {_run('fire', obj, obj.best[1], ftol=ftol, max_iter=max_iter, polish=False, dt=None)}"
        n_eval += obj.n_evaluations
        if obj.best is None:
            message = f"round {r}: {why}"
            break
        e, xr, ff = obj.last if np.abs(obj.last[2]).max() <= ftol else obj.best
        xr = wrap(xr, b)
        done = bool(np.abs(ff).max() <= ftol)
        v = engine.violations(xr)
        _, fv = fresh(xr)
        rounds.append({"round": r, "energy": float(e), "max_force_fixed": float(np.abs(ff).max()),
                       "max_force": float(np.abs(fv).max()), "violations": v, "converged": done,
                       "flattest": flat,
                       "n_evaluations": obj.n_evaluations, "message": why})
        moved = not np.array_equal(xr, x)
        x = xr
        if done and v == 0:
            message = f"round {r}: the minimum of its triangulation is Delaunay, a minimum of E"
            break
        if not moved:
            message = f"round {r}: no step possible at fixed topology ({why})"
            break
    if not rounds:
        raise ValueError(f"the starting configuration could not be minimised at fixed topology: {message}")
    e, fv = fresh(x)
    fmax = float(np.abs(fv).max())
    message = f"FIRE: {first}; then at fixed topology: {message}"
    return MinimizeResult(points=x, energy=float(e), max_force=fmax, converged=fmax <= ftol, message=message,
                          n_evaluations=n_eval + fresh.n_evaluations, method="fixed-topology", rounds=tuple(rounds))
