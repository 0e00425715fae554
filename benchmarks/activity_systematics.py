"""The activity systematic of the estimate, from activity variants paired with calibration runs.

Usage:
    python benchmarks/activity_systematics.py [--baseline sim/campaigns/steady]
        [--variants sim/campaigns/activity] [--min-variants 4] [--write]

Prints every signature's shift by every variant (paired runs, window means) and the activity
systematic's sd per signature at each tension with enough variants; ``--write`` stores the
covariances in ``hitgeom/data/files/activity_systematics.json``, which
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
    ap.add_argument("--min-variants", type=int, default=4)
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args(argv)
    import json

    shifts = paired_shifts(args.baseline, args.variants)
    print(shifts.pivot_table(index=["sigma", "signature"], columns="variant", values="shift").to_string(
        float_format=lambda x: f"{x:+.4f}"))
    doc = activity_systematics(shifts, min_variants=args.min_variants)
    for p in doc["points"]:
        sd = np.sqrt(np.diag(np.asarray(p["covariance"])))
        print(f"s0 = {p['s0']:g}, sigma = {p['sigma']:g} ({p['n_variants']} variants): sd",
              ", ".join(f"{k} {v:.4f}" for k, v in zip(doc["signatures"], sd)))
    if args.write:
        doc = {"command": "python benchmarks/activity_systematics.py " + shlex.join(sys.argv[1:] if argv is None else argv),
               **doc}
        path = data.path("activity_systematics.json")
        write_text_atomic(path, json.dumps(doc, indent=2) + "\n")
        print("wrote", path)


if __name__ == "__main__":
    main()
