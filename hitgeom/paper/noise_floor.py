"""The paper's minimisation protocol on grown states, and whether their minima can reach its noise
floor (SM, restoring forces: "steepest descent ... dt = 0.001 ... up to 1e6 steps", forces at a
"noise floor" ~1e-4).

Each state grown at a target sigma (:func:`hitgeom.paper.restoring.grown_states`, N = 216 by
default) is minimised by steepest descent, x <- x + dt F (:func:`hitgeom.sim.steepest_descent`,
the kinetic triangulation), until its largest force component is at most the noise floor or
``max_steps`` steps have been taken; the descent is checkpointed every ``chunk`` steps and
resumes. Its end state is then minimised at fixed topology
(``hitgeom.sim.minimize(method="fixed-topology")``: FIRE on E, then the smooth energy of the
Delaunay triangulation it ended in, triangulation after triangulation), which reaches a minimum of E where there is a
smooth one nearby and otherwise shows the minimum to sit on a kink of E (a triangulation comes
back, or the next one cannot be entered without turning a tetrahedron inside out).

``hitgeom paper noise-floor -o OUT/`` runs it (:mod:`hitgeom.paper.reproduce`).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .._atomic import atomic_path, write_text_atomic
from .restoring import NOISE_FLOOR, PAPER_SIGMAS, grown_states

#: the paper's steepest-descent step (l0 per unit force) and its largest number of steps
PAPER_DT = 0.001
PAPER_MAX_STEPS = 1_000_000
#: steps between two records of the descent's trace
TRACE_EVERY = 1000
#: facets smaller than this (l0^2) count as vanishing: a state whose minimum sits where they
#: reach zero area is on a kink of E (the gradient of an area jumps as its facet disappears)
SMALL_FACET = 1e-6
#: force tolerance of the fixed-topology minimisation (energy per l0): far below the noise
#: floor, so that a state it reaches is a minimum of E beyond doubt
FIXED_FTOL = 1e-8


def _paths(outdir: Path, state: str) -> dict:
    d = outdir / "descent"
    return {"checkpoint": d / f"{state}.npz", "trace": d / f"{state}_trace.csv", "fixed": d / f"{state}_fixed.json"}


def _forces_record(step, energy, f, n_cells, floor):
    fn = np.linalg.norm(f.reshape(n_cells, 3), axis=1)
    return {"step": int(step), "energy_per_cell": float(energy) / n_cells, "max_force": float(np.abs(f).max()),
            "rms_force": float(np.sqrt(np.mean(fn**2))),
            "n_above_floor": int((np.abs(f.reshape(n_cells, 3)).max(axis=1) > floor).sum())}


def small_facets(points, types, box, *, below: float = SMALL_FACET) -> tuple[int, int]:
    """How many facets of the tessellation of ``points`` have an area below ``below`` (l0^2, l0
    the box's mean cell volume^(1/3)), and how many of those are heterotypic."""
    from ..geometry import tessellate

    t = tessellate(np.asarray(points, float), box)
    l0 = float(np.prod(box) / len(types)) ** (1.0 / 3.0)
    small = t.facet_areas < below * l0**2
    het = types[t.facet_pairs[:, 0]] != types[t.facet_pairs[:, 1]]
    return int(small.sum()), int((small & het).sum())


def descent_end(points, types, box, *, s0: float, sigma: float, dt: float = PAPER_DT) -> dict:
    """Where a steepest descent rests: whether it oscillates, and on which cells its force sits.

    Returns
    -------
    dict
        ``step_cosine``: the cosine between the forces at ``points`` and one step dt F further
        (-1: a period-2 oscillation across a kink, +1: a smooth creep); ``rms_interface`` and
        ``rms_bulk``: rms |F_i| over interface and bulk cells (energy per l0).
    """
    from ..geometry import tessellate
    from ..measure import Tissue, interface_cells
    from ..sim import energy_and_forces

    x = np.asarray(points, float)
    _, f = energy_and_forces(x, types, box, s0=s0, sigma=sigma)
    _, g = energy_and_forces(x + dt * f, types, box, s0=s0, sigma=sigma)
    iface = interface_cells(Tissue.from_tessellation(tessellate(x, box), types))["interface"].to_numpy(bool)
    f2 = np.sum(f**2, axis=1)
    return {"step_cosine": float(np.sum(f * g) / np.sqrt(np.sum(f**2) * np.sum(g**2))),
            "rms_interface": float(np.sqrt(f2[iface].mean())) if iface.any() else float("nan"),
            "rms_bulk": float(np.sqrt(f2[~iface].mean())) if (~iface).any() else float("nan")}


def descend_state(row: dict, *, outdir, s0: float = 5.5, dt: float = PAPER_DT, max_steps: int = PAPER_MAX_STEPS,
                  chunk: int = 50_000, floor: float = NOISE_FLOOR, fixed_ftol: float = FIXED_FTOL,
                  fixed_iter: int = 5000, deadline: float | None = None) -> bool:
    """One task: the steepest descent of one grown state, then its fixed-topology minimisation.

    Parameters
    ----------
    row : dict
        A row of :func:`~hitgeom.paper.restoring.grown_states` (``state``, ``path``, ``sigma``).
    outdir : path
        The study's folder; the descent writes ``descent/STATE.npz`` (positions, step,
        converged: the checkpoint), ``descent/STATE_trace.csv`` (every :data:`TRACE_EVERY`
        steps and at each checkpoint: energy per cell, largest force component, rms |F_i|, cells above the floor) and,
        when it has ended, ``descent/STATE_fixed.json``; each atomically.
    s0 : float
    dt, max_steps : float, int
        Steepest-descent step (l0 per unit force) and the most steps.
    chunk : int
        Steps between checkpoints.
    floor : float
        The noise floor: the descent stops when the largest force component is at most this.
    fixed_ftol, fixed_iter : float, int
        Force tolerance and iterations per round of the fixed-topology minimisation.
    deadline : float, optional
        Seconds since the epoch after which no new chunk is begun.

    Returns
    -------
    bool
        True when the state is done (descent ended and fixed-topology result written).
    """
    from ..geometry import wrap
    from ..sim import VoronoiObjective, minimize, steepest_descent

    outdir = Path(outdir)
    paths = _paths(outdir, row["state"])
    paths["checkpoint"].parent.mkdir(parents=True, exist_ok=True)
    with np.load(row["path"]) as d:
        x0, types, box = d["positions"].astype(float), d["types"].astype(int), d["box"].astype(float)
    n_cells, sigma = len(x0), float(row["sigma"])
    if paths["checkpoint"].exists():
        with np.load(paths["checkpoint"]) as d:
            x, step, done = d["positions"].astype(float), int(d["step"]), bool(d["converged"])
        trace = pd.read_csv(paths["trace"]).to_dict("records")
    else:
        x, step, done, trace = x0, 0, False, []
    while not done and step < max_steps:
        if deadline is not None and time.time() >= deadline:
            return False
        obj = VoronoiObjective(types, box, s0=s0, sigma=sigma)
        at = step

        def record(k, e, f):
            s = at + k
            if s % TRACE_EVERY == 0 and (k > 0 or s == 0):
                trace.append(_forces_record(s, e, f, n_cells, floor))

        res = steepest_descent(obj, x, dt=dt, ftol=floor, max_iter=min(chunk, max_steps - step), callback=record)
        step, x, done = step + res.n_iterations, wrap(res.x, box), bool(res.converged)
        if trace[-1]["step"] != step:
            trace.append(_forces_record(step, res.energy, res.forces, n_cells, floor))
        with atomic_path(paths["trace"]) as tmp:
            pd.DataFrame(trace).to_csv(tmp, index=False)
        with atomic_path(paths["checkpoint"]) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, positions=x, step=step, converged=done)
    if paths["fixed"].exists():
        return True
    if deadline is not None and time.time() >= deadline:
        return False
    t0 = time.perf_counter()
    res = minimize(x, types, box, s0=s0, sigma=sigma, method="fixed-topology", ftol=fixed_ftol, max_iter=fixed_iter)
    move = res.points - x
    move -= box * np.round(move / box)
    e0 = trace[-1]["energy_per_cell"]
    n_small, n_small_het = small_facets(x, types, box)
    m_small, m_small_het = small_facets(res.points, types, box)
    out = {"state": row["state"], "sigma": sigma, **descent_end(x, types, box, s0=s0, sigma=sigma, dt=dt),
           "message": res.message, "converged": bool(res.converged),
           "small_facets_descent": n_small, "small_heterotypic_descent": n_small_het,
           "small_facets_fixed": m_small, "small_heterotypic_fixed": m_small_het,
           "max_force": res.max_force, "energy_per_cell": res.energy_per_cell,
           "energy_change_per_cell": res.energy_per_cell - e0, "max_displacement": float(np.abs(move).max()),
           "n_evaluations": res.n_evaluations, "wall_s": time.perf_counter() - t0, "rounds": list(res.rounds)}
    out = {k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in out.items()}  # strict JSON
    write_text_atomic(paths["fixed"], json.dumps(out, indent=1, allow_nan=False))
    return True


def noise_floor_study(outdir, sigma=PAPER_SIGMAS, *, s0: float = 5.5, n: int = 216, n_states: int = 3,
                      steps: int = 40_000, dt: float = PAPER_DT, max_steps: int = PAPER_MAX_STEPS,
                      chunk: int = 50_000, floor: float = NOISE_FLOOR, fixed_iter: int = 5000,
                      max_wall_s: float | None = None,
                      scheduler=None, n_workers: int | None = None, progress: bool = False) -> dict:
    """The paper's steepest descent on grown states, then minimisation at fixed topology; resumable.

    Parameters
    ----------
    outdir : path
        Grown states in ``OUTDIR/grow/``, ``OUTDIR/grown/`` (:func:`~.restoring.grown_states`),
        the descents in ``OUTDIR/descent/`` (:func:`descend_state`).
    sigma : sequence of float
        Target tensions (default the paper's 0.16 ... 0.32).
    s0, n, n_states, steps
        Growth: preferred shape index, cells, independent states (runs) per sigma, dynamics
        steps per run (dt = 0.01).
    dt, max_steps, chunk, floor, fixed_iter
        As :func:`descend_state`.
    max_wall_s : float, optional
        Wall-clock budget (seconds) of this call; rerun with the same OUTDIR to continue.
    scheduler, n_workers
        Dask scheduler or local workers (:func:`hitgeom.calibrate.tasks.run_tasks`).
    progress : bool

    Returns
    -------
    dict of pandas.DataFrame
        ``summary`` (:func:`noise_floor_summary`), ``traces`` (every trace, with ``state`` and
        ``sigma``), ``rounds`` (the fixed-topology rounds) and ``grown`` (the states).
    """
    from ..calibrate.tasks import run_tasks

    outdir = Path(outdir)
    deadline = None if max_wall_s is None else time.time() + max_wall_s
    grown = grown_states(outdir, sigma, s0=s0, n=n, n_states=n_states, steps=steps, max_wall_s=max_wall_s,
                         scheduler=scheduler, n_workers=n_workers, progress=progress)
    rows = grown.to_dict("records")
    todo = [r for r in rows if not _paths(outdir, r["state"])["fixed"].exists()]
    failed = run_tasks(descend_state, todo, keys=[f"hitgeom-descend-{r['state']}" for r in todo],
                       kwargs={"outdir": str(outdir), "s0": s0, "dt": dt, "max_steps": max_steps, "chunk": chunk,
                               "floor": floor, "fixed_iter": fixed_iter, "deadline": deadline},
                       scheduler=scheduler, n_workers=n_workers, progress=progress, desc="descend", unit="state",
                       total=len(rows))
    if failed:
        key, why = next(iter(failed.items()))
        raise ValueError(f"{len(failed)} descent(s) failed (rerun to continue them), e.g. {key}: {why}")
    return {**noise_floor_tables(outdir, grown, floor=floor), "grown": grown}


def noise_floor_tables(outdir, grown: pd.DataFrame, *, floor: float = NOISE_FLOOR) -> dict:
    """The tables of the states whose descent has begun.

    Returns
    -------
    dict of pandas.DataFrame
        ``summary``: one row per state: ``sigma, seed, state``; the descent's ``steps``,
        ``reached_floor`` (max |F| <= ``floor``), its final ``max_force``, ``rms_force``,
        ``n_above_floor`` (cells with a component above the floor) and ``energy_per_cell``,
        ``min_max_force`` (the least max |F| of the trace) and ``step_below_1e-3`` (first
        recorded step with max |F| <= 1e-3; NaN if none); the fixed topology's ``fixed_rounds``,
        ``fixed_verdict`` ("minimum of E"; "kink: cycle", a triangulation came back; "kink:
        blocked", no step possible into the next one; "undecided" after the most rounds; "open"
        before it ran), ``fixed_flattest`` (the flattest tetrahedron where the first round began,
        :meth:`hitgeom.geometry.fixed_topology.FixedTopology.flattest`: ~1e-7 and below, a
        sliver, the state on a degenerate vertex), ``small_facets_descent`` /
        ``small_heterotypic_descent`` and ``small_facets_fixed`` / ``small_heterotypic_fixed``
        (facets below :data:`SMALL_FACET` l0^2, and the heterotypic ones among them, at the
        descent's end and at the fixed-topology result; :func:`small_facets`), ``step_cosine``,
        ``rms_interface`` and ``rms_bulk`` at the descent's end (:func:`descent_end`),
        ``fixed_max_force`` (E's largest force component at its result), ``fixed_energy_change``
        (per cell, from the descent's end) and ``fixed_max_displacement`` (l0); ``done``.
        ``traces`` and ``rounds``: the records behind it.
    """
    outdir = Path(outdir)
    summary, traces, rounds = [], [], []
    for r in grown.to_dict("records"):
        paths = _paths(outdir, r["state"])
        if not paths["trace"].exists():
            continue
        tr = pd.read_csv(paths["trace"])
        traces.append(tr.assign(state=r["state"], sigma=r["sigma"], seed=r["seed"]))
        last = tr.iloc[-1]
        below = tr.loc[tr["max_force"] <= 1e-3, "step"]
        row = {"sigma": r["sigma"], "seed": r["seed"], "state": r["state"], "steps": int(last["step"]),
               "reached_floor": bool(last["max_force"] <= floor), "max_force": last["max_force"],
               "rms_force": last["rms_force"], "n_above_floor": int(last["n_above_floor"]),
               "energy_per_cell": last["energy_per_cell"], "min_max_force": float(tr["max_force"].min()),
               "step_below_1e-3": float(below.iloc[0]) if len(below) else float("nan"),
               "fixed_rounds": 0, "fixed_verdict": "open", "fixed_flattest": float("nan"),
               "fixed_max_force": float("nan"),
               "fixed_energy_change": float("nan"), "fixed_max_displacement": float("nan"), "done": False}
        if paths["fixed"].exists():
            fx = json.loads(paths["fixed"].read_text())
            msg, last = fx["message"], fx["rounds"][-1]
            verdict = ("minimum of E" if last["converged"] and last["violations"] == 0 else
                       "kink: cycle" if "cycle" in msg else "undecided" if "within" in msg else "kink: blocked")
            row.update(fixed_rounds=len(fx["rounds"]), fixed_verdict=verdict,
                       fixed_flattest=fx["rounds"][0].get("flattest", float("nan")), fixed_max_force=fx["max_force"],
                       **{k: fx.get(k, -1) for k in ("small_facets_descent", "small_heterotypic_descent",
                                                     "small_facets_fixed", "small_heterotypic_fixed")},
                       **{k: float("nan") if fx.get(k) is None else fx[k]
                          for k in ("step_cosine", "rms_interface", "rms_bulk")},
                       fixed_energy_change=fx["energy_change_per_cell"],
                       fixed_max_displacement=fx["max_displacement"], done=True)
            rounds += [{"state": r["state"], "sigma": r["sigma"], **k} for k in fx["rounds"]]
        summary.append(row)
    return {"summary": pd.DataFrame(summary), "traces": pd.concat(traces, ignore_index=True) if traces else
            pd.DataFrame(), "rounds": pd.DataFrame(rounds)}


def noise_floor_figure(traces: pd.DataFrame, path=None, *, floor: float = NOISE_FLOOR):
    """Largest force component and rms |F_i| along each descent (log-log), coloured by sigma,
    the noise floor dotted. Returns the figure."""
    from .figures import _finish, _plt

    plt = _plt(path)
    fig, axes = plt.subplots(1, 2, figsize=(8.6, 3.3), sharey=True)
    sigmas = sorted(traces["sigma"].unique())
    cmap = plt.get_cmap("viridis")
    for k, s in enumerate(sigmas):
        colour = cmap(k / max(1, len(sigmas) - 1))
        for j, (_, g) in enumerate(traces[traces["sigma"] == s].groupby("state")):
            g = g[g["step"] > 0]
            for ax, col in zip(axes, ("max_force", "rms_force")):
                ax.loglog(g["step"], g[col], color=colour, lw=1, label=f"sigma = {s:g}" if j == 0 else None)
    for ax, what in zip(axes, ("largest force component", "rms |F_i|")):
        ax.axhline(floor, color="k", ls=":", lw=1)
        ax.set_xlabel("steepest-descent steps (dt = 0.001)")
        ax.set_title(what, fontsize=9)
    axes[0].set_ylabel("force (energy per l0)")
    axes[0].legend(fontsize=7)
    return _finish(fig, path)
