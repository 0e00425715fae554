"""How much boundary noise moves each signature, with and without the majority filter.

Usage: python benchmarks/boundary_noise.py [--states N] [--noise 0.1 0.3] [--smoothing 0 1 2]

Calibration snapshots (the shipped table's ``work/*/snapshot_3.npz``, a spread of s0 and sigma)
are rasterised at 12 voxels per l0 with z spacing 2x and their boundaries made noisy with
``hitgeom.data.boundary_noise`` (a fraction of the voxels on a cell-cell boundary take a
neighbour's label). For each smoothing (passes of the majority filter, ``from_labels(...,
smoothing=)``) it prints, per signature, the median over states of |noisy - clean| / (bootstrap
sd of the clean stack): below 1, the noise moves the signature by less than its sampling error.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

STATES = ["s0-5.400_sigma-0.1000_r0", "s0-5.500_sigma-0.6000_r0", "s0-5.500_sigma-2.4000_r0",
          "s0-5.600_sigma-0.3000_r0", "s0-5.700_sigma-1.2000_r0", "s0-5.300_sigma-0.0000_r0",
          "s0-5.500_sigma-0.0000_r0", "s0-5.600_sigma-4.0000_r0"]


def main(argv=None):
    from hitgeom import data, measure
    from hitgeom.calibrate import default_table_path
    from hitgeom.measure.bootstrap import ESTIMATE_SIGNATURES, signature_samples

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=len(STATES))
    ap.add_argument("--noise", type=float, nargs="+", default=[0.1, 0.3])
    ap.add_argument("--smoothing", type=int, nargs="+", default=[0, 1, 2])
    args = ap.parse_args(argv)
    rows = []
    for run in STATES[: args.states]:
        with np.load(default_table_path() / "work" / run / "snapshot_3.npz") as d:
            pts, types, box = d["positions"], d["types"].astype(int), d["box"]
        pts = np.mod(pts + np.array([0.0, 0.0, 0.25]) * box, box)
        clean, sp = data.rasterize(pts, box, voxels_per_l0=12, z_factor=2)
        tmap = pd.Series(np.array(["A", "B"])[types], index=np.arange(1, len(pts) + 1))
        noisy = {f: data.boundary_noise(clean, f, seed=7)[0] for f in args.noise}
        for s in args.smoothing:
            ref, boots, _ = signature_samples(measure.from_labels(clean, sp, types=tmap, unit="l0", smoothing=s),
                                              n_boot=300)
            sd = boots.std()
            for f, lab in noisy.items():
                val = signature_samples(measure.from_labels(lab, sp, types=tmap, unit="l0", smoothing=s), n_boot=1)[0]
                for k in ESTIMATE_SIGNATURES:
                    rows.append({"state": run, "smoothing": s, "noise": f, "signature": k,
                                 "shift_in_sd": abs(val[k] - ref[k]) / sd[k]})
        print(run, "done", flush=True)
    df = pd.DataFrame(rows)
    table = df.groupby(["signature", "noise", "smoothing"])["shift_in_sd"].median().unstack(["noise", "smoothing"])
    print("median |noisy - clean| / bootstrap sd, over", df.state.nunique(), "states (12 vox/l0, z 2x)")
    print(table.round(2).to_string())


if __name__ == "__main__":
    main()
