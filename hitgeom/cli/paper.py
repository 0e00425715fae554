"""``hitgeom paper RESULT -o OUT/``: recompute one of the paper's results (tables and figures)."""

from __future__ import annotations

import json

NAME = "paper"
HELP = ("Reproduce one of the paper's results: its tables (CSV) and figures (PNG) in OUT/. "
        "Results: bilayer (figures 2, 3, 6, S2 from the calibration sweep), dp-max, restoring, prisms, "
        "nine-cell, bcc, hcp.")


def add_arguments(parser) -> None:
    from ..paper.reproduce import RESULTS

    parser.add_argument("result", choices=sorted(RESULTS), metavar="RESULT",
                        help=f"one of: {', '.join(sorted(RESULTS))}")
    parser.add_argument("-o", "--output", required=True, help="folder for the tables and figures")
    parser.add_argument("--quick", action="store_true", help="a small, fast version (seconds to a minute)")
    parser.add_argument("--calibration", default=None,
                        help="calibration table directory with snapshots (default: the shipped table)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from ..paper.reproduce import reproduce

    out = reproduce(args.result, args.output, quick=args.quick, table=args.calibration,
                    progress=not args.no_progress)
    print(json.dumps({k: str(v) for k, v in out.items()}, indent=2))
    return 0
