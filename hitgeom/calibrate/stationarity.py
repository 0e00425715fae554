"""Has a run reached its steady state? A drift test over its measurement window.

A run's window is its last ``n`` snapshots. The window is cut into ``batches`` consecutive
batches (5 by default) and the batch means are regressed on time; the test is the slope's
t-statistic with ``batches - 2`` degrees of freedom. Batch means are what make the test honest
for a run: consecutive snapshots of one run are correlated, and a test on the snapshots
themselves with an autocorrelation time estimated from a 20-snapshot window underestimates that
time and cries drift far too often (a first-half / second-half z with Geyer's initial positive
sequence flags 10-17 % of stationary AR(1) windows of 20 at lag-1 correlation 0.6-0.8 at
|z| > 3; this test at p < 0.01 flags 1.1 %, 1.7 % and 4.3 % at correlation 0, 0.6 and 0.8,
measured on 4000 synthetic windows each).

The price of that honesty is power: at p < 0.01 one run's window detects a linear change over a
window of 20 of 4 snapshot spreads in 52 % of windows, of 8 in 97 %. A run is therefore judged
at p < 0.05 per signature (:data:`DRIFT_P`), on the signatures the estimate combines: about a
third of stationary windows are extended once by chance (a cost in CPU, not in data), while a
slow creep such as registry's at low tension (0.07 over t = 500 at t = 1000, sigma = 0.1,
p = 0.03) is not averaged in as if settled. A signature that still drifts in a run's final
window is left out of that grid point's averages (the run's other signatures are kept). Weak drifts
common to many runs are what the campaign-level test, :func:`hitgeom.calibrate.table.drift_test`
(the per-point changes of every run pooled over the grid), is for. A run with a drifting
signature is extended (``hitgeom.calibrate.runner``), and one that never settles is kept out of
the table's averages and reported.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

#: per-signature p-value below which a window's trend counts as drift
DRIFT_P = 0.05
#: batches a window is cut into
BATCHES = 5


def trend_test(values, *, batches: int = BATCHES) -> dict:
    """Linear trend of one signature over a window, on batch means.

    Parameters
    ----------
    values : array_like
        The signature at the window's snapshots, in time order (non-finite values dropped).
    batches : int
        Consecutive batches the window is cut into (at least 3).

    Returns
    -------
    dict
        ``t`` (slope over its standard error, ``batches - 2`` dof), ``p`` (two-sided),
        ``change`` (the fitted change over the window, in the signature's units) and ``n``;
        NaN entries with fewer than ``2 * batches`` finite values, ``t = 0, p = 1`` for a series
        that is constant within rounding.
    """
    if batches < 3:
        raise ValueError(f"trend_test: batches must be >= 3; got {batches}")
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    n = len(v)
    if n < 2 * batches:
        return {"t": float("nan"), "p": float("nan"), "change": float("nan"), "n": n}
    means = np.array([c.mean() for c in np.array_split(v, batches)])
    x = np.arange(batches) - (batches - 1) / 2.0
    slope = float(means @ x / (x @ x))
    resid = means - means.mean() - slope * x
    dof = batches - 2
    se = float(np.sqrt(resid @ resid / dof / (x @ x)))
    change = slope * batches  # batch spacing -> the window's length
    if se <= 1e-12 * max(float(np.abs(means).max()), 1e-300):
        t, p = (0.0, 1.0) if abs(slope) <= 1e-12 * max(float(np.abs(means).max()), 1e-300) else \
            (float(np.sign(slope) * np.inf), 0.0)
    else:
        t = slope / se
        p = float(2 * stats.t.sf(abs(t), dof))
    return {"t": float(t), "p": float(p), "change": float(change), "n": n}


def window_drift(rows: list[dict], signatures, *, decisive=None, p_threshold: float = DRIFT_P,
                 batches: int = BATCHES) -> dict:
    """The drift test of a run's window, signature by signature.

    Parameters
    ----------
    rows : list of dict
        The window's snapshot rows in time order (each holding every signature).
    signatures : sequence of str
        The signatures tested.
    decisive : sequence of str, optional
        Those whose drift makes the run unsettled (default: all tested).
    p_threshold : float
        A signature whose trend has ``p`` below this drifts.
    batches : int

    Returns
    -------
    dict
        ``tests`` (signature -> :func:`trend_test` result), ``drifting`` (the tested signatures
        whose trend is significant) and ``settled`` (no decisive signature drifts).
    """
    tests = {k: trend_test([r[k] for r in rows], batches=batches) for k in signatures}
    drifting = sorted(k for k, r in tests.items() if not np.isnan(r["p"]) and r["p"] < p_threshold)
    decisive = set(signatures if decisive is None else decisive)
    return {"tests": tests, "drifting": drifting, "settled": not decisive & set(drifting)}
