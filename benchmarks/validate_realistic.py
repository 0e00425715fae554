"""Validation of `hitgeom estimate` on realistic stacks (the tables and plot of docs/validation.md).

Usage:
    hitgeom calibrate sim/validation.toml -o validation/          # the held-out runs (Dask, resumable)
    python benchmarks/validate_realistic.py validation/ [--snapshots 2] [--paths exact periodic ...]

Every held-out run's last ``--snapshots`` snapshots are pushed through the label paths a real
stack takes, in micrometres (l0 = 7.3 um), and estimated against the shipped table with
``hitgeom.estimate.estimate`` as a user would call it (the calibration measured through the
label path at the stack's own resolution, computed once per resolution and cached):

    exact     the exact periodic tessellation
    periodic  a periodic label stack, 12 voxels per l0, z spacing 2x
    crop      75 % of the box in x and y (a finite stack, not periodic)
    coarse    6 voxels per l0, z spacing 3x
    noise     30 % of boundary voxels take a neighbour's label
    split     5 % of cells split in two (over-segmentation)
    merged    3 % of same-type neighbour pairs merged (under-segmentation)

Each estimate is resumable (one row per estimate in ``validation/realistic/estimates.csv``,
appended as it lands). Writes ``validation/realistic/summary.json`` and
``docs/validation_realistic.png`` and prints, per path, the 95 % coverage for sigma > 0, the
median relative error for sigma >= 0.3, the median 95 % width (hi / lo) and the below-detection
rate at sigma = 0, against the acceptance criteria.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from hitgeom.calibrate.runner import stored_states

#: the stack's cell length in micrometres (a typical epithelial cell)
L0_UM = 7.3
PATHS = ("exact", "periodic", "crop", "coarse", "noise", "split", "merged")
#: (voxels per l0, z factor) of each label path
RESOLUTION = {"coarse": (6.0, 3.0)}
DEFAULT_RESOLUTION = (12.0, 2.0)
CRITERIA = {"coverage95": 0.90, "median_rel_error": 0.35, "median_width": 10.0, "below_detection": 0.90}


def _stack(pts, types, box, path, seed):
    """(labels, spacing in um, type map) of one snapshot through one label path."""
    from hitgeom import data

    vox, zf = RESOLUTION.get(path, DEFAULT_RESOLUTION)
    pts = np.mod(pts + np.array([0.0, 0.0, 0.25]) * box, box)  # both interfaces inside the stack
    labels, spacing = data.rasterize(pts, box, voxels_per_l0=vox, z_factor=zf)
    tmap = pd.Series(np.array(["A", "B"])[types], index=np.arange(1, len(pts) + 1))
    if path == "crop":
        labels, _ = data.crop(labels, keep=(1.0, 0.75, 0.75))
    elif path == "noise":
        labels, _ = data.boundary_noise(labels, 0.30, seed=seed)
    elif path == "split":
        labels, rec = data.split_cells(labels, 0.05, seed=seed)
        tmap = pd.concat([tmap, pd.Series(tmap.loc[rec["label"].to_numpy()].to_numpy(),
                                          index=rec["new_label"].to_numpy())])
    elif path == "merged":
        labels, _ = data.merge_cells(labels, 0.03, types=tmap.to_dict(), seed=seed)
    return labels, spacing * L0_UM, tmap


def estimate_one(state, path, table, seed):
    from hitgeom import measure
    from hitgeom.estimate import estimate
    from hitgeom.geometry import tessellate

    with np.load(state) as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    if path == "exact":
        tissue = measure.Tissue.from_tessellation(tessellate(pts, box), types)
    else:
        labels, spacing, tmap = _stack(pts, types, box, path, seed)
        tissue = measure.from_labels(labels, spacing, types=tmap, unit="um")
    try:
        res = estimate(tissue, calibration=table, activity="table", progress=True)
    except ValueError as exc:  # a refusal is an answer: record it
        return {"refused": str(exc)}
    s = res.sigma
    return {"refused": "", "sigma_median": s["median"], "ci68_low": s["ci68"][0], "ci68_high": s["ci68"][1],
            "ci95_low": s["ci95"][0], "ci95_high": s["ci95"][1], "below_detection": s["below_detection"],
            "verdict": res.verdict, "s0_map": res.s0["map"], "chi2_p": res.consistency["p_value"],
            "n_interface_cells": res.n_interface_cells, "signatures": " ".join(res.signatures),
            "warnings": " | ".join(res.warnings)}


def report(df) -> dict:
    out = {}
    for path in [p for p in PATHS if p in set(df.path)]:
        g = df[df.path == path]
        ok = g[g.refused.fillna("") == ""]
        pos, zero, big = ok[ok.sigma_true > 0], ok[ok.sigma_true == 0], ok[ok.sigma_true >= 0.3]
        cover = ((pos.ci95_low <= pos.sigma_true) & (pos.sigma_true <= pos.ci95_high)).mean()
        rel = (np.abs(big.sigma_median - big.sigma_true) / big.sigma_true).median()
        width = ((pos.ci95_high + 0.01) / (pos.ci95_low + 0.01)).median()
        below = zero.below_detection.astype(bool).mean() if len(zero) else np.nan
        row = {"estimates": int(len(g)), "refused": int(len(g) - len(ok)),
               "coverage95_sigma>0": float(cover), "median_rel_error_sigma>=0.3": float(rel),
               "median_width95_hi/lo": float(width), "below_detection_at_sigma0": float(below),
               "warned": float((ok.warnings.fillna("") != "").mean()),
               "per_sigma_median": {f"{k:g}": float(v) for k, v in ok.groupby("sigma_true").sigma_median.median().items()}}
        row["meets"] = bool(cover >= CRITERIA["coverage95"] and rel <= CRITERIA["median_rel_error"]
                            and width <= CRITERIA["median_width"] and below >= CRITERIA["below_detection"])
        out[path] = row
    return out


def figure(df, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = [p for p in PATHS if p in set(df.path)]
    fig, axes = plt.subplots(2, 4, figsize=(15, 7.5), sharex=True, sharey=True)
    lim = [0.008, 8]
    for ax, name in zip(axes.ravel(), paths):
        g = df[(df.path == name) & (df.refused.fillna("") == "")]
        for s0, gg in g.groupby("s0_true"):
            x = (gg.sigma_true + 0.01) * (1 + (s0 - 5.55) * 0.3)
            y = gg.sigma_median + 0.01
            ax.errorbar(x, y, yerr=[np.maximum(y - (gg.ci95_low + 0.01), 0), np.maximum(gg.ci95_high + 0.01 - y, 0)],
                        fmt="o", ms=3, alpha=0.6, label=f"s0 = {s0:g}")
        ax.plot(lim, lim, "k--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(lim)
        ax.set_ylim(lim)
        ax.set_title(name)
        ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("true sigma + 0.01")
    for ax in axes[:, 0]:
        ax.set_ylabel("estimate + 0.01 (median, 95 %)")
    for ax in axes.ravel()[len(paths):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("validation")
    ap.add_argument("--calibration", default=None, help="table directory (default: the shipped table)")
    ap.add_argument("--snapshots", type=int, default=2, help="last snapshots of each run to estimate")
    ap.add_argument("--paths", nargs="+", default=list(PATHS), choices=PATHS)
    args = ap.parse_args(argv)
    from hitgeom._atomic import write_text_atomic
    from hitgeom.calibrate import default_table_path
    from hitgeom.estimate import load_calibration

    table = load_calibration(args.calibration or default_table_path())
    root = Path(args.validation)
    out = root / "realistic"
    out.mkdir(parents=True, exist_ok=True)
    csv = out / "estimates.csv"
    done = pd.read_csv(csv) if csv.exists() else pd.DataFrame(columns=["run_id", "snapshot", "path"])
    have = set(zip(done.run_id, done.snapshot.astype(int), done.path))
    runs = [json.loads(f.read_text()) for f in sorted((root / "runs").glob("*.json"))]
    if not runs:
        raise SystemExit(f"{root} holds no finished runs: run `hitgeom calibrate sim/validation.toml -o {root}`")
    for path in args.paths:
        for run in runs:
            states = stored_states(root / "work" / run["run_id"])[-args.snapshots:]
            for st in states:
                k = int(st.stem.split("_")[1])
                if (run["run_id"], k, path) in have:
                    continue
                row = {"run_id": run["run_id"], "snapshot": k, "path": path, "sigma_true": run["sigma"],
                       "s0_true": run["s0"], **estimate_one(st, path, table, seed=run["seed"] + k)}
                pd.DataFrame([row]).to_csv(csv, mode="a", header=not csv.exists() or csv.stat().st_size == 0,
                                           index=False)
            print(f"{path}: {run['run_id']} done", flush=True)
    df = pd.read_csv(csv)
    summary = report(df)
    summary["_criteria"] = CRITERIA
    summary["_command"] = "python benchmarks/validate_realistic.py " + " ".join(argv or [])
    print(json.dumps(summary, indent=2))
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2))
    figure(df, Path(__file__).resolve().parents[1] / "docs" / "validation_realistic.png")


if __name__ == "__main__":
    main()
