"""Systematic error of every estimate signature on the label path (voxelisation alone).

Usage: python benchmarks/label_systematics.py STATE.npz [STATE.npz ...] [--voxels 12] [--write]

Each state (positions, types, box: e.g. the snapshot_K.npz files a calibration sweep keeps) is
shifted by a quarter box in z (so a bilayer's interfaces lie inside the stack), rasterised at
``--voxels`` voxels per l0 with z spacing 1x, 2x and 3x, and measured with
``hitgeom.measure.from_labels``. Its signatures are compared with those of the exact tissue on
the same cells (the cells the label path keeps). Prints, per z factor, the mean and the root
mean square of (label - exact) for each signature; ``--write`` stores the RMS values in
``hitgeom/data/files/label_systematics.json``, which ``hitgeom estimate`` adds in quadrature to
the error of a label-volume estimate.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def compare(state, voxels, z_factor):
    import pandas as pd

    from hitgeom import data, measure
    from hitgeom.geometry import tessellate
    from hitgeom.measure.bootstrap import ESTIMATE_SIGNATURES, signature_samples

    with np.load(state) as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    pts = np.mod(pts + np.array([0.0, 0.0, 0.25]) * box, box)
    labels, spacing = data.rasterize(pts, box, voxels_per_l0=voxels, z_factor=z_factor)
    names = np.array(["A", "B"])[types]
    tmap = pd.Series(names, index=np.arange(1, len(pts) + 1))
    lab = measure.from_labels(labels, spacing, types=tmap, smoothing=0, quality=False, progress=False)
    exact = measure.Tissue.from_tessellation(tessellate(pts, box), types)
    # the exact tissue on the label path's cells: flag what the label path flags
    flagged = lab.cells["cut"].to_numpy(bool) | lab.cells["background"].to_numpy(bool)
    gone = set(lab.cells["label"].to_numpy()[flagged] - 1)
    exact.cells["cut"] = exact.cells["label"].isin(gone).to_numpy()
    vl, _, cl = signature_samples(lab, n_boot=1)
    ve, _, ce = signature_samples(exact, n_boot=1)
    return {k: float(vl[k] - ve[k]) for k in ESTIMATE_SIGNATURES}, cl["n_interface_cells"], ce["n_interface_cells"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("states", nargs="+")
    ap.add_argument("--voxels", type=float, default=12.0)
    ap.add_argument("--z-factors", type=float, nargs="+", default=[1.0, 2.0, 3.0])
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args(argv)
    entries = []
    for zf in args.z_factors:
        diffs = []
        for s in args.states:
            d, nl, ne = compare(s, args.voxels, zf)
            diffs.append(d)
        keys = list(diffs[0])
        arr = np.array([[d[k] for k in keys] for d in diffs])
        ok = np.isfinite(arr)
        mean = {k: float(np.mean(arr[ok[:, i], i])) for i, k in enumerate(keys)}
        rms = {k: float(np.sqrt(np.mean(arr[ok[:, i], i] ** 2))) for i, k in enumerate(keys)}
        entries.append({"voxels_per_l0": args.voxels, "z_factor": zf, "n_states": len(args.states),
                        "mean": mean, "rms": rms})
        print(f"z factor {zf:g} ({len(args.states)} states, {args.voxels:g} voxels per l0): label - exact")
        for k in keys:
            print(f"  {k:32s} mean {mean[k]:+.4f}  rms {rms[k]:.4f}")
    if args.write:
        out = Path(__file__).resolve().parents[1] / "hitgeom" / "data" / "files" / "label_systematics.json"
        out.write_text(json.dumps({"command": "python benchmarks/label_systematics.py " + " ".join(
            args.states) + f" --voxels {args.voxels:g} --write", "entries": entries}, indent=2))
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
