"""Calibration curves as smooth surfaces over (s0, log sigma).

Each signature's grid-point mean, snapshot spread and standard error are interpolated with
monotone cubic (PCHIP) interpolation, first along u = log10(sigma + SIGMA_FLOOR) and then along
s0: smooth (C1), exact at the grid points and free of the overshoot a cubic spline shows
between noisy points. Spreads are interpolated in log space. Nothing is extrapolated: the
surfaces cover exactly the calibrated ranges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..calibrate.table import CalibrationTable
# the sigma transform is defined in hitgeom.signatures_registry; re-exported here, where it was public first
from ..signatures_registry import SIGMA_FLOOR, from_u, to_u  # noqa: F401


def _interp2(s0, u, values, s0_new, u_new):
    """PCHIP along u per s0 row, then along s0 (linear when only two rows, constant for one)."""
    rows = PchipInterpolator(u, values, axis=1)(u_new) if len(u) > 1 else np.repeat(values, len(u_new), axis=1)
    if len(s0) == 1:
        return np.repeat(rows, len(s0_new), axis=0)
    return PchipInterpolator(s0, rows, axis=0)(s0_new)


def _loo_rms(u, mean) -> float:
    """RMS error of PCHIP along u at each interior grid point left out, over all s0 rows (a
    row's missing points, NaN, are skipped)."""
    errs = []
    for row in mean:
        ok = np.flatnonzero(np.isfinite(row))
        for j in ok[1:-1]:
            keep = ok[ok != j]
            errs.append(float(PchipInterpolator(u[keep], row[keep])(u[j])) - row[j])
    return float(np.sqrt(np.mean(np.square(errs)))) if errs else 0.0


def _between(x, y, x0) -> float:
    """PCHIP through the finite points of y at x0; NaN where x0 is not between two of them."""
    ok = np.isfinite(y)
    if ok.sum() < 2 or not x[ok][0] < x0 < x[ok][-1]:
        return float("nan")
    return float(PchipInterpolator(x[ok], y[ok])(x0))


def _fill_missing(name, s0, u, mean, std, sem):
    """Fill the grid points of one signature that have no value (every run there still drifted
    at the end of its protocol, so none was averaged in).

    A missing point is treated as a point left out of the interpolation: its mean, spread and
    standard error come from PCHIP through the others along sigma in its s0 row (along s0 in its
    sigma column where it ends its row), and its standard error is widened in quadrature by the
    signature's leave-one-out RMS error along that axis: what interpolating over a point costs,
    measured on the points that are there. Nothing is extrapolated: a point at the end of both
    its row and its column cannot be filled (ValueError).

    Returns ``(mean, std, sem, filled)``, ``filled`` the (signature, s0, sigma) of each filled
    point.
    """
    missing = np.argwhere(~np.isfinite(mean))
    if len(missing) == 0:
        return mean, std, sem, []
    err_u = _loo_rms(u, mean)
    err_s0 = _loo_rms(s0, mean.T) if len(s0) > 2 else float("nan")
    out = [a.copy() for a in (mean, std, sem)]
    filled = []
    with np.errstate(divide="ignore", invalid="ignore"):
        log_std, log_sem = np.log(std), np.log(sem)
    for i, j in missing:
        err = err_u
        along = [(u, mean[i], u[j]), (u, log_std[i], u[j]), (u, log_sem[i], u[j])]
        m = _between(*along[0])
        if not np.isfinite(m):
            err = err_s0
            along = [(s0, mean[:, j], s0[i]), (s0, log_std[:, j], s0[i]), (s0, log_sem[:, j], s0[i])]
            m = _between(*along[0])
        if not (np.isfinite(m) and np.isfinite(err)):
            raise ValueError(f"the calibration table has no settled value of {name} at s0 = {s0[i]:g}, "
                             f"sigma = {from_u(u[j]):.3g}, at the edge of the grid where it cannot be "
                             "interpolated: leave that signature out (--signatures) or extend those runs")
        sd, se = np.exp(_between(*along[1])), np.exp(_between(*along[2]))
        out[0][i, j] = m
        out[1][i, j] = sd
        out[2][i, j] = np.hypot(se if np.isfinite(se) else 0.0, err)
        filled.append((name, float(s0[i]), float(from_u(u[j]))))
    return out[0], out[1], out[2], filled


@dataclass
class CalibrationModel:
    """Interpolated calibration surfaces of a set of signatures on a fine (s0, u) grid.

    Attributes
    ----------
    names : tuple of str
    s0, u : ndarray
        Fine grid axes (u = log10(sigma + SIGMA_FLOOR)).
    mean, std, sem : ndarray
        (len(s0), len(u), K): signature mean, single-snapshot spread and standard error of
        the mean.
    n_cal : ndarray
        (len(s0), len(u)): interface cells per calibration snapshot.
    table : CalibrationTable
    dropped_s0 : tuple
        s0 rows of the table left out because some sigma has no run yet.
    interp_sd : ndarray
        (K,) interpolation error per signature: half the root-mean-square leave-one-out error
        of the PCHIP interpolant over the grid's interior points, along sigma and along s0
        added in quadrature (the left-out point doubles the spacing there, so half of it is a
        conservative guess for the real grid).
    between_ratio : ndarray or None
        (K,) variance between independent runs at one grid point over the snapshot variance
        inside a run (:func:`~hitgeom.calibrate.table.between_run_ratio`), pooled over the
        replicated grid points; None when the table has no point with two runs, in which case
        ``std`` and ``sem`` miss the run-to-run part.
    replicated_points : int
        Grid points with at least two runs.
    filled_points : tuple
        (signature, s0, sigma) of the grid points where that signature has no value (every
        run there still drifted at the end of its protocol) and was interpolated from the
        neighbouring points, its standard error widened by the interpolation error.

    Notes
    -----
    A tissue is one realisation: its signatures differ from the ensemble mean by the snapshot
    scatter inside a run *and* by how its run differs from other runs (snapshots of one run are
    correlated over the protocol's time span). So the spread used is
    ``std = within sqrt(1 + between_ratio)`` and the error of a grid-point mean over R runs of
    k snapshots ``sem = within sqrt((between_ratio + 1 / k) / R)`` (or the table's ``sem`` if
    larger), with ``within`` the snapshot spread inside runs.
    """

    names: tuple
    s0: np.ndarray
    u: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    sem: np.ndarray
    n_cal: np.ndarray
    table: CalibrationTable
    dropped_s0: tuple = ()
    interp_sd: np.ndarray | None = None
    between_ratio: np.ndarray | None = None
    replicated_points: int = 0
    filled_points: tuple = ()

    @property
    def sigma(self) -> np.ndarray:
        return from_u(self.u)

    def at_s0(self, s0: float):
        """(mean, std, sem, n_cal) at one s0, shaped like the full surfaces with one s0 row."""
        if len(self.s0) == 1:
            return self.mean, self.std, self.sem, self.n_cal

        def at(a):
            return PchipInterpolator(self.s0, a, axis=0)(np.atleast_1d(float(s0)))

        return at(self.mean), at(self.std), at(self.sem), at(self.n_cal)

    @classmethod
    def from_table(cls, table: CalibrationTable, names, *, n_s0: int = 41, n_u: int = 241) -> "CalibrationModel":
        agg = table.aggregate
        sg = table.sigma_grid
        # only s0 rows with every sigma: a partial sweep (replicates last, s0 rows in order) still
        # gives a usable, narrower table
        per_row = agg.groupby("s0")["sigma"].nunique()
        s0g = np.sort(per_row.index[per_row == len(sg)].to_numpy(float))
        dropped = sorted(set(table.s0_grid) - set(s0g))
        if len(s0g) == 0:
            raise ValueError("the calibration table has no s0 row with runs at every sigma: finish the sweep "
                             "(rerun `hitgeom calibrate`) before estimating")
        agg = agg[agg["s0"].isin(s0g)]
        agg = agg.sort_values(["s0", "sigma"])
        ug = to_u(sg)
        s0f = np.linspace(s0g[0], s0g[-1], n_s0) if len(s0g) > 1 else s0g.copy()
        uf = np.linspace(ug[0], ug[-1], n_u)
        shape = (len(s0g), len(sg))
        ratio, replicated = _between_ratio(table, names)
        runs = agg["n_runs"].to_numpy(float).reshape(shape) if "n_runs" in agg else np.ones(shape)
        per_run = agg["n_snapshots"].to_numpy(float).reshape(shape) / runs if "n_snapshots" in agg else np.ones(shape)
        out = {"mean": [], "std": [], "sem": []}
        interp = []
        filled = []
        for j, k in enumerate(names):
            mean = agg[f"{k}_mean"].to_numpy(float).reshape(shape)
            std = agg[f"{k}_std"].to_numpy(float).reshape(shape)
            sem = agg[f"{k}_sem"].to_numpy(float).reshape(shape)
            if ratio is not None:
                # tables written before the within-run spread was stored: with one run per point
                # the snapshot spread is the within-run spread
                within = agg[f"{k}_within"].to_numpy(float).reshape(shape) if f"{k}_within" in agg else std
                within = np.where(np.isfinite(within), within, std)
                lam = ratio[j]
                std = within * np.sqrt(1.0 + lam)
                sem = np.fmax(sem, within * np.sqrt((lam + 1.0 / per_run) / runs))
            # interpolation error along sigma and along s0 (the rows straddle the rigidity
            # transition, s0* ~ 5.41, where the signatures bend most), from the points that have
            # values: both halved (leaving a point out doubles the spacing)
            along_s0 = _loo_rms(s0g, mean.T) if len(s0g) > 2 else 0.0
            interp.append(np.hypot(_loo_rms(ug, mean), along_s0) / 2.0)
            mean, std, sem, more = _fill_missing(k, s0g, ug, mean, std, sem)
            filled += more
            floor = 1e-6 * max(1.0, float(np.nanmax(np.abs(mean))))
            std = np.where(np.isfinite(std) & (std > floor), std, np.nanmax(std) if np.isfinite(std).any() else floor)
            sem = np.where(np.isfinite(sem) & (sem > 0), sem, std)
            out["mean"].append(_interp2(s0g, ug, mean, s0f, uf))
            out["std"].append(np.exp(_interp2(s0g, ug, np.log(std), s0f, uf)))
            out["sem"].append(np.exp(_interp2(s0g, ug, np.log(sem), s0f, uf)))
        ncal = agg["n_interface_cells"].to_numpy(float).reshape(shape)
        return cls(names=tuple(names), s0=s0f, u=uf, mean=np.stack(out["mean"], axis=-1),
                   std=np.stack(out["std"], axis=-1), sem=np.stack(out["sem"], axis=-1),
                   n_cal=_interp2(s0g, ug, ncal, s0f, uf), table=table, dropped_s0=tuple(dropped),
                   interp_sd=np.array(interp), between_ratio=ratio, replicated_points=replicated,
                   filled_points=tuple(filled))


def _between_ratio(table: CalibrationTable, names):
    """(between_ratio per signature or None, replicated grid points) of a table."""
    from ..calibrate.table import between_run_ratio

    snaps = table.snapshots
    if snaps is None or len(snaps) == 0 or not set(names) <= set(snaps.columns):
        return None, 0
    r = between_run_ratio(snaps, names)
    points = int(r["points"].min()) if len(r) else 0
    if points == 0 or not np.isfinite(r["ratio"]).all():
        return None, 0
    return r["ratio"].to_numpy(float), points
