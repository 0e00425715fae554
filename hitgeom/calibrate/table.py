"""The calibration table: tidy snapshot rows, one row per run, and the per-grid-point aggregate.

On disk (``TABLE_DIR/``)::

    calibration.json   format, hitgeom version and commit, the campaign, the signatures
    snapshots.csv      one row per run and snapshot (tidy): grid point, seed, step, signatures
    runs.csv           one row per run: seed, N, steps, wall time, provenance, parameters
    aggregate.csv      one row per (s0, sigma): for each signature its mean, snapshot spread
                       (std), standard error of the mean (sem) and drift z-score; counts
    runs/RUN_ID.json   the raw result of each finished run (the sweep's durable record)
    work/              runs in progress (not part of the table)

Parquet copies of the three tables are written too when pyarrow is installed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._atomic import atomic_path, write_text_atomic
from .runner import SIGNATURES

#: version of the on-disk layout; a table of another format is refused
TABLE_FORMAT = 1
GRID = ["s0", "sigma"]


def _snapshot_rows(result: dict) -> list[dict]:
    keys = ("run_id", "s0", "sigma", "replicate", "seed", "n")
    drifting = " ".join(result.get("drifting") or [])
    return [{**{k: result[k] for k in keys}, **row, "in_window": bool(row.get("in_window", True)),
             "drifting": drifting} for row in result["snapshots"]]


def _run_row(result: dict) -> dict:
    prov = result["provenance"]
    return {"run_id": result["run_id"], "s0": result["s0"], "sigma": result["sigma"],
            "replicate": result["replicate"], "seed": result["seed"], "n": result["n"],
            "steps": result["steps"], "equilibrate_steps": result["equilibrate_steps"],
            "snapshot_every": result["snapshot_every"], "n_snapshots": len(result["snapshots"]),
            "wall_time_s": result["wall_time_s"], "full_rebuilds": result["full_rebuilds"],
            "final_energy_per_cell": result["final_energy_per_cell"], "host": result["host"],
            "settled": bool(result.get("settled", True)),
            "window_start": (result.get("window") or [np.nan, np.nan])[0],
            "window_end": (result.get("window") or [np.nan, np.nan])[1],
            "drifting": " ".join(result.get("drifting") or []),
            "finished": result["finished"], "hitgeom": prov["hitgeom"], "git_commit": prov["git_commit"],
            "params": json.dumps(result["params"], sort_keys=True)}


def averaged_rows(snapshots: pd.DataFrame) -> pd.DataFrame:
    """The snapshot rows that enter a table's averages: those of each run's final measurement
    window (``in_window``); every row of a table without that column."""
    if "in_window" not in snapshots.columns:
        return snapshots
    keep = snapshots["in_window"].fillna(True).astype(bool).to_numpy()
    return snapshots if keep.all() else snapshots[keep]


def drifts(snapshots: pd.DataFrame, signature: str) -> np.ndarray:
    """Per row: whether ``signature`` still drifts in the final window of the row's run
    (``drifting``, the space-separated names of those that do); such values are left out of
    the averages of that signature."""
    if "drifting" not in snapshots.columns:
        return np.zeros(len(snapshots), bool)
    names = snapshots["drifting"].astype("string").fillna("")  # all-NaN columns read back as float
    return names.str.split().apply(lambda d: signature in d).to_numpy(bool)


def aggregate(snapshots: pd.DataFrame, signatures=SIGNATURES) -> pd.DataFrame:
    """Mean, spread, standard error and drift of every signature per (s0, sigma).

    ``std`` is the spread of single snapshots (the sampling scatter of a tissue with about
    ``n_interface_cells`` interface cells); ``sem`` the standard error of ``mean``, from the
    scatter of run means when there are at least two runs (the larger of that and the
    snapshot-based value); ``change`` the mean of the second half of each run's snapshots minus
    the first half, and ``drift`` that change in units of ``std``. With a few snapshots per
    point ``drift`` is bounded (1.73 at most for 2 + 2 snapshots), so stationarity is judged
    across the grid by :func:`drift_test`. ``within`` is the snapshot spread inside one run
    (pooled over runs) and ``between`` the spread of the runs' true means (the excess of the run
    means' scatter over what ``within`` explains, floored at 0; NaN for one run): a run's
    snapshots are correlated, so one run says nothing about how much another run at the same
    point differs (:func:`between_run_ratio`). Only :func:`averaged_rows` enter, and a
    signature's values from runs where it still :func:`drifts` do not.
    """
    snapshots = averaged_rows(snapshots)
    rows = []
    for (s0, sigma), g in snapshots.groupby(GRID, sort=True):
        row = {"s0": s0, "sigma": sigma, "n_runs": g["run_id"].nunique(), "n_snapshots": len(g),
               "n_interface_cells": float(g["n_interface_cells"].mean())}
        half = g.groupby("run_id")["snapshot"].transform(lambda s: s > s.median())
        for k in signatures:
            v = g[k].to_numpy(float)
            ok = np.isfinite(v) & ~drifts(g, k)
            mean = float(np.mean(v[ok])) if ok.any() else np.nan
            std = float(np.std(v[ok], ddof=1)) if ok.sum() > 1 else np.nan
            sem = std / np.sqrt(ok.sum()) if ok.sum() > 1 else np.nan
            by_run = g.loc[ok].groupby("run_id")[k]
            run_means = by_run.mean()
            run_vars = by_run.var(ddof=1).dropna()
            within = float(np.sqrt(run_vars.mean())) if len(run_vars) else np.nan
            between = np.nan
            if len(run_means) > 1:
                sem = max(sem, float(run_means.std(ddof=1) / np.sqrt(len(run_means))))
                per_run = float(by_run.size().mean())
                excess = float(run_means.var(ddof=1)) - (within**2 / per_run if np.isfinite(within) else 0.0)
                between = float(np.sqrt(max(excess, 0.0)))
            late, early = v[ok & half.to_numpy()], v[ok & ~half.to_numpy()]
            change = float(late.mean() - early.mean()) if len(late) and len(early) else np.nan
            drift = change / std if std > 0 else np.nan
            row.update({f"{k}_mean": mean, f"{k}_std": std, f"{k}_sem": sem, f"{k}_drift": drift,
                        f"{k}_change": change, f"{k}_within": within, f"{k}_between": between})
        rows.append(row)
    return pd.DataFrame(rows)


def between_run_ratio(snapshots: pd.DataFrame, signatures=SIGNATURES) -> pd.DataFrame:
    """How much independent runs at the same grid point differ, relative to the scatter of
    snapshots inside a run, pooled over the grid points with at least two runs.

    Per signature, ``ratio`` = sum over points of the between-run variance (the variance of the
    run means less the within-run variance over the snapshots per run; unbiased, so not floored
    per point) over the sum of the within-run variances, floored at 0 in the end; ``points`` the
    number of replicated points it rests on (ratio NaN without any). The rows are those
    :func:`aggregate` averages.
    """
    snapshots = averaged_rows(snapshots)
    rows = []
    for k in signatures:
        num = den = 0.0
        points = 0
        for _, g in snapshots.groupby(GRID, sort=False):
            g = g[np.isfinite(g[k].to_numpy(float)) & ~drifts(g, k)]
            by_run = g.groupby("run_id")[k]
            if by_run.ngroups < 2:
                continue
            var_in = by_run.var(ddof=1).dropna()
            if len(var_in) == 0:
                continue
            w = float(var_in.mean())
            num += float(by_run.mean().var(ddof=1)) - w / float(by_run.size().mean())
            den += w
            points += 1
        ratio = max(num / den, 0.0) if den > 0 else np.nan
        rows.append({"signature": k, "ratio": ratio, "points": points})
    return pd.DataFrame(rows)


def drift_test(agg: pd.DataFrame, signatures=SIGNATURES) -> dict:
    """Is a signature still drifting, across the whole grid? A t-test of the per-point changes
    (second half minus first half of the snapshots): ``t`` near 0 says stationary; |t| > 3 says
    the signature still moves at the end of the protocol (by ``mean_change`` on average,
    ``mean_drift`` snapshot spreads)."""
    out = {}
    for k in signatures:
        d = agg[f"{k}_change"].to_numpy(float)
        d = d[np.isfinite(d)]
        if len(d) < 3:
            continue
        se = float(np.std(d, ddof=1) / np.sqrt(len(d)))
        out[k] = {"mean_change": float(np.mean(d)), "t": float(np.mean(d) / se) if se > 0 else 0.0,
                  "mean_drift": float(np.nanmean(agg[f"{k}_drift"])), "points": int(len(d))}
    return out


@dataclass
class CalibrationTable:
    """Signatures of simulated bilayer steady states on an (s0, sigma) grid.

    Attributes
    ----------
    snapshots : DataFrame
        One row per run and snapshot.
    runs : DataFrame
        One row per run (provenance).
    aggregate : DataFrame
        One row per grid point (see :func:`aggregate`).
    meta : dict
        Format, versions, the campaign, the signatures.
    path : Path or None
        The directory the table was read from (its ``work/`` keeps the snapshot states).
    """

    snapshots: pd.DataFrame
    runs: pd.DataFrame
    aggregate: pd.DataFrame
    meta: dict
    path: Path | None = None

    @property
    def s0_grid(self) -> np.ndarray:
        return np.sort(self.aggregate["s0"].unique())

    @property
    def sigma_grid(self) -> np.ndarray:
        return np.sort(self.aggregate["sigma"].unique())

    @classmethod
    def from_results(cls, results: list[dict], campaign=None) -> "CalibrationTable":
        """The table of a list of run results (as :func:`run_calibration` returns them)."""
        from .provenance import provenance

        if not results:
            raise ValueError("no finished runs: the calibration table would be empty")
        results = sorted(results, key=lambda r: (r["s0"], r["sigma"], r["replicate"]))
        snaps = pd.DataFrame([row for r in results for row in _snapshot_rows(r)])
        runs = pd.DataFrame([_run_row(r) for r in results])
        agg = aggregate(snaps)
        meta = {"format": TABLE_FORMAT, "kind": "hitgeom calibration table", "created_with": provenance(),
                "campaign": campaign.to_dict() if campaign is not None else None,
                "signatures": list(SIGNATURES), "n_runs": len(runs),
                "cpu_hours": float(runs["wall_time_s"].sum() / 3600.0),
                "commits": sorted(runs["git_commit"].unique().tolist()), "drift": drift_test(agg),
                "unsettled": runs.loc[~runs["settled"], "run_id"].tolist()}
        return cls(snapshots=snaps, runs=runs, aggregate=agg, meta=meta)

    def save(self, outdir) -> None:
        """Write the three tables and ``calibration.json`` (each atomically)."""
        outdir = Path(outdir)
        outdir.mkdir(parents=True, exist_ok=True)
        try:
            import pyarrow  # noqa: F401
            parquet = True
        except ImportError:
            parquet = False
        for name in ("snapshots", "runs", "aggregate"):
            df = getattr(self, name)
            with atomic_path(outdir / f"{name}.csv") as tmp:
                df.to_csv(tmp, index=False, float_format="%.10g")
            if parquet:
                with atomic_path(outdir / f"{name}.parquet") as tmp:
                    df.to_parquet(tmp, index=False)
        write_text_atomic(outdir / "calibration.json", json.dumps(self.meta, indent=2))

    @classmethod
    def load(cls, path, *, require=()) -> "CalibrationTable":
        """Read a table directory; refuses another format or one missing ``require``d signatures.

        Raises
        ------
        ValueError
            With a one-line message saying what is wrong and how to fix it.
        """
        path = Path(path)
        meta_file = path / "calibration.json"
        if not meta_file.exists():
            raise ValueError(f"{path} is not a calibration table (no calibration.json); make one with "
                             "`hitgeom calibrate CAMPAIGN.toml -o DIR`")
        try:
            meta = json.loads(meta_file.read_text())
        except json.JSONDecodeError:
            raise ValueError(f"{meta_file} is not valid JSON: regenerate the table") from None
        if meta.get("format") != TABLE_FORMAT:
            raise ValueError(f"{path}: calibration table format {meta.get('format')!r}, this hitgeom reads "
                             f"format {TABLE_FORMAT}; regenerate it with `hitgeom calibrate` of this version")
        made = (meta.get("created_with") or {}).get("hitgeom", "unknown")
        from .._version import __version__

        if made.split(".")[:2] != __version__.split(".")[:2]:
            raise ValueError(f"{path}: calibration table made by hitgeom {made}, this is hitgeom {__version__}; "
                             "regenerate it with `hitgeom calibrate` of this version")
        tables = {}
        for name in ("snapshots", "runs", "aggregate"):
            f = path / f"{name}.csv"
            if not f.exists():
                raise ValueError(f"{path}: {name}.csv is missing; regenerate the table")
            df = pd.read_csv(f)
            for col in GRID:
                if col in df.columns:
                    df[col] = df[col].astype(float)
            tables[name] = df
        missing = [k for k in require if f"{k}_mean" not in tables["aggregate"].columns
                   or k not in tables["snapshots"].columns]
        if missing:
            raise ValueError(f"{path}: the calibration table lacks the signature(s) {', '.join(missing)}; "
                             "regenerate it with this version of hitgeom")
        return cls(meta=meta, path=path, **tables)


def default_table_path() -> Path:
    """The calibration table shipped with hitgeom."""
    return Path(__file__).resolve().parent.parent / "data" / "calibration"
