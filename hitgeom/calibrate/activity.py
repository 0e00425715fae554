"""What the tissue's activity does to the signatures: activity variants paired with the table's runs.

A tissue's activity (the self-propulsion v0 and the rotational diffusion D_r of its polarity) is
unknown, and the calibration is run at one activity (v0 = 0.1, D_r = 1). An activity variant
(``sim/activity/*.toml``) is a campaign at another activity that shares the calibration
campaign's seed, so each of its runs has a partner at the same (s0, sigma, replicate) with the
same start and noise stream. The difference of the two runs' window means is what the activity
moves a signature by; its second moment over the variants is the covariance of the activity
systematic that :func:`hitgeom.estimate.estimate` adds (``activity="unknown"``).

::

    shifts = paired_shifts("sim/campaigns/steady", "sim/campaigns/activity")
    doc = activity_systematics(shifts)          # what hitgeom/data/files/activity_systematics.json holds
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..signatures_registry import ESTIMATE_SIGNATURES
from .table import averaged_rows

#: the activity the calibration campaigns run at (sim/calibration*.toml)
TABLE_ACTIVITY = {"v0": 0.1, "Dr": 1.0}
_KEY = ["s0", "sigma", "replicate"]


def run_means(campaign_dir, signatures=ESTIMATE_SIGNATURES) -> pd.DataFrame:
    """Each finished run's mean of every signature over its measurement window, with the run's
    activity (``v0``, ``Dr``) and whether it settled: one row per run of ``campaign_dir``."""
    root = Path(campaign_dir)
    snaps = pd.read_csv(root / "snapshots.csv")
    runs = pd.read_csv(root / "runs.csv")
    means = averaged_rows(snaps).groupby("run_id")[list(signatures)].mean()
    params = runs.set_index("run_id")["params"].map(json.loads)
    out = runs.set_index("run_id")[[*_KEY, "settled"]].join(means, how="inner")
    out["v0"] = params.map(lambda p: float(p["v0"]))
    out["Dr"] = params.map(lambda p: float(p["Dr"]))
    return out.reset_index()


def paired_shifts(baseline_dir, variants_dir, signatures=ESTIMATE_SIGNATURES) -> pd.DataFrame:
    """The shift of every signature by each activity variant, run against its partner run.

    Parameters
    ----------
    baseline_dir : path
        The calibration campaign's directory (``runs.csv``, ``snapshots.csv``).
    variants_dir : path
        A directory of variant campaigns (one sub-directory each, named for the variant).
    signatures : sequence of str

    Returns
    -------
    pandas.DataFrame
        One row per paired run and signature: ``variant, v0, Dr, s0, sigma, replicate,
        signature, baseline, value, shift`` (``value - baseline``, in the signature's unit).
        Runs that did not settle, on either side, are left out.
    """
    base = run_means(baseline_dir, signatures)
    base = base[base.settled.astype(bool)]
    rows = []
    for vdir in sorted(p for p in Path(variants_dir).iterdir() if (p / "runs.csv").exists()):
        var = run_means(vdir, signatures)
        var = var[var.settled.astype(bool)]
        pair = var.merge(base, on=_KEY, suffixes=("", "_base"))
        for r in pair.itertuples(index=False):
            for k in signatures:
                b, v = getattr(r, f"{k}_base"), getattr(r, k)
                rows.append({"variant": vdir.name, "v0": r.v0, "Dr": r.Dr, "s0": r.s0, "sigma": r.sigma,
                             "replicate": r.replicate, "signature": k, "baseline": b, "value": v, "shift": v - b})
    return pd.DataFrame(rows, columns=["variant", "v0", "Dr", "s0", "sigma", "replicate", "signature", "baseline",
                                       "value", "shift"])


def activity_systematics(shifts: pd.DataFrame, *, min_variants: int = 4) -> dict:
    """The covariance of the activity systematic at each tension where it was measured.

    At every (s0, sigma) where at least ``min_variants`` variants have a paired run, the
    covariance is the mean over the variants (and replicates) of ``d d^T``, d the vector of
    signature shifts: the variants stand for the activities a tissue may have, each as likely,
    and the shifts are coherent across signatures (an activity that reads as less tension does
    so in all of them), which a covariance keeps and independent errors would not. The run-to-run
    scatter of the paired runs is in ``d`` too, so the covariance errs on the wide side.

    Returns
    -------
    dict
        ``signatures``, ``table_activity``, ``variants`` (name -> v0, Dr) and ``points``: a list
        of ``{"s0", "sigma", "n_variants", "covariance"}`` (K x K, signature units squared),
        sorted by sigma; empty when no point has enough variants.
    """
    names = list(dict.fromkeys(shifts["signature"]))
    points = []
    for (s0, sigma), g in shifts.groupby(["s0", "sigma"]):
        wide = g.pivot_table(index=["variant", "replicate"], columns="signature", values="shift")[names]
        wide = wide.dropna()
        n_var = wide.index.get_level_values("variant").nunique()
        if n_var < min_variants:
            continue
        d = wide.to_numpy(float)
        points.append({"s0": float(s0), "sigma": float(sigma), "n_variants": int(n_var),
                       "covariance": (d.T @ d / len(d)).tolist()})
    variants = shifts.groupby("variant")[["v0", "Dr"]].first()
    return {"signatures": names, "table_activity": dict(TABLE_ACTIVITY),
            "variants": {k: {"v0": float(r.v0), "Dr": float(r.Dr)} for k, r in variants.iterrows()},
            "points": sorted(points, key=lambda p: (p["sigma"], p["s0"]))}


__all__ = ["TABLE_ACTIVITY", "activity_systematics", "paired_shifts", "run_means"]
