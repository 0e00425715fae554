"""What the tissue's activity does to the signatures: activity variants paired with the table's runs.

A tissue's activity (the self-propulsion v0 and the rotational diffusion D_r of its polarity) is
unknown, and the calibration is run at one activity (v0 = 0.1, D_r = 1). An activity variant
(``sim/activity/*.toml``) is a campaign at another activity that shares the calibration
campaign's seed, so each of its runs has a partner at the same (s0, sigma, replicate) with the
same start and noise stream. The difference of the two runs' window means is what the activity
moves a signature by, plus the difference two runs make anyway; its second moment over the
variants, less that run-to-run part, is the covariance of the activity systematic that
:func:`hitgeom.estimate.estimate` adds (``activity="unknown"``).

::

    shifts = paired_shifts("sim/campaigns/steady", "sim/campaigns/activity")
    doc = activity_systematics(shifts, between_ratio=ratio)   # hitgeom/data/files/activity_systematics.json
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
    """Each finished run's mean of every signature over its measurement window (and the
    variance of its snapshots there, ``NAME_var``), with the run's activity (``v0``, ``Dr``) and
    whether it settled: one row per run of ``campaign_dir``."""
    root = Path(campaign_dir)
    snaps = pd.read_csv(root / "snapshots.csv")
    runs = pd.read_csv(root / "runs.csv")
    window = averaged_rows(snaps).groupby("run_id")[list(signatures)]
    means = window.mean().join(window.var().add_suffix("_var"))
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
        signature, baseline, value, shift`` (``value - baseline``, in the signature's unit) and
        ``within_var``, the mean of the two runs' snapshot variances in their windows. Runs that
        did not settle, on either side, are left out.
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
                w = 0.5 * (getattr(r, f"{k}_var_base") + getattr(r, f"{k}_var"))
                rows.append({"variant": vdir.name, "v0": r.v0, "Dr": r.Dr, "s0": r.s0, "sigma": r.sigma,
                             "replicate": r.replicate, "signature": k, "baseline": b, "value": v, "shift": v - b,
                             "within_var": w})
    return pd.DataFrame(rows, columns=["variant", "v0", "Dr", "s0", "sigma", "replicate", "signature", "baseline",
                                       "value", "shift", "within_var"])


def activity_systematics(shifts: pd.DataFrame, *, between_ratio: dict | None = None, min_variants: int = 1) -> dict:
    """The covariance of the activity systematic at each tension where it was measured.

    At every (s0, sigma) where at least ``min_variants`` variants have a paired run, the
    second moment ``M = mean over the variants (and replicates) of d d^T``, d the vector of
    signature shifts: the variants stand for the activities a tissue may have, each as likely,
    and the shifts are coherent across signatures (an activity that reads as less tension does
    so in several at once), which a covariance keeps and independent errors would not.

    Two runs of the same model differ even at one activity (the between-run variance B, which
    the estimate's error model already holds for the tissue itself), so ``d`` carries ``2 B`` of
    noise on top of what the activity does. With ``between_ratio`` (per signature, the
    calibration's pooled between-run over within-run variance ratio,
    :attr:`hitgeom.estimate.CalibrationModel.between_ratio`) that noise, ``n_k = 2 ratio_k w_k``
    with ``w_k`` the paired runs' snapshot variance, is taken off each shift before the second
    moment: ``d_k -> sign(d_k) sqrt(max(d_k^2 - n_k, 0))`` (a shift within the noise counts as
    none; the result stays a covariance, with the shifts' correlations, and never exceeds M's
    diagonal). Without it, M is kept whole and errs on the wide side.

    Returns
    -------
    dict
        ``signatures``, ``table_activity``, ``variants`` (name -> v0, Dr), ``between_ratio``
        and ``points``: a list of ``{"s0", "sigma", "n_variants", "variants", "covariance",
        "raw_sd", "noise_sd"}`` (covariance K x K in signature units squared; ``raw_sd`` the
        root of M's diagonal, ``noise_sd`` the root of the noise taken off), sorted by sigma.
    """
    names = list(dict.fromkeys(shifts["signature"]))
    ratio = np.array([float((between_ratio or {}).get(k, 0.0)) for k in names])
    points = []
    for (s0, sigma), g in shifts.groupby(["s0", "sigma"]):
        wide = g.pivot_table(index=["variant", "replicate"], columns="signature", values="shift")[names].dropna()
        w = g.groupby("signature")["within_var"].mean().reindex(names).fillna(0.0).to_numpy(float)
        n_var = wide.index.get_level_values("variant").nunique()
        if n_var < min_variants:
            continue
        d = wide.to_numpy(float)
        M = d.T @ d / len(d)
        noise = 2.0 * ratio * w
        kept = np.sign(d) * np.sqrt(np.maximum(d**2 - noise, 0.0))
        C = kept.T @ kept / len(kept)
        points.append({"s0": float(s0), "sigma": float(sigma), "n_variants": int(n_var),
                       "variants": sorted(set(wide.index.get_level_values("variant"))),
                       "covariance": C.tolist(), "raw_sd": np.sqrt(np.diag(M)).tolist(),
                       "noise_sd": np.sqrt(noise).tolist()})
    variants = shifts.groupby("variant")[["v0", "Dr"]].first()
    return {"signatures": names, "table_activity": dict(TABLE_ACTIVITY),
            "variants": {k: {"v0": float(r.v0), "Dr": float(r.Dr)} for k, r in variants.iterrows()},
            "between_ratio": dict(zip(names, ratio.tolist())),
            "points": sorted(points, key=lambda p: (p["sigma"], p["s0"]))}


__all__ = ["TABLE_ACTIVITY", "activity_systematics", "paired_shifts", "run_means"]
