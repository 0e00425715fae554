"""The activity systematic of the estimate, from activity variants paired with calibration runs.

Usage:
    python benchmarks/activity_systematics.py [--baseline sim/campaigns/steady]
        [--variants sim/campaigns/activity] [--calibration DIR] [--min-variants 1] [--write]

Prints every signature's shift by every variant (paired runs, window means) and, at each tension
with at least ``--min-variants`` variants, the activity systematic's sd per signature: the raw
root-mean-square shift, the run-to-run noise taken off (from the between-run ratio of the
calibration table, default the shipped one) and what is left; ``--write`` stores the covariances
in ``hitgeom/data/files/activity_systematics.json``, which
``hitgeom.estimate.estimate(..., activity="unknown")`` (the default) reads.
"""

from __future__ import annotations

import argparse
import shlex
import sys

import numpy as np

from hitgeom import data
from hitgeom._atomic import write_text_atomic
from hitgeom.calibrate.activity import activity_systematics, paired_shifts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="sim/campaigns/steady")
    ap.add_argument("--variants", default="sim/campaigns/activity")
    ap.add_argument("--calibration", default=None, help="table whose between-run ratio measures run-to-run noise")
    ap.add_argument("--min-variants", type=int, default=1)
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args(argv)
    import json

    shifts = paired_shifts(args.baseline, args.variants)
    print(shifts.pivot_table(index=["sigma", "signature"], columns="variant", values="shift").to_string(
        float_format=lambda x: f"{x:+.4f}"))
    from hitgeom.estimate import CalibrationModel, load_calibration

    names = list(dict.fromkeys(shifts["signature"]))
    model = CalibrationModel.from_table(load_calibration(args.calibration, names), names)
    ratio = None if model.between_ratio is None else dict(zip(names, map(float, model.between_ratio)))
    doc = activity_systematics(shifts, between_ratio=ratio, min_variants=args.min_variants)
    for p in doc["points"]:
        sd = np.sqrt(np.diag(np.asarray(p["covariance"])))
        print(f"s0 = {p['s0']:g}, sigma = {p['sigma']:g} ({', '.join(p['variants'])}): sd (raw, noise, kept)")
        for k, a, b, c in zip(doc["signatures"], p["raw_sd"], p["noise_sd"], sd):
            print(f"    {k:30s} {a:.4f} {b:.4f} {c:.4f}")
    if args.write:
        doc = {"command": "python benchmarks/activity_systematics.py " + shlex.join(sys.argv[1:] if argv is None else argv),
               **doc}
        path = data.path("activity_systematics.json")
        write_text_atomic(path, json.dumps(doc, indent=2) + "\n")
        print("wrote", path)


if __name__ == "__main__":
    main()
