"""``hitgeom estimate STACK --types TYPES.csv -o OUT/``: the tension of a tissue with its interval."""

from __future__ import annotations

import sys
from pathlib import Path

from ._console import detail, progress, step
from ._inputs import add_input_arguments, load_tissue
from ._outputs import prepare_output, stamp

NAME = "estimate"
HELP = ("Estimate the heterotypic interfacial tension sigma (and s0) of a segmented stack, mesh or simulated "
        "tissue by inverting the calibration curves; writes estimate.json and estimate.png.")

#: what ``estimate`` writes, and the schema of estimate.json
OUTPUTS = ("estimate.json", "signatures.csv", "estimate.png")
SCHEMA = "hitgeom.estimate/1"
#: the bundled example stack (a simulated bilayer at sigma = 0.8, s0 = 5.55; recipe in sim/example/)
EXAMPLE = ("example_stack.ome.tif", "example_types.csv")


def add_arguments(parser) -> None:
    add_input_arguments(parser, stack_optional=True)  # --example needs no STACK
    parser.add_argument("--example", action="store_true",
                        help="run on the bundled example stack (a simulated bilayer at a known sigma)")
    parser.add_argument("--s0", type=float, help="preferred shape index, if known (default: estimated)")
    parser.add_argument("--calibration", help="calibration table directory (default: the one shipped with hitgeom)")
    parser.add_argument("--signatures", nargs="+", metavar="NAME", help="signatures to combine (default: all eight)")
    parser.add_argument("--n-boot", type=int, default=1000, help="bootstrap resamples (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap resamples (default 0)")
    parser.add_argument("--activity", choices=("unknown", "table"), default="unknown",
                        help="unknown (default): the tissue's activity may differ from the calibration's, and what "
                             "that does to the signatures widens the interval; table: the tissue moves as the "
                             "calibrated model (a simulated tissue at the table's activity)")
    parser.add_argument("--label-calibration", choices=("matched", "exact"), default="matched",
                        help="for a label volume: compare it with the calibration rasterised and measured at its own "
                             "resolution (matched, the default; computed once per resolution and cached) or with the "
                             "exact calibration plus a voxelisation error (exact)")
    parser.add_argument("--scheduler", help="Dask scheduler address for computing a matched calibration "
                                            "(default: a local cluster)")
    parser.add_argument("--json", action="store_true", help="print estimate.json to stdout instead of the table")
    parser.add_argument("--no-figure", action="store_true", help="skip estimate.png")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results of an earlier run in OUTPUT (only hitgeom's own files)")
    parser.add_argument("-o", "--output", help="output directory (default: estimate-STACKNAME/)")


def _describe(calibration) -> str:
    """One line on the calibration an estimate used (for --verbose)."""
    if not isinstance(calibration, dict):
        return str(calibration)
    return ", ".join(f"{k} {v}" for k, v in calibration.items() if not isinstance(v, (dict, list)))


def run(args) -> int:
    from .. import data
    from .._atomic import atomic_set
    from .._json import dumps
    from ..measure import exclusions
    from ..estimate import TooFewCells, estimate
    from ..signatures_registry import ESTIMATE_SIGNATURES

    if args.example:
        if args.stack:
            raise ValueError("give either a STACK or --example, not both")
        args.stack = str(data.path(EXAMPLE[0]))
        args.types = str(data.path(EXAMPLE[1]))
    elif not args.stack:
        raise ValueError("give a STACK to estimate (or --example for the bundled one)")
    if args.n_boot < 100:
        raise ValueError(f"--n-boot {args.n_boot} is too few for a covariance: use at least 100")
    out = prepare_output(args.output if args.output else f"estimate-{Path(args.stack).name.split('.')[0]}", OUTPUTS,
                         overwrite=args.overwrite)
    with step(args, "read and measured the tissue"):
        tissue, spacing, kind = load_tissue(args)
    detail(args, f"tissue: {len(tissue.cells)} cells ({kind}), unit {tissue.unit}, l0 = {tissue.l0:.4g} {tissue.unit}")
    names = tuple(args.signatures) if args.signatures else ESTIMATE_SIGNATURES
    source = {"stack": str(args.stack), "kind": kind, "types": args.types,
              "spacing_zyx": None if spacing is None else [float(v) for v in spacing],
              "unit": tissue.unit, "l0": tissue.l0, "measurement": tissue.measurement,
              "cells": int(len(tissue.cells))}
    try:
        with step(args, "estimate"):
            result = estimate(tissue, calibration=args.calibration, s0=args.s0, signatures=names, n_boot=args.n_boot,
                              seed=args.seed, activity=args.activity, label_calibration=args.label_calibration,
                              scheduler=args.scheduler,
                              progress=progress(args))
    except TooFewCells as exc:  # an answer too: recorded (verdict too_few_cells), then the one-line error
        record = {**exc.to_dict(), "input": source, "quality": tissue.measurement.get("quality")}
        with atomic_set(out, OUTPUTS) as files:
            files.path("estimate.json").write_text(dumps(stamp(record, SCHEMA)))
        raise
    detail(args, f"calibration: {_describe(result.calibration)}")
    record = result.to_dict()
    record["input"] = {**source, "systematics": None if result.systematics is None else
                       dict(zip(result.signatures, map(float, result.systematics)))}
    record["exclusions"] = exclusions(tissue)
    record["quality"] = tissue.measurement.get("quality")
    with step(args, f"wrote {out}"), atomic_set(out, OUTPUTS) as files:  # all or nothing
        files.path("estimate.json").write_text(dumps(stamp(record, SCHEMA)))
        result.per_signature.to_csv(files.path("signatures.csv"), index=False)
        if not args.no_figure:
            result.figure(files.path("estimate.png"), title=Path(args.stack).name)
    if args.json:
        print(dumps(stamp(record, SCHEMA)))
        return 0
    print(f"hitgeom estimate: {args.stack}  ({kind}, {result.n_interface_cells} interface cells)")
    print("  " + result.report().replace("\n", "\n  "))
    print(f"  wrote {out / 'estimate.json'}" + ("" if args.no_figure else f" and {out / 'estimate.png'}"), flush=True)
    for w in result.warnings:
        print(f"  warning: {w}", file=sys.stderr)
    return 0
