"""Shared machinery of the registry toy models (:mod:`.bcc`, :mod:`.hcp`).

- :func:`strip_energy` — the model's energy (:func:`hitgeom.sim.energy_of`) with the tension
  ``sigma`` on the facets between two given groups of cells only (the "shared interfacial
  strip"), its terms and its gradient.
- :func:`relax_constrained` — scipy's L-BFGS-B on that energy
  (:class:`hitgeom.sim.VoronoiObjective`) over a subset of coordinates, the rest held fixed.
- :func:`partner_registry` — R = 1 - d / l0 of each cell of one group with its partner (the cell
  of the other group with which it shares the largest facet).
- :func:`classify_minima` — local minima of sampled curves E(x), parabolic or cusp.
- :func:`ground_states` — the global minimum and the parabolic / cusp branches per sigma.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ...geometry import GeometryError, tessellate, wrap
from ...sim import VoronoiObjective, cell_energies, energy_of


# ---------------------------------------------------------------------------------- energy
@dataclass(frozen=True)
class StripEnergy:
    """Energy terms of a configuration (all in the paper's dimensionless energy units).

    Attributes
    ----------
    energy : float
        ``shape_energy + sigma * shared_area``.
    shape_energy : float
        ``sum_i [kv (v_i - 1)^2 + (s_i - s0)^2]`` over all cells.
    group_shape_energy : float
        The same sum over the cells of ``group`` only (default group ``a``, the sliding cells).
    shared_area : float
        Total area of the facets between group ``a`` and group ``b`` (l0^2).
    gradient : (N, 3) ndarray or None
        d energy / d points (minus the forces), when asked for.
    tess : Tessellation
    """

    energy: float
    shape_energy: float
    group_shape_energy: float
    shared_area: float
    gradient: np.ndarray | None
    tess: object


def strip_mask(tess, a_mask: np.ndarray, b_mask: np.ndarray) -> np.ndarray:
    """(F,) bool: facets with one cell in group ``a`` and the other in group ``b``."""
    p = tess.facet_pairs
    return (a_mask[p[:, 0]] & b_mask[p[:, 1]]) | (b_mask[p[:, 0]] & a_mask[p[:, 1]])


def strip_rule(a_mask: np.ndarray, b_mask: np.ndarray):
    """The strip between groups a and b as the ``tensed`` rule of :func:`hitgeom.sim.energy_of`
    (``tess -> (F,) bool``)."""
    return lambda tess: strip_mask(tess, a_mask, b_mask)


def strip_energy(points, box, a_mask, b_mask, *, s0: float, sigma: float, kv: float = 1.0,
                 gradient: bool = False, group=None) -> StripEnergy:
    """Shape + volume energy of all cells plus ``sigma`` times the area shared by groups a and b.

    Parameters
    ----------
    points : (N, 3) array_like
        Cell centres, units of the mean cell volume^(1/3) (l0).
    box : (3,) array_like
        Periodic box sides (l0).
    a_mask, b_mask : (N,) bool arrays
        The two groups whose shared facets carry the tension (disjoint).
    s0, sigma, kv : float
        Preferred shape index, strip tension (energy per l0^2), volume stiffness (paper eq. 1
        with V0 = 1).
    gradient : bool
        Also compute d energy / d points.
    group : (N,) bool array, optional
        Cells whose own shape energy is reported as ``group_shape_energy`` (default a_mask).
    """
    tess = tessellate(points, box, gradients=gradient)
    strip = strip_mask(tess, a_mask, b_mask)
    # the types do not enter: the tension sits on the strip only
    energy, w = energy_of(tess, np.zeros(len(a_mask), np.int64), s0=s0, sigma=sigma, kv=kv,
                          tensed=lambda _: strip)
    per_cell = cell_energies(tess, s0=s0, kv=kv)
    area = float(tess.facet_areas[strip].sum())
    return StripEnergy(energy=energy, shape_energy=float(per_cell.sum()),
                       group_shape_energy=float(per_cell[a_mask if group is None else group].sum()),
                       shared_area=area, gradient=tess.gradient(*w) if gradient else None, tess=tess)


@dataclass(frozen=True)
class RelaxResult:
    """Outcome of :func:`relax_constrained`: final points, max |free force component|,
    whether that met ``ftol``, evaluations used and scipy's message."""

    points: np.ndarray
    max_force: float
    converged: bool
    n_evaluations: int
    message: str


def _mean_remover(free: np.ndarray, axes):
    """The projection that removes, along each of ``axes``, the mean of the free coordinates
    of an (N, 3) array (in place); the identity when ``axes`` is empty."""
    cols = [(k, free[:, k]) for k in axes if free[:, k].any()]

    def project(d):
        for k, sel in cols:
            d[sel, k] -= d[sel, k].mean()
        return d

    return project


def relax_constrained(points, box, free, a_mask, b_mask, *, s0: float, sigma: float,
                      kv: float = 1.0, ftol: float = 1e-6, max_eval: int = 3000,
                      hold_mean=()) -> RelaxResult:
    """Minimise :func:`strip_energy` over the free coordinates only (scipy's L-BFGS-B on
    :class:`hitgeom.sim.VoronoiObjective` with the tension on the strip).

    Parameters
    ----------
    points : (N, 3) array_like
        Start (l0); fixed coordinates keep these values.
    box : (3,) array_like
    free : (N, 3) bool array
        Which coordinates move.
    a_mask, b_mask : (N,) bool arrays
        Groups whose shared facets carry ``sigma`` (see :func:`strip_energy`).
    ftol : float
        Stop when the largest free force component is at most this (energy per l0).
    max_eval : int
        Cap on energy-and-gradient evaluations (each one tessellation).
    hold_mean : sequence of int, optional
        Axes (0 = x, 1 = y, 2 = z) along which the mean displacement of the free coordinates
        is held at zero: the free cells relax, but may not translate together (which would
        undo an imposed offset of the held ones). The minimisation runs on the displacement
        projected onto that subspace, whose gradient is the projected gradient.

    Returns
    -------
    RelaxResult
        The lowest-energy state seen; ``max_force`` is that of the (projected) free
        coordinates. A configuration the geometry refuses stops the minimisation there (never
        raises).
    """
    from scipy.optimize import minimize as sp_minimize

    p0 = np.array(points, float)
    free = np.asarray(free, bool)
    if not free.any():
        return RelaxResult(p0, 0.0, True, 0, "nothing to relax")
    project = _mean_remover(free, hold_mean)
    objective = VoronoiObjective(np.zeros(len(p0), np.int64), np.asarray(box, float), s0=s0, sigma=sigma,
                                 kv=kv, kinetic=False, tensed=strip_rule(a_mask, b_mask))
    best = {"e": np.inf, "f": np.inf}

    def fun(x):
        p = p0.copy()
        p[free] = x
        if hold_mean:
            p = p0 + project(p - p0)
        e, f = objective(p)
        g = (project(-f) if hold_mean else -f)[free]
        if e <= best["e"]:
            best.update(e=e, f=float(np.abs(g).max()))
        return e, g

    try:
        res = sp_minimize(fun, p0[free], jac=True, method="L-BFGS-B",
                          options={"gtol": ftol, "ftol": 0.0, "maxfun": max_eval,
                                   "maxiter": max_eval, "maxcor": 30})
        message = str(res.message)
    except GeometryError as exc:
        message = f"stopped: {exc}"
    if objective.best is None:  # not even the start could be tessellated
        return RelaxResult(wrap(p0, box), np.inf, False, objective.n_evaluations, message)
    return RelaxResult(points=objective.best[1], max_force=best["f"], converged=best["f"] <= ftol,
                       n_evaluations=objective.n_evaluations, message=message)


def relax_variant(points, box, free, a_mask, b_mask, relax, *, s0: float, sigma: float, kv: float,
                  ftol: float, max_eval: int, hold_mean=()):
    """The toy models' relaxation variants at one imposed offset: ``relax`` False (rigid: the
    points as given), "shape" (free coordinates relaxed at zero tension) or "full" (with the
    tension); ``hold_mean`` as in :func:`relax_constrained`. Returns (points, dict of
    max_force, converged, n_evaluations)."""
    if not relax:
        return points, {"max_force": np.nan, "converged": True, "n_evaluations": 0}
    res = relax_constrained(points, box, free, a_mask, b_mask, s0=s0, sigma=sigma if relax == "full" else 0.0,
                            kv=kv, ftol=ftol, max_eval=max_eval, hold_mean=hold_mean)
    return res.points, {"max_force": res.max_force, "converged": res.converged, "n_evaluations": res.n_evaluations}


# -------------------------------------------------------------------------------- registry
def partner_registry(tess, a_idx, b_mask, l0: float, normal=(0.0, 0.0, 1.0)):
    """Registry of each cell of group a with its partner in group b.

    The partner of cell i is the cell of group b with which i shares the largest facet (any
    periodic image); d is the distance between the two centres projected onto the plane
    normal to ``normal``; R = 1 - d / l0.

    Returns
    -------
    R : (len(a_idx),) ndarray
        NaN for a cell with no facet to group b.
    d : (len(a_idx),) ndarray
    """
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    pts, box = tess.points, tess.box
    pairs, shifts, areas = tess.facet_pairs, tess.facet_shifts, tess.facet_areas
    R = np.full(len(a_idx), np.nan)
    d_out = np.full(len(a_idx), np.nan)
    for k, i in enumerate(a_idx):
        best = (-1.0, None)
        for f in np.flatnonzero((pairs[:, 0] == i) | (pairs[:, 1] == i)):
            a, b = pairs[f]
            j, sign = (b, 1) if a == i else (a, -1)
            if not b_mask[j] or areas[f] <= best[0]:
                continue
            # facet separates cell a from the image of b at points[b] + box * shift
            sep = (pts[b] + box * shifts[f] - pts[a]) * sign
            best = (areas[f], sep)
        if best[1] is not None:
            sep = best[1] - np.dot(best[1], n) * n
            d_out[k] = float(np.linalg.norm(sep))
            R[k] = 1.0 - d_out[k] / l0
    return R, d_out


# ------------------------------------------------------------------------- curve analysis
def _one_sided_fit(t, y):
    """Least-squares y = b t + c t^2 (through the origin) on one side of a minimum."""
    A = np.stack([t, t * t], axis=1)
    (b, c), *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(b), float(c)


def classify_minima(scan: pd.DataFrame, *, x: str = "registry", energy: str = "energy",
                    by: str | None = "sigma", mirror=(), n_fit: int = 3,
                    cusp_ratio: float = 1.0, abs_tol: float = 1e-9) -> pd.DataFrame:
    """Local minima of sampled curves E(x), each classified as parabolic or cusp.

    A grid point is a local minimum when no neighbour is lower (plateaus count once). On each
    side, the ``n_fit`` nearest points are fitted with ``E - E_min = b t + c t^2``
    (t = |x - x_min|, through the minimum), giving one-sided slopes b_left, b_right (positive
    = rising away from the minimum) and curvatures. A smooth (parabolic) minimum sampled on a
    grid has b_left + b_right = 0 (an off-grid minimum only tilts the pair), a cusp has both
    slopes positive and finite. The minimum is a ``cusp`` when

        b_left + b_right > cusp_ratio * (|c_left| + |c_right|) * h + abs_tol

    (the slopes are more than the curvature explains at the grid spacing h), else
    ``parabolic``.

    Parameters
    ----------
    scan : DataFrame
        Columns ``x``, ``energy`` and (optionally) ``by``; rows are sorted by x per group.
    x, energy, by : str
        Column names; ``by=None`` treats the table as one curve.
    mirror : sequence of float
        x values about which every curve is even (E(m + t) = E(m - t)), e.g. (0, 1) for the
        registry scans whose ends are symmetry points. A minimum at such an end is analysed on
        the curve continued by reflection (so it can be a cusp or a parabola there too).
    n_fit : int
        Points per side in the fits (fewer where the curve ends).
    cusp_ratio, abs_tol : float
        The classification threshold (see above).

    Returns
    -------
    DataFrame
        One row per minimum: ``by`` (if given), ``x`` (named as ``x``), ``energy``, ``kind``
        ('parabolic' or 'cusp'), ``slope_left``, ``slope_right`` (dE/dx, rising away),
        ``stiffness`` (d2E/dx2 from a quadratic fit over the 2 n_fit + 1 points around a
        parabolic minimum; NaN for cusps), ``restoring_force`` (mean one-sided slope, dE/dx, of
        a cusp; NaN for parabolae), ``is_global`` (the lowest minimum of its curve).
    """
    groups = [(None, scan)] if by is None else list(scan.groupby(by, sort=True))
    rows = []
    for key, g in groups:
        g = g.sort_values(x)
        xs = g[x].to_numpy(float)
        es = g[energy].to_numpy(float)
        if len(xs) < 3:
            raise ValueError("classify_minima needs at least 3 points per curve")
        h = float(np.median(np.diff(xs)))
        found = []
        i = 0
        n = len(xs)
        while i < n:
            j = i
            while j + 1 < n and abs(es[j + 1] - es[i]) <= abs_tol:
                j += 1  # plateau i..j
            left_ok = i > 0 and es[i - 1] > es[i] + abs_tol
            right_ok = j < n - 1 and es[j + 1] > es[i] + abs_tol
            at_lo = i == 0 and any(abs(xs[0] - m) < 1e-9 * max(1, abs(m)) for m in mirror)
            at_hi = j == n - 1 and any(abs(xs[-1] - m) < 1e-9 * max(1, abs(m)) for m in mirror)
            if (left_ok or at_lo) and (right_ok or at_hi) and (i > 0 or at_lo) and (j < n - 1 or at_hi):
                found.append((i, j))
            i = j + 1
        cur = []
        for i, j in found:
            k = (i + j) // 2
            x0, e0 = xs[k], es[k]
            # one-sided samples, continued by reflection at mirror ends
            if j < n - 1:
                rt, re = xs[j + 1:j + 1 + n_fit] - x0, es[j + 1:j + 1 + n_fit] - e0
            else:
                idx = np.arange(max(0, n - 1 - n_fit), n - 1)[::-1]
                rt, re = x0 - xs[idx], es[idx] - e0
            if i > 0:
                idx = np.arange(max(0, i - n_fit), i)[::-1]
                lt, le = x0 - xs[idx], es[idx] - e0
            else:
                lt, le = xs[1:1 + n_fit] - x0, es[1:1 + n_fit] - e0
            bl, cl = _one_sided_fit(lt, le)
            br, cr = _one_sided_fit(rt, re)
            cusp = bl + br > cusp_ratio * (abs(cl) + abs(cr)) * h + abs_tol and min(bl, br) > 0
            stiff = np.nan
            if not cusp:
                tt = np.concatenate([-lt[::-1], [0.0], rt])
                ee = np.concatenate([le[::-1], [0.0], re])
                stiff = 2.0 * float(np.polyfit(tt, ee, 2)[0])
            row = {} if by is None else {by: key}
            row.update({x: x0, energy: e0, "kind": "cusp" if cusp else "parabolic",
                        "slope_left": bl, "slope_right": br, "stiffness": stiff,
                        "restoring_force": 0.5 * (bl + br) if cusp else np.nan})
            cur.append(row)
        if cur:
            emin = min(r[energy] for r in cur)
            for r in cur:
                r["is_global"] = bool(r[energy] <= emin + abs_tol)
        rows.extend(cur)
    cols = ([by] if by is not None else []) + [x, energy, "kind", "slope_left", "slope_right",
                                                "stiffness", "restoring_force", "is_global"]
    return pd.DataFrame(rows, columns=cols)


def ground_states(minima: pd.DataFrame, *, x: str = "registry", energy: str = "energy",
                  by: str = "sigma") -> pd.DataFrame:
    """Per ``by`` value: the global minimum (x, kind) and the lowest parabolic and cusp minima.

    Returns
    -------
    DataFrame
        Columns ``by``, ``registry`` (x of the global minimum), ``energy``, ``kind``,
        ``registry_parabolic``, ``energy_parabolic``, ``registry_cusp``, ``energy_cusp``
        (NaN where the curve has no minimum of that kind).
    """
    rows = []
    for key, g in minima.groupby(by, sort=True):
        gl = g.loc[g[energy].idxmin()]
        row = {by: key, "registry": gl[x], "energy": gl[energy], "kind": gl["kind"]}
        for kind in ("parabolic", "cusp"):
            gk = g[g["kind"] == kind]
            if len(gk):
                b = gk.loc[gk[energy].idxmin()]
                row[f"registry_{kind}"], row[f"energy_{kind}"] = b[x], b[energy]
            else:
                row[f"registry_{kind}"], row[f"energy_{kind}"] = np.nan, np.nan
        rows.append(row)
    return pd.DataFrame(rows, columns=[by, "registry", "energy", "kind", "registry_parabolic",
                                       "energy_parabolic", "registry_cusp", "energy_cusp"])


def one_sided_slopes(scan: pd.DataFrame, steps, *, ends=(0.0, 1.0), columns=("shared_area", "shape_energy"),
                     at: str = "slide") -> pd.DataFrame:
    """One-sided finite-difference slopes of a scan at its symmetry points.

    At each end m (approached from inside [0, 1]: from above at 0, from below at 1) and step h,
    the slope of column X is ``[X(m -+ h) - X(m)] / h``, rising away from m positive. E(R) is
    even about the ends, so a slope that stays finite as h -> 0 is a kink (a cusp where it
    rises), one that goes to 0 like h a smooth extremum, one that grows like 1/h a jump.

    Parameters
    ----------
    scan : DataFrame
        Rows at ``at`` = m and m -+ h for every end and step (one row per value: a
        sigma-independent scan, or one sigma of it).
    steps : sequence of float
        The steps h, in units of R.
    ends : sequence of float
        The symmetry points (0 approached from above, anything else from below).
    columns : sequence of str
        The columns to differentiate.

    Returns
    -------
    DataFrame
        One row per (end, h): ``end``, ``h`` and, per column X, ``X_slope`` (dX/dR, per unit R;
        the slope of ``shared_area`` is named ``area_slope``, of ``shape_energy``
        ``shape_slope``).
    """
    names = {"shared_area": "area_slope", "shape_energy": "shape_slope"}
    g = scan.drop_duplicates(at).set_index(at)
    keys = np.round(g.index.to_numpy(float), 10)
    rows = []
    for end in ends:
        sign = 1.0 if end == 0.0 else -1.0
        for h in steps:
            a = g.iloc[int(np.flatnonzero(keys == round(end, 10))[0])]
            b = g.iloc[int(np.flatnonzero(keys == round(end + sign * h, 10))[0])]
            row = {"end": end, "h": h}
            row.update({names.get(c, f"{c}_slope"): (b[c] - a[c]) / h for c in columns})
            rows.append(row)
    return pd.DataFrame(rows)


def first_jump(gs: pd.DataFrame, *, by: str = "sigma", x: str = "registry", jump: float = 0.25):
    """The first ``by`` value at which the ground-state x jumps by more than ``jump`` from the
    previous one (NaN if none): the critical tension sigma_c on the scanned grid."""
    g = gs.sort_values(by)
    dx = np.abs(np.diff(g[x].to_numpy(float)))
    k = np.flatnonzero(dx > jump)
    return float(g[by].to_numpy()[k[0] + 1]) if len(k) else float("nan")
