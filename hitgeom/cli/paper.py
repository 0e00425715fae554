"""``hitgeom paper RESULT -o OUT/``: recompute one of the paper's results (tables and figures)."""

from __future__ import annotations

import json

NAME = "paper"
HELP = ("Reproduce one of the paper's results: its tables (CSV) and figures (PNG) in OUT/. "
        "Results: bilayer (figures 2, 3, 6, S2 from the calibration sweep), dp-max, restoring, prisms, "
        "nine-cell, bcc, bcc-constructions, hcp, sorting (resumable: rerun with the same OUT to continue).")


def add_arguments(parser) -> None:
    from ..paper.reproduce import RESULTS

    parser.add_argument("result", choices=sorted(RESULTS), metavar="RESULT",
                        help=f"one of: {', '.join(sorted(RESULTS))}")
    parser.add_argument("-o", "--output", required=True, help="folder for the tables and figures")
    parser.add_argument("--quick", action="store_true", help="a small, fast version (seconds to a minute)")
    parser.add_argument("--calibration", default=None,
                        help="calibration table directory with snapshots (default: the shipped table)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--config", default=None,
                        help="sorting: campaign file with a [sorting] table (e.g. sim/sorting.toml)")
    parser.add_argument("--sweep", action="store_true",
                        help="restoring: the paper's sigma = 0.16 ... 0.32, three minimised states each (resumable)")
    parser.add_argument("--budget-min", type=float, default=None,
                        help="restoring / sorting: wall-clock minutes for this call; rerun with the same OUT to "
                             "continue (default: run to the end)")


def run(args) -> int:
    from ..paper.reproduce import reproduce

    options = {k: v for k, v in (("config", args.config), ("budget_min", args.budget_min),
                                                      ("sweep", args.sweep or None)) if v is not None}
    out = reproduce(args.result, args.output, quick=args.quick, table=args.calibration,
                    progress=not args.no_progress, **options)
    print(json.dumps({k: str(v) for k, v in out.items()}, indent=2))
    return 0
