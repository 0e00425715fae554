"""Is the calibration grid dense enough? Leave-one-out interpolation error against the spread.

Usage: python benchmarks/calibration_interpolation.py [TABLE_DIR]

For every interior sigma grid point of every s0 row, the signature means are interpolated
(PCHIP in u = log10(sigma + 0.01), as hitgeom.estimate does) from the row without that point and
compared with the point's own mean. Prints, per signature, the median and largest
|error| / single-snapshot spread, |error| / standard error of the mean and |error| / replicate
spread (how much the means of two independent runs at one point differ:
within sqrt(ratio + 1/k), with the pooled between-run ratio of
hitgeom.calibrate.table.between_run_ratio and k snapshots per run; only for tables with
replicates); values below 1 mean interpolating between grid points errs less than that spread.
Leaving a point out doubles the grid spacing there, so these errors overstate the real grid's.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy.interpolate import PchipInterpolator


def main(argv=None):
    from hitgeom.calibrate import CalibrationTable, default_table_path
    from hitgeom.estimate import to_u
    from hitgeom.measure.bootstrap import ESTIMATE_SIGNATURES

    argv = sys.argv[1:] if argv is None else argv
    table = CalibrationTable.load(argv[0] if argv else default_table_path())
    from hitgeom.calibrate.table import between_run_ratio

    agg = table.aggregate.sort_values(["s0", "sigma"])
    ratio = between_run_ratio(table.snapshots, ESTIMATE_SIGNATURES).set_index("signature")
    out = {}
    for k in ESTIMATE_SIGNATURES:
        r_std, r_sem, r_rep = [], [], []
        lam = ratio.loc[k, "ratio"]
        for _, row in agg.groupby("s0"):
            u = to_u(row["sigma"].to_numpy())
            m = row[f"{k}_mean"].to_numpy()
            sd, se = row[f"{k}_std"].to_numpy(), row[f"{k}_sem"].to_numpy()
            within = row[f"{k}_within"].to_numpy() if f"{k}_within" in row else sd
            per_run = (row["n_snapshots"] / row["n_runs"]).to_numpy()
            rep = within * np.sqrt(lam + 1.0 / per_run)
            for j in range(1, len(u) - 1):
                keep = np.arange(len(u)) != j
                err = abs(float(PchipInterpolator(u[keep], m[keep])(u[j])) - m[j])
                r_std.append(err / sd[j])
                r_sem.append(err / se[j])
                r_rep.append(err / rep[j])
        out[k] = {"median_err_over_std": float(np.median(r_std)), "max_err_over_std": float(np.max(r_std)),
                  "median_err_over_sem": float(np.median(r_sem)),
                  "between_run_ratio": float(lam), "replicated_points": int(ratio.loc[k, "points"]),
                  "median_err_over_replicate_spread": float(np.median(r_rep)) if np.isfinite(lam) else None}
        rep_txt = (f"   |err|/replicate spread median {out[k]['median_err_over_replicate_spread']:.2f}"
                   f" (between-run ratio {lam:.2f}, {out[k]['replicated_points']} points)") if np.isfinite(lam) else ""
        print(f"{k:32s} |err|/std median {out[k]['median_err_over_std']:.2f} max {out[k]['max_err_over_std']:.2f}"
              f"   |err|/sem median {out[k]['median_err_over_sem']:.2f}{rep_txt}")
    return out


if __name__ == "__main__":
    json.dumps(main())
