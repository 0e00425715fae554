"""Is the calibration grid dense enough? Leave-one-out interpolation error against the spread.

Usage: python benchmarks/calibration_interpolation.py [TABLE_DIR]

For every interior sigma grid point of every s0 row, the signature means are interpolated
(PCHIP in u = log10(sigma + 0.01), as hitgeom.estimate does) from the row without that point and
compared with the point's own mean. Prints, per signature, the median and largest
|error| / single-snapshot spread and |error| / standard error of the mean; values below 1 mean
interpolating between grid points errs less than the replicate spread.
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
    agg = table.aggregate.sort_values(["s0", "sigma"])
    out = {}
    for k in ESTIMATE_SIGNATURES:
        r_std, r_sem = [], []
        for _, row in agg.groupby("s0"):
            u = to_u(row["sigma"].to_numpy())
            m = row[f"{k}_mean"].to_numpy()
            sd, se = row[f"{k}_std"].to_numpy(), row[f"{k}_sem"].to_numpy()
            for j in range(1, len(u) - 1):
                keep = np.arange(len(u)) != j
                err = abs(float(PchipInterpolator(u[keep], m[keep])(u[j])) - m[j])
                r_std.append(err / sd[j])
                r_sem.append(err / se[j])
        out[k] = {"median_err_over_std": float(np.median(r_std)), "max_err_over_std": float(np.max(r_std)),
                  "median_err_over_sem": float(np.median(r_sem))}
        print(f"{k:32s} |err|/std median {out[k]['median_err_over_std']:.2f} max {out[k]['max_err_over_std']:.2f}"
              f"   |err|/sem median {out[k]['median_err_over_sem']:.2f}")
    return out


if __name__ == "__main__":
    json.dumps(main())
