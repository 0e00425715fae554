"""``hitgeom simulate CONFIG.toml -o RUN/``: a run of the Voronoi model with checkpoints."""

from __future__ import annotations

import json

from ._console import detail, kernels_ready, progress, step
from ._outputs import check_writable, earlier_results

NAME = "simulate"
HELP = "Run the 3D Voronoi model (self-propelled dynamics) from a TOML config into a run directory."

#: what a run writes (its directory is resumable: --resume continues it, --overwrite starts it anew)
OUTPUTS = ("params.toml", "checkpoint.npz", "log.csv", "trajectory.gsd", "summary.json", "log.parquet",
           "trajectory.corrupt.gsd")


def add_arguments(parser) -> None:
    parser.add_argument("config", nargs="?", help="TOML file with a [simulation] table (not needed with --resume)")
    parser.add_argument("-o", "--output", required=True, help="run directory (created)")
    parser.add_argument("--resume", action="store_true", help="continue the run in OUTPUT from its checkpoint")
    parser.add_argument("--steps", type=int, help="override the number of steps of a new run")
    parser.add_argument("--overwrite", action="store_true",
                        help="start a new run in an OUTPUT that holds one (its files are removed first)")
    parser.add_argument("--parquet", action="store_true", help="also write the log as log.parquet (needs pyarrow)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from ..sim import SimParams, Simulation

    out = check_writable(args.output)
    if args.parquet:
        _need_pyarrow()  # before the run, not after it
    if args.resume:
        if args.overwrite:
            raise ValueError("--resume continues the run in OUTPUT, --overwrite replaces it: give one of them")
        params = SimParams.from_toml(args.config) if args.config else None
        sim = Simulation(params, out, resume=True, progress=progress(args))
    else:
        if not args.config:
            raise ValueError("give a CONFIG.toml (or --resume to continue a run)")
        params = SimParams.from_toml(args.config)
        if args.steps is not None:
            params = params.replace(steps=args.steps)
        found = earlier_results(out, OUTPUTS)
        if "checkpoint.npz" in found and not args.overwrite:
            raise ValueError(f"{out} already holds a run: continue it with --resume, replace it with --overwrite, "
                             "or choose another -o")
        if found and args.overwrite:
            from ..sim import initial_state

            initial_state(params)  # a config it refuses keeps the earlier run
            for name in found:
                (out / name).unlink()
        sim = Simulation(params, out, progress=progress(args))
    detail(args, f"run: {sim.params.n} cells, s0 {sim.params.s0}, sigma {sim.params.sigma}, {sim.params.steps} steps")
    kernels_ready(args)
    with step(args, "dynamics"):
        state = sim.run()
    if args.parquet:
        _write_parquet(sim)
    log = sim.log()
    last = log.iloc[-1].to_dict() if len(log) else {}
    print(json.dumps({"run": str(out), "step": state.step, "last_log_row": last}, indent=2, default=float))
    return 0


def _write_parquet(sim) -> None:
    from .._atomic import atomic_path

    _need_pyarrow()
    with atomic_path(sim.outdir / "log.parquet") as tmp:
        sim.log().to_parquet(tmp)


def _need_pyarrow() -> None:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise ValueError("--parquet needs pyarrow: pip install pyarrow") from None
