"""Leave-one-sigma-out cross-validation of `hitgeom estimate` on the calibration's own runs.

Usage: python benchmarks/cross_validate.py [TABLE_DIR] [--snapshots 4]

For each interior sigma of the grid, the table is rebuilt without that sigma column (so the
estimate must interpolate across a gap twice as wide as the real grid's), and every snapshot of
every run at that sigma (``TABLE_DIR/work/RUN_ID/snapshot_K.npz``) is estimated on the exact
tessellation against it. Prints the coverage of the 68 / 95 % intervals and the median relative
error per held-out sigma; writes TABLE_DIR/cross_validation.csv.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hitgeom.calibrate.runner import stored_states


def main(argv=None):
    import pandas as pd

    from hitgeom import measure
    from hitgeom.calibrate import CalibrationTable, default_table_path
    from hitgeom.estimate import estimate
    from hitgeom.geometry import tessellate

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table", nargs="?", default=str(default_table_path()))
    ap.add_argument("--snapshots", type=int, default=4, help="snapshots per run to estimate (the last ones)")
    ap.add_argument("--n-boot", type=int, default=500)
    args = ap.parse_args(argv)
    root = Path(args.table)
    full = CalibrationTable.load(root)
    sigmas = full.sigma_grid[1:-1]
    rows = []
    for held in sigmas:
        t = CalibrationTable(snapshots=full.snapshots[full.snapshots.sigma != held],
                             runs=full.runs[full.runs.sigma != held],
                             aggregate=full.aggregate[full.aggregate.sigma != held], meta=dict(full.meta, campaign=None))
        for run in full.runs[full.runs.sigma == held].itertuples():
            states = stored_states(root / "work" / run.run_id)[-args.snapshots:]
            for st in states:
                with np.load(st) as d:
                    tissue = measure.Tissue.from_tessellation(tessellate(d["positions"], d["box"]), d["types"].astype(int))
                r = estimate(tissue, calibration=t, n_boot=args.n_boot, activity="table")
                s = r.sigma
                rows.append({"sigma_true": held, "s0_true": run.s0, "run_id": run.run_id, "state": st.name,
                             "median": s["median"], "ci68_low": s["ci68"][0], "ci68_high": s["ci68"][1],
                             "ci95_low": s["ci95"][0], "ci95_high": s["ci95"][1], "s0_map": r.s0["map"],
                             "s0_ci95_low": r.s0["ci95"][0], "s0_ci95_high": r.s0["ci95"][1],
                             "below_detection": s["below_detection"], "p_value": r.consistency["p_value"]})
        print(f"sigma = {held:g} done", flush=True)
    df = pd.DataFrame(rows)
    df.to_csv(root / "cross_validation.csv", index=False)
    df["in95"] = (df.ci95_low <= df.sigma_true) & (df.sigma_true <= df.ci95_high)
    df["in68"] = (df.ci68_low <= df.sigma_true) & (df.sigma_true <= df.ci68_high)
    df["s0_in95"] = (df.s0_ci95_low <= df.s0_true) & (df.s0_true <= df.s0_ci95_high)
    df["rel_err"] = np.abs(df["median"] - df.sigma_true) / df.sigma_true
    per = df.groupby("sigma_true").agg(n=("in95", "size"), coverage95=("in95", "mean"), coverage68=("in68", "mean"),
                                      median_rel_error=("rel_err", "median"), median_estimate=("median", "median"),
                                      s0_coverage95=("s0_in95", "mean"))
    print(per.round(3).to_string())
    summary = {"estimates": int(len(df)), "coverage95": float(df.in95.mean()), "coverage68": float(df.in68.mean()),
               "median_rel_error_sigma>=0.3": float(df[df.sigma_true >= 0.3].rel_err.median()),
               "s0_coverage95": float(df.s0_in95.mean())}
    print(json.dumps(summary, indent=2))
    return per, summary


if __name__ == "__main__":
    main()
