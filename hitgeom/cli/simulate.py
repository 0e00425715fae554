"""``hitgeom simulate CONFIG.toml -o RUN/``: a run of the Voronoi model with checkpoints."""

from __future__ import annotations

import json
from pathlib import Path

NAME = "simulate"
HELP = "Run the 3D Voronoi model (self-propelled dynamics) from a TOML config into a run directory."


def add_arguments(parser) -> None:
    parser.add_argument("config", nargs="?", help="TOML file with a [simulation] table (not needed with --resume)")
    parser.add_argument("-o", "--output", required=True, help="run directory (created)")
    parser.add_argument("--resume", action="store_true", help="continue the run in OUTPUT from its checkpoint")
    parser.add_argument("--steps", type=int, help="override the number of steps of a new run")
    parser.add_argument("--parquet", action="store_true", help="also write the log as log.parquet (needs pyarrow)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from ..sim import SimParams, Simulation

    out = Path(args.output)
    if args.resume:
        params = SimParams.from_toml(args.config) if args.config else None
        sim = Simulation(params, out, resume=True, progress=not args.no_progress)
    else:
        if not args.config:
            raise ValueError("give a CONFIG.toml (or --resume to continue a run)")
        params = SimParams.from_toml(args.config)
        if args.steps is not None:
            params = params.replace(steps=args.steps)
        sim = Simulation(params, out, progress=not args.no_progress)
    state = sim.run()
    if args.parquet:
        _write_parquet(sim)
    log = sim.log()
    last = log.iloc[-1].to_dict() if len(log) else {}
    print(json.dumps({"run": str(out), "step": state.step, "last_log_row": last}, indent=2, default=float))
    return 0


def _write_parquet(sim) -> None:
    from .._atomic import atomic_path

    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise ValueError("--parquet needs pyarrow: pip install pyarrow") from None
    with atomic_path(sim.outdir / "log.parquet") as tmp:
        sim.log().to_parquet(tmp)
