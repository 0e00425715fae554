"""Validation of `hitgeom estimate` on held-out simulations (the tables and plots of docs/validation.md).

Usage:
    hitgeom calibrate sim/validation.toml -o validation/          # the held-out runs
    python benchmarks/validate_estimate.py validation/ [--calibration DIR] [--label-snapshots 2]

For every measured snapshot of every run in ``validation/work/*/snapshot_K.npz`` it estimates
sigma on the exact tessellation and, for the last ``--label-snapshots`` snapshots of each run,
on the label path (rasterised at 12 voxels per l0 with z spacing 2x, shifted a quarter box in z;
``benchmarks/validate_realistic.py`` validates the label paths a real stack takes).
Writes ``validation/estimates.csv`` and ``docs/validation_recovery.png``, and prints coverage of
the 95 % intervals, the median relative error for sigma >= 0.3, the below-detection rate at
sigma = 0 and the agreement of the label path with the exact path.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hitgeom.calibrate.runner import stored_states


def _estimate_exact(state, table):
    from hitgeom import measure
    from hitgeom.estimate import estimate
    from hitgeom.geometry import tessellate

    with np.load(state) as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    return estimate(measure.Tissue.from_tessellation(tessellate(pts, box), types), calibration=table, activity="table")


def _estimate_labels(state, table, voxels, z_factor):
    import pandas as pd

    from hitgeom import data, measure
    from hitgeom.estimate import estimate

    with np.load(state) as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    pts = np.mod(pts + np.array([0.0, 0.0, 0.25]) * box, box)
    labels, spacing = data.rasterize(pts, box, voxels_per_l0=voxels, z_factor=z_factor)
    tmap = pd.Series(np.array(["A", "B"])[types], index=np.arange(1, len(pts) + 1))
    tissue = measure.from_labels(labels, spacing, types=tmap, progress=False)
    return estimate(tissue, calibration=table, activity="table", progress=False)  # the calibration seen at its resolution


def _row(res, **kw):
    s = res.sigma
    return {**kw, "sigma_map": s["map"], "sigma_median": s["median"], "ci68_low": s["ci68"][0],
            "ci68_high": s["ci68"][1], "ci95_low": s["ci95"][0], "ci95_high": s["ci95"][1],
            "upper95": s["upper95"], "below_detection": s["below_detection"], "s0_map": res.s0["map"],
            "s0_ci95_low": res.s0["ci95"][0], "s0_ci95_high": res.s0["ci95"][1],
            "chi2_p": res.consistency["p_value"], "n_interface_cells": res.n_interface_cells,
            "n_warnings": len(res.warnings)}


def report(df) -> dict:
    out = {}
    for path, g in df.groupby("path"):
        pos = g[g.sigma_true > 0]  # at sigma = 0 the criterion is "below detection", not coverage
        zero = g[g.sigma_true == 0]
        big = g[g.sigma_true >= 0.3]
        rel = np.abs(big.sigma_median - big.sigma_true) / big.sigma_true
        out[path] = {
            "estimates": int(len(g)), "runs": int(g.run_id.nunique()),
            "coverage95_sigma>0": float(((pos.ci95_low <= pos.sigma_true) & (pos.sigma_true <= pos.ci95_high)).mean()),
            "coverage68_sigma>0": float(((pos.ci68_low <= pos.sigma_true) & (pos.sigma_true <= pos.ci68_high)).mean()),
            "runs_sigma>0": int(pos.run_id.nunique()),
            "median_rel_error_sigma>=0.3": float(rel.median()) if len(rel) else None,
            "below_detection_at_sigma0": float(zero.below_detection.mean()) if len(zero) else None,
            "false_below_detection_sigma>=0.3": float(big.below_detection.mean()) if len(big) else None,
            "s0_coverage95": float(((g.s0_ci95_low <= g.s0_true) & (g.s0_true <= g.s0_ci95_high)).mean()),
            "per_sigma_median_estimate": {f"{k:g}": float(v) for k, v in g.groupby("sigma_true").sigma_median.median().items()},
        }
    return out


def figure(df, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, (name, g) in zip(axes, df.groupby("path")):
        for s0, gg in g.groupby("s0_true"):
            x = gg.sigma_true + 0.01 + (s0 - 5.55) * 0.02 * (gg.sigma_true + 0.01)
            y = gg.sigma_median + 0.01
            ax.errorbar(x, y, yerr=[y - (gg.ci95_low + 0.01), gg.ci95_high + 0.01 - y], fmt="o", ms=3,
                        alpha=0.6, label=f"s0 = {s0:g}")
        lim = [0.008, 6]
        ax.plot(lim, lim, "k--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(lim)
        ax.set_ylim(lim)
        ax.set_xlabel("true sigma + 0.01")
        ax.set_ylabel("estimated sigma + 0.01 (median, 95 %)")
        ax.set_title(f"{name} path")
        ax.legend(fontsize=8)
    for ax in axes[df.path.nunique():]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    import pandas as pd

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("validation")
    ap.add_argument("--calibration", default=None)
    ap.add_argument("--label-snapshots", type=int, default=0,
                    help="also estimate the last K snapshots of each run on a periodic label stack (default 0: "
                         "benchmarks/validate_realistic.py validates the label paths)")
    ap.add_argument("--voxels", type=float, default=12.0)
    ap.add_argument("--z-factor", type=float, default=2.0)
    args = ap.parse_args(argv)
    from hitgeom.estimate import load_calibration

    table = load_calibration(args.calibration)
    root = Path(args.validation)
    rows = []
    for res_file in sorted((root / "runs").glob("*.json")):
        run = json.loads(res_file.read_text())
        states = stored_states(root / "work" / run["run_id"])
        truth = {"run_id": run["run_id"], "sigma_true": run["sigma"], "s0_true": run["s0"]}
        for k, st in enumerate(states):
            rows.append(_row(_estimate_exact(st, table), path="exact", snapshot=k, **truth))
            if k >= len(states) - args.label_snapshots:
                rows.append(_row(_estimate_labels(st, table, args.voxels, args.z_factor), path="labels",
                                 snapshot=k, **truth))
        print(run["run_id"], "done", flush=True)
    df = pd.DataFrame(rows)
    df.to_csv(root / "estimates.csv", index=False)
    # label vs exact on the same snapshots: do the intervals overlap, and by how much do they differ?
    both = df[df.path == "exact"].merge(df[df.path == "labels"], on=["run_id", "snapshot"], suffixes=("", "_lab"))
    overlap = (both.ci95_low <= both.ci95_high_lab) & (both.ci95_low_lab <= both.ci95_high)
    summary = report(df)
    if len(both):
        summary["labels_vs_exact"] = {"pairs": int(len(both)), "ci95_overlap": float(overlap.mean()),
                                      "median_abs_log_ratio": float(np.median(np.abs(np.log((both.sigma_median_lab + 0.01)
                                                                                            / (both.sigma_median + 0.01)))))}
    print(json.dumps(summary, indent=2))
    (root / "validation_summary.json").write_text(json.dumps(summary, indent=2))
    figure(df, Path(__file__).resolve().parents[1] / "docs" / "validation_recovery.png")


if __name__ == "__main__":
    main()
