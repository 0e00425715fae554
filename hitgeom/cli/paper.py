"""``hitgeom paper RESULT -o OUT/``: recompute one of the paper's results (tables and figures)."""

from __future__ import annotations

import json

from ._console import kernels_ready, progress
from ._outputs import check_writable

NAME = "paper"
HELP = ("Reproduce one of the paper's results: its tables (CSV) and figures (PNG) in OUT/. "
        "Results: bilayer (figures 2, 3, 6, S2 from the calibration sweep), dp-max, restoring, prisms, "
        "nine-cell, bcc, bcc-constructions, hcp, sorting, noise-floor (restoring --sweep, sorting and noise-floor are "
        "resumable: rerun with the same OUT to continue).")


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
    parser.add_argument("--grown", action="store_true",
                        help="restoring --sweep: grow the states at each target sigma (bilayer start, kinetic "
                             "engine) instead of taking calibration snapshots (resumable, in OUT/grow/, OUT/grown/)")
    parser.add_argument("--n", type=int, default=None,
                        help="restoring --sweep --grown, noise-floor: cells per state (default 216)")
    parser.add_argument("--steps", type=int, default=None,
                        help="restoring --sweep --grown, noise-floor: dynamics steps per grown state (default 20000, "
                             "noise-floor 40000; dt = 0.01)")
    parser.add_argument("--states", type=int, default=None,
                        help="noise-floor: independent grown states per sigma (default 3)")
    parser.add_argument("--spacing", type=int, default=None,
                        help="restoring --sweep --grown: the states of a sigma are snapshots of one run this many "
                             "steps apart, the last at --steps (default: independent runs, one per state)")
    parser.add_argument("--max-iter", type=int, default=None,
                        help="restoring --sweep: FIRE iterations per state (default 3000); noise-floor: "
                             "steepest-descent steps per state (default 1000000)")
    parser.add_argument("--budget-min", type=float, default=None,
                        help="restoring / sorting / noise-floor: wall-clock minutes for this call; rerun with the same "
                             "OUT to continue (default: run to the end)")


def _check(args) -> None:
    """Refuse option combinations and values that make no sense (a one-line ValueError)."""
    floor = args.result == "noise-floor"
    if args.grown and not (args.result == "restoring" and args.sweep):
        raise ValueError("--grown belongs to 'restoring --sweep'")
    for name in ("n", "steps"):
        if getattr(args, name) is not None and not (args.grown or floor):
            raise ValueError(f"--{name} is for 'restoring --sweep --grown' and 'noise-floor'")
    if args.spacing is not None and not args.grown:
        raise ValueError("--spacing is for 'restoring --sweep --grown'")
    if args.states is not None and not floor:
        raise ValueError("--states is for 'noise-floor'")
    if args.max_iter is not None and not (args.result == "restoring" and args.sweep or floor):
        raise ValueError("--max-iter belongs to 'restoring --sweep' and 'noise-floor'")
    for name, low in (("n", 8), ("steps", 1), ("spacing", 1), ("max_iter", 1), ("states", 1)):
        v = getattr(args, name)
        if v is not None and v < low:
            raise ValueError(f"--{name.replace('_', '-')} must be at least {low}; got {v}")
    if args.budget_min is not None and not args.budget_min > 0:
        raise ValueError(f"--budget-min must be positive; got {args.budget_min}")


def run(args) -> int:
    from ..paper.reproduce import reproduce

    _check(args)
    check_writable(args.output)  # resumable: an OUT of an earlier call is continued, never refused
    kernels_ready(args)
    options = {k: v for k, v in (("config", args.config), ("budget_min", args.budget_min),
                                 ("sweep", args.sweep or None), ("grown", args.grown or None), ("n", args.n),
                                 ("steps", args.steps), ("spacing", args.spacing), ("max_iter", args.max_iter),
                                 ("states", args.states))
               if v is not None}
    out = reproduce(args.result, args.output, quick=args.quick, table=args.calibration,
                    progress=progress(args), **options)
    print(json.dumps({k: str(v) for k, v in out.items()}, indent=2))
    return 0
