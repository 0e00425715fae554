"""How far the estimate moves when the tissue's activity is not the table's (docs/calibration.md).

Usage:
    python benchmarks/activity_shift.py [--baseline sim/campaigns/steady]
        [--variants sim/campaigns/activity] [--calibration DIR] [--out docs/validation/activity_shift.csv]

Every activity variant's run (``VARIANTS/NAME/runs/*.json``, v0 or D_r other than the table's) is
paired with the baseline campaign's run at the same (s0, sigma, replicate): the same start and
noise stream, only the activity differs. For each stored state of both runs
(``work/RUN_ID/snapshot_K.npz``) sigma is estimated on the exact tessellation against the
calibration table (default: the shipped one), without the activity systematic
(``activity="table"``) and with it (``unknown_*`` columns). Writes one row per state (``--out``)
and prints, per variant and point, the median estimate of the baseline and of the variant, the
shift in u = log10(sigma + 0.01) and the baseline's median 95 % half-width in u (both without the
term): a shift larger than the half-width moves the estimate by more than its interval.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from hitgeom.calibrate.runner import stored_states
from hitgeom.signatures_registry import to_u


def _estimate(state, table):
    from hitgeom import measure
    from hitgeom.estimate import estimate
    from hitgeom.geometry import tessellate

    with np.load(state) as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    tissue = measure.Tissue.from_tessellation(tessellate(pts, box), types)
    res = estimate(tissue, calibration=table, activity="table", progress=False)
    s = res.sigma
    unk = estimate(tissue, calibration=table, activity="unknown", progress=False).sigma
    return {"sigma_median": s["median"], "ci95_low": s["ci95"][0], "ci95_high": s["ci95"][1], "s0_map": res.s0["map"],
            "unknown_sigma_median": unk["median"], "unknown_ci95_low": unk["ci95"][0],
            "unknown_ci95_high": unk["ci95"][1]}


def _runs(root: Path) -> dict:
    out = {}
    for f in sorted((root / "runs").glob("*.json")):
        run = json.loads(f.read_text())
        out[(round(run["s0"], 6), round(run["sigma"], 6), run["replicate"])] = run
    return out


def estimates(baseline: Path, variants: Path, table) -> pd.DataFrame:
    """One row per stored state of every paired run: variant, point, which side, estimate."""
    base = _runs(baseline)
    rows = []
    for vdir in sorted(p for p in variants.iterdir() if (p / "runs").is_dir()):
        for key, run in _runs(vdir).items():
            if key not in base:
                continue
            for side, root, r in (("baseline", baseline, base[key]), ("variant", vdir, run)):
                for k, st in enumerate(stored_states(root / "work" / r["run_id"])):
                    rows.append({"variant": vdir.name, "s0": key[0], "sigma": key[1], "replicate": key[2],
                                 "side": side, "state": k, **_estimate(st, table)})
            print(vdir.name, run["run_id"], "done", flush=True)
    return pd.DataFrame(rows)


def summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per variant and point: median estimates, the shift in u and the baseline's 95 % half-width in u."""
    df = df.assign(u=to_u(df.sigma_median),
                   half_width_u=0.5 * (to_u(df.ci95_high) - to_u(df.ci95_low)))
    g = df.groupby(["variant", "s0", "sigma", "side"])
    med = g[["sigma_median", "u", "half_width_u"]].median().unstack("side")
    out = pd.DataFrame({
        "sigma_baseline": med["sigma_median"]["baseline"], "sigma_variant": med["sigma_median"]["variant"],
        "shift_u": med["u"]["variant"] - med["u"]["baseline"],
        "half_width95_u": med["half_width_u"]["baseline"],
    })
    out["shift_over_half_width"] = out.shift_u.abs() / out.half_width95_u
    return out.reset_index()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="sim/campaigns/steady")
    ap.add_argument("--variants", default="sim/campaigns/activity")
    ap.add_argument("--calibration", default=None)
    ap.add_argument("--out", default="docs/validation/activity_shift.csv")
    args = ap.parse_args(argv)
    from hitgeom.estimate import load_calibration

    df = estimates(Path(args.baseline), Path(args.variants), load_calibration(args.calibration))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out, index=False)
    print(summary(df).to_string(index=False, float_format=lambda x: f"{x:.3g}"))


if __name__ == "__main__":
    main()
