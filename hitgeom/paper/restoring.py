"""Restoring forces on interfacial cells of minimised bilayers (paper SM, "cusp-like restoring
forces in bulk"): Hookean (proportional to the displacement) or cusp-like (independent of it).

A steady state is minimised at its own (s0, sigma); then one interface cell at a time is
displaced by +-epsilon along a direction in the local interface plane and the force on it is
read along that direction. The restoring force is the antisymmetric part

    f(epsilon) = [F(-epsilon) - F(+epsilon)] . d / 2,

which cancels whatever force the minimisation left (and, at a cusp, the arbitrary one-sided
gradient the tessellation reports exactly at the kink). A Hookean minimum gives f = k epsilon,
a cusp f = c, constant: the slope of log f against log epsilon is 1 or 0.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: displacements of the paper's study (l0)
EPSILONS = tuple(np.geomspace(1e-6, 1e-2, 9))
#: log-log slope below which a minimum counts as cusp-like
CUSP_SLOPE = 0.5
#: the paper's tensions of the bulk study (SM figure SI_bulk), s0 = 5.5
PAPER_SIGMAS = (0.16, 0.20, 0.24, 0.28, 0.32)
#: the paper's noise floor of the minimised forces (SM: "approximately 1e-4")
NOISE_FLOOR = 1e-4


def _in_plane_directions(tissue, cells, rng):
    from ..measure import interface_normals

    nrm = interface_normals(tissue).set_index("label")[["nx", "ny", "nz"]].to_numpy(float)[cells]
    v = rng.standard_normal((len(cells), 3))
    v -= np.einsum("ij,ij->i", v, nrm)[:, None] * nrm
    return v / np.linalg.norm(v, axis=1)[:, None]


def restoring_forces(points, types, box, *, s0: float, sigma: float, epsilons=EPSILONS,
                     cells=None, directions=None, n_cells: int = 20, seed: int = 0) -> pd.DataFrame:
    """Restoring force on interface cells displaced along the interface.

    Parameters
    ----------
    points : (N, 3) array_like
        A minimised state (l0).
    types : (N,) array_like of int
    box : (3,) array_like
    s0, sigma : float
        The model parameters it was minimised with.
    epsilons : sequence of float
        Displacements (l0).
    cells : sequence of int, optional
        Cells to displace (default: ``n_cells`` interface cells drawn at random).
    directions : (len(cells), 3) array_like, optional
        Unit displacement directions (default: random, in the local interface plane).
    n_cells : int
    seed : int
        Seed of the cell choice and of the in-plane directions.

    Returns
    -------
    pandas.DataFrame
        One row per cell and epsilon: ``cell, epsilon, force`` (the restoring force f, energy
        per l0; positive when it pushes the cell back), ``force_plus, force_minus`` (F . d at
        +epsilon and -epsilon).
    """
    from ..geometry import tessellate
    from ..measure import Tissue, interface_cells
    from ..sim.energy import energy_and_forces

    p = np.asarray(points, float)
    t = np.asarray(types)
    rng = np.random.default_rng(seed)
    tissue = Tissue.from_tessellation(tessellate(p, box), t)
    interface = np.flatnonzero(interface_cells(tissue)["interface"].to_numpy())
    if cells is None:
        cells = rng.choice(interface, size=min(n_cells, len(interface)), replace=False)
    cells = np.asarray(cells, int)
    if directions is None:
        dirs = _in_plane_directions(tissue, cells, rng)
    else:
        dirs = np.asarray(directions, float).reshape(len(cells), 3)
        dirs = dirs / np.linalg.norm(dirs, axis=1)[:, None]
    rows = []
    for c, d in zip(cells, dirs):
        for eps in epsilons:
            f = []
            for sgn in (1.0, -1.0):
                q = p.copy()
                q[c] += sgn * eps * d
                _, forces = energy_and_forces(q, t, box, s0=s0, sigma=sigma)
                f.append(float(forces[c] @ d))
            rows.append({"cell": int(c), "epsilon": float(eps), "force": 0.5 * (f[1] - f[0]),
                         "force_plus": f[0], "force_minus": f[1]})
    return pd.DataFrame(rows)


def epsilon_scaling(forces: pd.DataFrame, by=("cell",)) -> pd.DataFrame:
    """Per cell: the slope of log f against log epsilon (1 Hookean, 0 cusp-like), the kind,
    the stiffness f / epsilon at the smallest epsilon and the force at the smallest epsilon.

    ``slope`` is the least-squares slope over all epsilons and decides ``kind`` (below
    :data:`CUSP_SLOPE`: "cusp", else "hookean"); ``slope_small`` and ``slope_large`` are the
    local slopes between the two smallest and the two largest epsilons: a kink a distance
    delta from the minimised position shows as Hookean below delta and constant above it.
    Cells whose restoring force is not positive at every epsilon (an unstable or not quite
    minimised direction) are ``kind = "unstable"``."""
    rows = []
    for key, g in forces.groupby(list(by)):
        g = g.sort_values("epsilon")
        e, f = g["epsilon"].to_numpy(float), g["force"].to_numpy(float)
        row = dict(zip(by, key if isinstance(key, tuple) else (key,)))
        if (f <= 0).any():
            row.update({"slope": np.nan, "kind": "unstable", "stiffness": np.nan, "force_small": f[0],
                        "slope_small": np.nan, "slope_large": np.nan})
        else:
            le, lf = np.log(e), np.log(f)
            slope = float(np.polyfit(le, lf, 1)[0])
            row.update({"slope": slope, "kind": "cusp" if slope < CUSP_SLOPE else "hookean",
                        "stiffness": f[0] / e[0], "force_small": f[0],
                        "slope_small": float((lf[1] - lf[0]) / (le[1] - le[0])) if len(e) > 1 else np.nan,
                        "slope_large": float((lf[-1] - lf[-2]) / (le[-1] - le[-2])) if len(e) > 1 else np.nan})
        rows.append(row)
    return pd.DataFrame(rows)


def _minimise_and_probe(points, types, box, *, s0, sigma, ftol, max_iter, epsilons, n_cells, seed):
    """Minimise one state at (s0, sigma) with FIRE and read restoring forces on it: the
    minimisation row (energies, force statistics, converged), the forces table and the points."""
    from ..sim.energy import energy_and_forces
    from ..sim.minimize import minimize

    res = minimize(points, types, box, s0=s0, sigma=sigma, method="fire", ftol=ftol, max_iter=max_iter)
    _, f = energy_and_forces(res.points, types, box, s0=s0, sigma=sigma)
    fn = np.linalg.norm(f, axis=1)
    row = {"energy_per_cell": float(res.energy_per_cell), "max_force": float(res.max_force),
           "converged": bool(res.converged),
           "rms_force": float(np.sqrt(np.mean(fn**2))), "force_p99": float(np.quantile(fn, 0.99)),
           "n_evaluations": int(res.n_evaluations), "message": str(res.message)}
    fr = restoring_forces(res.points, types, box, s0=s0, sigma=sigma, epsilons=epsilons, n_cells=n_cells, seed=seed)
    return row, fr, res.points


def residual_forces(points, types, box, *, s0: float, sigma: float, floor: float = NOISE_FLOOR,
                    top: int = 10) -> dict:
    """Where the force a minimisation left sits: on a few cells or spread, at the interface or not.

    Parameters
    ----------
    points, types, box, s0, sigma
        A minimised state and its model parameters, as for :func:`restoring_forces`.
    floor : float
        Noise floor (energy per l0): a cell counts as unbalanced when a component of its
        force exceeds it.
    top : int
        How many of the largest-force cells to look at.

    Returns
    -------
    dict
        ``max_force`` (largest component), ``max_cell_force`` (largest |F_i|),
        ``n_above_floor`` (cells with a component above ``floor``), ``n_interface`` (interface
        cells), ``top_interface`` (how many of the ``top`` largest-|F_i| cells are interface
        cells), ``share_top5``, ``share_top`` (fraction of sum |F_i|^2 on the 5 / ``top``
        largest), ``share_interface`` (on interface cells; compare with ``n_interface / N``),
        ``max_cell`` (the label of the largest) and ``max_cell_interface``.
    """
    from ..geometry import tessellate
    from ..measure import Tissue, interface_cells
    from ..sim.energy import energy_and_forces

    p, t = np.asarray(points, float), np.asarray(types)
    _, f = energy_and_forces(p, t, box, s0=s0, sigma=sigma)
    iface = interface_cells(Tissue.from_tessellation(tessellate(p, box), t))["interface"].to_numpy(bool)
    fn = np.linalg.norm(f, axis=1)
    order = np.argsort(fn)[::-1]
    f2 = float((fn**2).sum())
    return {"max_force": float(np.abs(f).max()), "max_cell_force": float(fn[order[0]]),
            "n_above_floor": int((np.abs(f).max(axis=1) > floor).sum()), "n_interface": int(iface.sum()),
            "top_interface": int(iface[order[:top]].sum()),
            "share_top5": float((fn[order[:5]] ** 2).sum() / f2), "share_top": float((fn[order[:top]] ** 2).sum() / f2),
            "share_interface": float((fn[iface] ** 2).sum() / f2), "max_cell": int(order[0]),
            "max_cell_interface": bool(iface[order[0]])}


def fire_trace(points, types, box, *, s0: float, sigma: float, max_iter: int = 10_000, every: int = 250,
               ftol: float = NOISE_FLOOR, kinetic: bool = True) -> pd.DataFrame:
    """How energy and forces evolve along one FIRE minimisation (the one :func:`restoring_sweep`
    runs), to choose its ``max_iter``.

    Parameters
    ----------
    points, types, box, s0, sigma
        The starting state and its model parameters, as for :func:`restoring_forces`.
    max_iter : int
        FIRE iterations.
    every : int
        Record every this many evaluations.
    ftol : float
        Force tolerance (energy per l0) at which FIRE stops.
    kinetic : bool
        Keep and repair the triangulation between evaluations, as :func:`hitgeom.sim.minimize`
        does by default; False builds it afresh at every evaluation.

    Returns
    -------
    pandas.DataFrame
        One row per record: ``iteration``, ``energy_per_cell`` (energy per cell),
        ``max_force`` (largest force component, energy per l0), ``rms_force`` (rms of |F_i|),
        ``seconds`` (wall clock since the start) and ``eval_ms_max`` (the slowest evaluation
        since the previous record, ms: near-degenerate vertices send the tessellation to its
        slower exact fallback).
    """
    import time

    from ..geometry import as_box, wrap
    from ..sim import VoronoiObjective, fire
    from ..sim.energy import as_types

    b = as_box(box)
    p0 = wrap(np.asarray(points, float).reshape(-1, 3), b)
    energy = VoronoiObjective(as_types(types, len(p0)), b, s0=s0, sigma=sigma, kinetic=kinetic)
    rows, t0 = [], time.perf_counter()
    slowest = 0.0

    def recorded(x):
        nonlocal slowest
        t1 = time.perf_counter()
        e, f = energy(x)
        slowest = max(slowest, time.perf_counter() - t1)
        if (energy.n_evaluations - 1) % every == 0:
            fn = np.linalg.norm(f.reshape(-1, 3), axis=1)
            rows.append({"iteration": energy.n_evaluations - 1, "energy_per_cell": e / len(fn),
                         "max_force": float(np.abs(f).max()), "rms_force": float(np.sqrt(np.mean(fn**2))),
                         "seconds": time.perf_counter() - t0, "eval_ms_max": 1e3 * slowest})
            slowest = 0.0
        return e, f

    fire(recorded, p0.ravel(), ftol=ftol, max_iter=max_iter)
    return pd.DataFrame(rows)


def bulk_restoring_study(table_dir=None, *, s0: float = 5.5, sigma=(0.2, 0.3), max_snapshots: int = 1,
                         ftol: float = 1e-8, max_iter: int = 20_000, epsilons=EPSILONS, n_cells: int = 20,
                         progress: bool = False) -> dict:
    """Minimise stored calibration steady states and measure restoring forces on them.

    Parameters
    ----------
    table_dir : path, optional
        Calibration table with stored snapshots (default: the shipped one).
    s0 : float
    sigma : sequence of float
        Grid tensions to use (the paper: 0.16 ... 0.32; see :func:`restoring_sweep` for
        tensions off the grid).
    max_snapshots : int
        Snapshots per run to minimise.
    ftol : float
        Force tolerance of the minimisation; one that ends above it counts as not converged
        (its forces are still measured: the antisymmetric reading cancels the residual).
    max_iter, epsilons, n_cells, progress
        See :func:`hitgeom.sim.minimize` and :func:`restoring_forces`.

    Returns
    -------
    dict of pandas.DataFrame
        ``minimisations`` (one row per state: energies, max / rms / 99th-percentile force,
        converged, evaluations), ``forces`` (:func:`restoring_forces` rows with run_id,
        snapshot, sigma) and ``scaling`` (:func:`epsilon_scaling` per state and cell).
    """
    from .bilayer import snapshot_files

    files = snapshot_files(table_dir, s0=s0, sigma=sigma)
    files = files[files["snapshot"] < max_snapshots]
    mins, forces = [], []
    it = files.itertuples()
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, total=len(files), desc="minimise + displace", unit="state")
    for f in it:
        d = np.load(f.path)
        row, fr, _ = _minimise_and_probe(d["positions"], d["types"], d["box"], s0=f.s0, sigma=f.sigma, ftol=ftol,
                                         max_iter=max_iter, epsilons=epsilons, n_cells=n_cells, seed=int(f.snapshot))
        key = {"run_id": f.run_id, "snapshot": f.snapshot, "s0": f.s0, "sigma": f.sigma}
        mins.append({**key, **row})
        forces.append(fr.assign(**key))
    forces = pd.concat(forces, ignore_index=True)
    scaling = epsilon_scaling(forces, by=("run_id", "snapshot", "s0", "sigma", "cell"))
    return {"minimisations": pd.DataFrame(mins), "forces": forces, "scaling": scaling}



def sweep_states(sigma=PAPER_SIGMAS, *, s0: float = 5.5, n_states: int = 3, table_dir=None,
                 start_sigma: float | None = None) -> pd.DataFrame:
    """The starting states of :func:`restoring_sweep`: for each target sigma, ``n_states``
    stored calibration snapshots of the grid sigma nearest to it (s0 fixed; the tension is
    then changed to the target before minimising); with ``start_sigma``, the snapshots of
    that grid sigma for every target instead (a control: the same starting states at every
    tension).

    The snapshots of a grid point are ordered snapshot-major across replicates (snapshot 0 of
    every replicate, then snapshot 1, ...; a run's snapshots are 2500 steps = 25 time units
    apart) and dealt out in turn to the targets that share the grid point, so that they start
    from different snapshots as far as there are enough (cyclically after that).

    Returns one row per state: ``sigma`` (target), ``grid_sigma``, ``run_id, replicate,
    snapshot, path`` and ``state`` (a file-name key). Fewer than ``n_states`` rows for a sigma
    when the grid point holds fewer snapshots.
    """
    from .bilayer import nearest, snapshot_files

    files = snapshot_files(table_dir, s0=s0)
    targets = [float(t) for t in np.atleast_1d(np.asarray(sigma, float))]
    grids = nearest(files["sigma"], targets if start_sigma is None else [start_sigma] * len(targets))
    rows = []
    for target, grid in zip(targets, grids):
        f = files[np.isclose(files["sigma"], grid)].sort_values(["snapshot", "replicate"]).reset_index(drop=True)
        turn = sum(1 for t, g in zip(targets, grids) if g == grid and t < target)
        take = [(turn * n_states + i) % len(f) for i in range(min(n_states, len(f)))]
        for r in f.iloc[take].itertuples():
            rows.append({"sigma": target, "grid_sigma": grid, "run_id": r.run_id, "replicate": r.replicate,
                         "snapshot": r.snapshot, "path": r.path,
                         "state": f"sigma-{target:.4f}_{r.run_id}_snap{r.snapshot}"})
    return pd.DataFrame(rows)


def _grow_plan(targets, *, s0, n, n_states, steps, seed, spacing):
    """The runs of :func:`grown_states`: (SimParams, run key, [(k, snapshot step), ...]) per run,
    checkpointed every gcd(2000, steps, spacing) steps (so at every snapshot)."""
    import math

    from ..sim import SimParams

    for name, v, low in (("steps", steps, 1), ("n_states", n_states, 1), ("spacing", spacing, 1)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low):
            raise ValueError(f"{name} must be a positive integer; got {v!r}")
    if spacing is not None and (n_states - 1) * spacing >= steps:
        raise ValueError(f"{n_states} snapshots {spacing} steps apart do not fit in {steps} steps")
    per_run = [(0, steps)] if spacing is None else [(k, steps - (n_states - 1 - k) * spacing)
                                                    for k in range(n_states)]
    plan = []
    for target in targets:
        for r in range(n_states if spacing is None else 1):
            prm = SimParams(n=int(n), s0=float(s0), sigma=target, seed=int(seed) + r, steps=int(steps),
                            initial="bilayer", log_every=max(1, min(100, int(steps) // 20)), trajectory_every=0,
                            checkpoint_every=math.gcd(2000, int(steps), int(spacing or steps)))
            plan.append((prm, f"sigma-{target:.4f}_seed{prm.seed}", [(r + k, s) for k, s in per_run]))
    return plan


def grown_states(outdir, sigma=PAPER_SIGMAS, *, s0: float = 5.5, n: int = 216, n_states: int = 3,
                 steps: int = 20_000, seed: int = 0, spacing: int | None = None, max_wall_s: float | None = None,
                 scheduler=None, n_workers: int | None = None, progress: bool = False) -> pd.DataFrame:
    """Steady states grown at each target sigma, the starting states of :func:`restoring_sweep`
    (``states=``), resumable.

    Bilayer simulations with the paper's dynamics (v0 = 0.1, Dr = 1, dt = 0.01; the kinetic
    tessellation) at (s0, sigma), in ``OUTDIR/grow/RUN/`` (a :class:`hitgeom.sim.Simulation`
    directory, logged every 100 steps (steps / 20 for short runs): it resumes from its
    checkpoint when stopped). By default the ``n_states`` states of a sigma are the final
    states of independent runs of ``steps`` steps (seeds ``seed ... seed + n_states - 1``);
    with ``spacing``, they are snapshots of one run (seed ``seed``) taken ``spacing`` steps
    apart, the last at ``steps``. Every state is written atomically to
    ``OUTDIR/grown/STATE.npz`` (``positions, types, box``, the format of the calibration
    snapshots, plus ``step, s0, sigma, n, seed``); one whose NPZ exists is not grown again.

    Parameters
    ----------
    outdir : path
    sigma : sequence of float
        Target tensions (energy per l0^2).
    s0 : float
        Preferred shape index.
    n : int
        Cells per state (the paper's study: 216).
    n_states : int
        States per sigma.
    steps : int
        Dynamics steps per run (time ``0.01 * steps`` in units of 1 / mu; a step costs about
        1.5 ms at N = 216 on one core).
    seed : int
        Seed of the first run of each sigma.
    spacing : int, optional
        Steps between the snapshots of one run (see above).
    max_wall_s : float, optional
        Wall-clock budget (seconds); a run is begun or continued only while it lasts, and is
        stopped at its next checkpoint (every 2000 steps, or gcd(2000, steps, spacing)) once it
        is spent.
    scheduler : str or distributed.Client, optional
        A Dask scheduler for the runs (one task each, :func:`hitgeom.calibrate.tasks.run_tasks`);
        default a local cluster of ``n_workers`` processes (one per core; ``n_workers=1`` runs in
        this process).
    n_workers : int, optional
    progress : bool

    Returns
    -------
    pandas.DataFrame
        One row per finished state, in the columns of :func:`sweep_states` (``sigma``,
        ``grid_sigma`` = sigma, ``run_id``, ``replicate`` and ``snapshot`` = the state's index
        k within its sigma, ``path``, ``state``) plus ``seed, n, step`` and the steadiness
        check ``energy_prev, energy_last, dp_prev, dp_last``: the mean energy per cell and
        demixing over the two windows of ``steps / 4`` steps before the state, and ``msd``
        (l0^2, since the start of its run).

    Raises
    ------
    ValueError
        If ``outdir`` holds a state of the same name grown with another n or s0 (use a new
        OUTDIR), for snapshots that do not fit in ``steps``, or for parameters
        :class:`hitgeom.sim.SimParams` refuses.
    """
    import time
    from pathlib import Path

    from ..calibrate.tasks import run_tasks

    outdir = Path(outdir)
    gdir = outdir / "grown"
    gdir.mkdir(parents=True, exist_ok=True)
    targets = [float(t) for t in np.atleast_1d(np.asarray(sigma, float))]
    plan = _grow_plan(targets, s0=s0, n=n, n_states=n_states, steps=steps, seed=seed, spacing=spacing)
    deadline = None if max_wall_s is None else time.time() + max_wall_s
    todo = [p for p in plan if not all((gdir / f"{p[1]}_step{at}.npz").exists() for _, at in p[2])]
    failed = run_tasks(_grow_run, todo, keys=[f"hitgeom-grow-{p[1]}" for p in todo],
                       kwargs={"outdir": str(outdir), "deadline": deadline}, scheduler=scheduler,
                       n_workers=n_workers, progress=progress, desc="grow states", unit="run", total=len(plan))
    if failed:
        key, why = next(iter(failed.items()))
        raise ValueError(f"{len(failed)} growth run(s) failed (rerun to continue them), e.g. {key}: {why}")
    rows = []
    for prm, run_key, snaps in plan:
        run_dir = outdir / "grow" / run_key
        for k, at in snaps:
            key = f"{run_key}_step{at}"
            path = gdir / f"{key}.npz"
            if not path.exists():
                break
            with np.load(path) as d:
                stored = {"n": int(d["n"]), "s0": float(d["s0"])}
            if stored != {"n": prm.n, "s0": prm.s0}:
                raise ValueError(f"{path} was grown with {stored}, not n = {prm.n}, s0 = {prm.s0}: "
                                 "use a new OUT for other growth settings")
            log = pd.read_csv(run_dir / "log.csv")
            w = steps / 4
            prev = log[(log["step"] >= at - 2 * w) & (log["step"] < at - w)]
            last = log[(log["step"] >= at - w) & (log["step"] <= at)]
            rows.append({"sigma": prm.sigma, "grid_sigma": prm.sigma, "run_id": f"grow_{run_key}", "replicate": k,
                         "snapshot": k, "path": str(path), "state": key, "seed": prm.seed, "n": prm.n, "step": at,
                         "energy_prev": float(prev["energy_per_cell"].mean()),
                         "energy_last": float(last["energy_per_cell"].mean()),
                         "dp_prev": float(prev["demixing"].mean()), "dp_last": float(last["demixing"].mean()),
                         "msd": float(log.loc[log["step"] <= at, "msd"].iloc[-1])})
    return pd.DataFrame(rows)


def _grow_run(plan_item, *, outdir: str, deadline: float | None) -> None:
    """One task of :func:`grown_states`: run one growth simulation to each of its snapshot steps
    (stopping at a checkpoint once ``deadline``, seconds since the epoch, has passed) and store
    each state atomically."""
    import time
    from pathlib import Path

    from ..sim import Simulation, save_state

    prm, run_key, snaps = plan_item
    outdir = Path(outdir)
    run_dir = outdir / "grow" / run_key
    sim = None
    for _, at in snaps:
        path = outdir / "grown" / f"{run_key}_step{at}.npz"
        if path.exists():
            continue
        if deadline is not None and time.time() >= deadline:
            return
        if sim is None:
            sim = Simulation(prm, run_dir, resume=(run_dir / "checkpoint.npz").exists(), progress=False)
        while sim.state.step < at:
            sim.run(until=min(at, sim.state.step + prm.checkpoint_every))
            if deadline is not None and time.time() >= deadline:
                break
        if sim.state.step < at:
            return
        st = sim.state
        save_state(path, st, configuration_only=True, step=st.step, s0=prm.s0, sigma=prm.sigma, n=prm.n,
                   seed=prm.seed)


def restoring_sweep(outdir, *, sigma=PAPER_SIGMAS, s0: float = 5.5, n_states: int = 3, table_dir=None,
                    start_sigma: float | None = None, ftol: float = NOISE_FLOOR, max_iter: int = 3000,
                    epsilons=EPSILONS, n_cells: int = 20, max_wall_s: float | None = None,
                    states: pd.DataFrame | None = None, scheduler=None, n_workers: int | None = None,
                    progress: bool = False) -> dict:
    """Restoring forces versus sigma on several minimised states per sigma (paper SM figure
    SI_bulk), resumable.

    Each state of :func:`sweep_states` (a calibration snapshot of the nearest grid sigma, its
    tension set to the target sigma), or of ``states`` (e.g. :func:`grown_states`), is minimised with FIRE at (s0, sigma) to ``ftol`` or
    ``max_iter`` iterations; then ``n_cells`` interface cells are displaced by +-epsilon
    along the interface (:func:`restoring_forces`). Every state's results are written to
    ``OUTDIR/states/STATE.*`` atomically (forces CSV, minimised points NPZ, then the
    minimisation JSON that marks it done) and a state already done is skipped, so a call
    that was stopped, or ran out of ``max_wall_s``, continues where it left off. A state is
    keyed by its target sigma and snapshot only (each JSON records its ``ftol`` and
    ``max_iter``): use a new ``outdir`` for other minimisation or displacement settings.

    Parameters
    ----------
    outdir : path
    sigma : sequence of float
        Target tensions (energy per l0^2; the paper: 0.16 ... 0.32 in steps of 0.04).
    s0 : float
    n_states : int
        States per sigma.
    table_dir : path, optional
        Calibration table with snapshots (default: the shipped one).
    start_sigma : float, optional
        Start every target from the snapshots of this grid sigma (see :func:`sweep_states`).
    ftol : float
        Force tolerance (energy per l0) defining "converged" (the paper's noise floor 1e-4).
    max_iter : int
        FIRE iterations per state (each about 13 ms at N = 512 on one core).
    epsilons, n_cells
        See :func:`restoring_forces`.
    max_wall_s : float, optional
        Wall-clock budget (seconds); a state is begun only while it lasts.
    states : pandas.DataFrame, optional
        The starting states instead of :func:`sweep_states`' (then ``sigma``, ``n_states``,
        ``table_dir`` and ``start_sigma`` are not used): one row per state with the columns of
        :func:`sweep_states` (``sigma`` the tension it is minimised at, ``path`` an NPZ with
        positions, types and box), e.g. :func:`grown_states`.
    scheduler : str or distributed.Client, optional
        A Dask scheduler for the states (one task each, :func:`hitgeom.calibrate.tasks.run_tasks`);
        default a local cluster of ``n_workers`` processes (one per core; ``n_workers=1`` runs in
        this process).
    n_workers : int, optional
    progress : bool

    Returns
    -------
    dict of pandas.DataFrame
        :func:`sweep_tables` of what ``outdir`` holds (the states done so far).
    """
    import time
    from pathlib import Path

    from ..calibrate.tasks import run_tasks

    deadline = None if max_wall_s is None else time.time() + max_wall_s
    if states is None:
        states = sweep_states(sigma, s0=s0, n_states=n_states, table_dir=table_dir, start_sigma=start_sigma)
    sdir = Path(outdir) / "states"
    sdir.mkdir(parents=True, exist_ok=True)
    todo = [st._asdict() for st in states.itertuples(index=False) if not (sdir / f"{st.state}.json").exists()]
    failed = run_tasks(_sweep_state, todo, keys=[f"hitgeom-restoring-{st['state']}" for st in todo],
                       kwargs={"sdir": str(sdir), "s0": s0, "ftol": ftol, "max_iter": max_iter,
                               "epsilons": epsilons, "n_cells": n_cells, "deadline": deadline},
                       scheduler=scheduler, n_workers=n_workers, progress=progress, desc="minimise + displace",
                       unit="state", total=len(states))
    if failed:
        key, why = next(iter(failed.items()))
        raise ValueError(f"{len(failed)} state(s) failed (rerun to retry them), e.g. {key}: {why}")
    return sweep_tables(outdir)


def _sweep_state(st: dict, *, sdir: str, s0, ftol, max_iter, epsilons, n_cells, deadline) -> None:
    """One task of :func:`restoring_sweep`: minimise one state and probe it, unless ``deadline``
    (seconds since the epoch) has passed; writes the forces CSV, the minimised points and last
    the JSON that marks the state done (each atomically)."""
    import json
    import time
    from pathlib import Path

    from .._atomic import atomic_path, write_text_atomic
    from ..sim import State, load_state, save_state

    sdir = Path(sdir)
    if (sdir / f"{st['state']}.json").exists() or (deadline is not None and time.time() >= deadline):
        return
    d = load_state(st["path"])
    t1 = time.perf_counter()
    row, fr, pts = _minimise_and_probe(d.positions, d.types, d.box, s0=s0, sigma=st["sigma"], ftol=ftol,
                                       max_iter=max_iter, epsilons=epsilons, n_cells=n_cells,
                                       seed=int(st["snapshot"]))
    key = {"state": st["state"], "sigma": st["sigma"], "grid_sigma": st["grid_sigma"], "run_id": st["run_id"],
           "snapshot": int(st["snapshot"]), "s0": s0}
    with atomic_path(sdir / f"{st['state']}.forces.csv") as tmp:
        fr.assign(**key).to_csv(tmp, index=False)
    save_state(sdir / f"{st['state']}.npz", State.from_configuration(pts, d.types, d.box), configuration_only=True)
    write_text_atomic(sdir / f"{st['state']}.json",
                      json.dumps({**key, **row, "ftol": ftol, "max_iter": max_iter,
                                  "seconds": time.perf_counter() - t1}, indent=1))


def scaling_exponents(forces: pd.DataFrame, scaling: pd.DataFrame, by=("sigma",), floor: float = NOISE_FLOOR
                      ) -> pd.DataFrame:
    """The epsilon-scaling of the mean restoring force, per group and class of cells.

    For every group (default: per sigma) and class of cells -- "all" stable cells, "cusp" and
    "hookean" (:func:`epsilon_scaling`'s kind), "above_floor" and "below_floor" (force at the
    smallest epsilon above / at most ``floor``: the paper's two peaks of the force
    distribution) -- the slope of log <f> against log epsilon over the epsilons (0: constant
    force, cusp-like; 1: Hookean), with ``mean_force_small`` (<f> at the smallest epsilon,
    energy per l0) and ``n_cells``. Unstable cells (a non-positive f at some epsilon) are
    left out.
    """
    keys = list(by) + ["state", "cell"]
    cls = scaling.set_index(keys)[["kind", "force_small"]]
    f = forces.join(cls, on=keys)
    f = f[f["kind"] != "unstable"]
    rows = []
    for grp, g in f.groupby(list(by)):
        grp = grp if isinstance(grp, tuple) else (grp,)
        classes = [("all", g)] + [(k, g[g["kind"] == k]) for k in ("cusp", "hookean")]
        classes += [("above_floor", g[g["force_small"] > floor]), ("below_floor", g[g["force_small"] <= floor])]
        for kind, h in classes:
            m = h.groupby("epsilon")["force"].mean()
            row = dict(zip(by, grp), kind=kind, n_cells=int(h.groupby(["state", "cell"]).ngroups))
            if len(m) >= 2 and (m > 0).all():
                row.update(exponent=float(np.polyfit(np.log(m.index), np.log(m.to_numpy()), 1)[0]),
                           mean_force_small=float(m.iloc[0]))
            else:
                row.update(exponent=np.nan, mean_force_small=np.nan)
            rows.append(row)
    return pd.DataFrame(rows)


def sweep_tables(outdir, floor: float = NOISE_FLOOR) -> dict:
    """The tables of a :func:`restoring_sweep` directory.

    Returns
    -------
    dict of pandas.DataFrame
        ``minimisations`` (one row per state), ``forces`` (per state, cell and epsilon),
        ``scaling`` (:func:`epsilon_scaling` per state and cell, with ``above_floor``: the
        force at the smallest epsilon exceeds ``floor``, the paper's "higher peak"),
        ``summary`` (per sigma: states, fraction converged (max |F| <= the run's ftol), fraction
        whose rms |F| is at most ``floor``, cells, cusp / Hookean / unstable counts,
        ``n_cusp_small_eps`` (cells whose force is flat between the two smallest epsilons), fraction
        above the floor, median max |F| and rms |F| of the minimised states, median slope)
        ``exponents`` (:func:`scaling_exponents` per sigma and kind) and ``residuals``
        (:func:`residual_forces` of every minimised state: where the force it kept sits).
    """
    import json
    from pathlib import Path

    sdir = Path(outdir) / "states"
    done = sorted(sdir.glob("*.json"))
    if not done:
        raise FileNotFoundError(f"no finished states under {sdir}")
    mins = pd.DataFrame([json.loads(p.read_text()) for p in done])
    forces = pd.concat([pd.read_csv(sdir / f"{s}.forces.csv") for s in mins["state"]], ignore_index=True)
    scaling = epsilon_scaling(forces, by=("sigma", "state", "cell"))
    scaling["above_floor"] = scaling["force_small"] > floor
    rows = []
    for sigma, m in mins.groupby("sigma"):
        sc = scaling[scaling["sigma"] == sigma]
        counts = sc["kind"].value_counts()
        rows.append({"sigma": sigma, "grid_sigma": float(m["grid_sigma"].iloc[0]), "n_states": len(m),
                     "n_converged": int(m["converged"].sum()), "fraction_converged": float(m["converged"].mean()),
                     "fraction_rms_below_floor": float((m["rms_force"] <= floor).mean()),
                     "n_cells": len(sc), **{f"n_{k}": int(counts.get(k, 0)) for k in ("cusp", "hookean", "unstable")},
                     "fraction_cusp": float((sc["kind"] == "cusp").mean()),
                     "n_cusp_small_eps": int((sc["slope_small"] < CUSP_SLOPE).sum()),
                     "fraction_above_floor": float(sc["above_floor"].mean()),
                     "median_max_force": float(m["max_force"].median()),
                     "median_rms_force": float(m["rms_force"].median()),
                     "median_slope": float(sc["slope"].median())})
    residuals = []
    for m in mins.itertuples():
        with np.load(sdir / f"{m.state}.npz") as d:
            residuals.append({"state": m.state, "sigma": m.sigma, "n": len(d["positions"]),
                              **residual_forces(d["positions"], d["types"], d["box"], s0=m.s0, sigma=m.sigma,
                                                floor=floor)})
    return {"minimisations": mins, "forces": forces, "scaling": scaling, "summary": pd.DataFrame(rows),
            "exponents": scaling_exponents(forces, scaling, floor=floor), "residuals": pd.DataFrame(residuals)}
