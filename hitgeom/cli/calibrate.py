"""``hitgeom calibrate CAMPAIGN.toml -o TABLE_DIR/``: a calibration sweep on Dask, resumable."""

from __future__ import annotations

import json
from pathlib import Path

from ._console import detail, kernels_ready, progress, step
from ._outputs import check_writable

NAME = "calibrate"
HELP = ("Run a calibration campaign (bilayer steady states over s0 x sigma x replicates) on Dask and "
        "write the calibration table; rerun the same command to resume an interrupted sweep.")


def add_arguments(parser) -> None:
    parser.add_argument("campaign", help="campaign TOML ([campaign], [protocol], [simulation]; see sim/calibration.toml)")
    parser.add_argument("-o", "--output", required=True, help="table directory (created; reused to resume)")
    parser.add_argument("--scheduler", help="address of an existing Dask scheduler (default: a local cluster)")
    parser.add_argument("--workers", type=int, help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--dry-run", action="store_true", help="list the pending runs and their cost, run nothing")
    parser.add_argument("--keep-work", action="store_true", help="keep each run's simulation directory")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from ..calibrate import Campaign, calibrate, pending_runs

    check_writable(args.output)  # resumable: a table directory is reused, never refused
    campaign = Campaign.from_toml(args.campaign)
    if args.workers is not None and args.workers < 1:
        raise ValueError("--workers must be at least 1")
    todo = pending_runs(campaign, args.output)
    if args.dry_run:
        print(json.dumps({"campaign": campaign.name, "runs": len(campaign.runs()), "pending": len(todo),
                          "steps_per_run": campaign.steps, "n": campaign.base.n,
                          "pending_ids": [s.run_id for s in todo]}, indent=2))
        return 0
    detail(args, f"campaign {campaign.name}: {len(todo)} of {len(campaign.runs())} runs pending")
    kernels_ready(args)  # compiled once here rather than in every worker
    with step(args, "calibration runs"):
        table = calibrate(campaign, Path(args.output), scheduler=args.scheduler, n_workers=args.workers,
                          progress=progress(args), keep_work=args.keep_work)
    from .._atomic import atomic_path
    from ..calibrate.figure import calibration_figure

    with atomic_path(Path(args.output) / "calibration.png") as tmp:
        calibration_figure(table, Path(str(tmp) + ".png"))
        Path(str(tmp) + ".png").replace(tmp)
    drifting = {k: round(v["t"], 1) for k, v in table.meta.get("drift", {}).items() if abs(v["t"]) > 3}
    print(json.dumps({"table": str(args.output), "runs": int(len(table.runs)), "grid_points": int(len(table.aggregate)),
                      "cpu_hours": round(table.meta["cpu_hours"], 3), "still_drifting_t": drifting}, indent=2))
    return 0
