"""``hitgeom minimize CONFIG.toml -o OUT/``: relax a configuration to a force tolerance."""

from __future__ import annotations

import json
from pathlib import Path

from ._console import kernels_ready, progress, step
from ._outputs import prepare_output

NAME = "minimize"
HELP = ("Minimise the Voronoi energy (FIRE, CG, L-BFGS, steepest descent or at fixed topology) of a config's initial "
        "state or a run's last checkpoint.")


#: what ``minimize`` writes
OUTPUTS = ("minimized.npz", "minimized.gsd", "result.json")


def add_arguments(parser) -> None:
    parser.add_argument("config", help="TOML config ([simulation] table), or a run directory to take its checkpoint")
    parser.add_argument("-o", "--output", required=True, help="output directory (created)")
    parser.add_argument("--method", choices=["fire", "cg", "lbfgs", "steepest", "fixed-topology"], default="fire",
                        help="minimiser: FIRE (default), conjugate gradients, L-BFGS, steepest descent (the paper's; "
                             "step --dt) or fixed-topology (the smooth energy of one triangulation after another: tells "
                             "a minimum of E from one on a kink)")
    parser.add_argument("--dt", type=float, default=0.001, help="steepest: the step, l0 per unit force (default 0.001)")
    parser.add_argument("--ftol", type=float, default=1e-9, help="stop at max |force component| <= FTOL (default 1e-9)")
    parser.add_argument("--max-iter", type=int, default=100_000, help="iterations at most (default 100000)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results of an earlier run in OUTPUT (only hitgeom's own files)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from .._atomic import atomic_set
    from ..sim import SimParams, State, initial_state, load_state, minimize, save_state
    from ..sim.trajectory import append_frames, frame_of

    if not args.dt > 0:
        raise ValueError(f"--dt must be positive; got {args.dt}")
    out = prepare_output(args.output, OUTPUTS, overwrite=args.overwrite)
    src = Path(args.config)
    if src.is_dir():
        params = SimParams.from_toml(src / "params.toml")
        start = load_state(src / "checkpoint.npz")
    else:
        params = SimParams.from_toml(src)
        start = initial_state(params)
    points, types, box = start.positions, start.types, start.box
    kernels_ready(args)
    with step(args, f"{args.method} minimisation"):
        res = minimize(points, types, box, s0=params.s0, sigma=params.sigma, kv=params.kv,
                       method=args.method, ftol=args.ftol, max_iter=args.max_iter, dt=args.dt, progress=progress(args))
    state = State.from_configuration(res.points, types, box)
    report = {"converged": res.converged, "message": res.message, "method": res.method,
              "energy": res.energy, "energy_per_cell": res.energy_per_cell, "max_force": res.max_force,
              "n_evaluations": res.n_evaluations, "rounds": list(res.rounds), "params": params.to_dict()}
    with atomic_set(out, OUTPUTS) as files:  # all three or none
        save_state(files.path("minimized.npz"), state, configuration_only=True)
        append_frames(files.path("minimized.gsd"), [frame_of(state)])
        files.path("result.json").write_text(json.dumps(report, indent=2))
    print(json.dumps({k: report[k] for k in ("converged", "message", "energy_per_cell", "max_force")}, indent=2))
    return 0 if res.converged else 1
