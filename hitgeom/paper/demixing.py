"""Sorting (paper figure 1 and SM "Maximum demixing value with respect to system size").

- :func:`dp_max` — the demixing parameter of maximally segregated bilayers (two flat
  interfaces in a periodic box) versus N: the largest DP a tissue of N cells can show.
- :func:`dp_scaling` — which way DP_max is linear: in N^(1/3) (the paper's SM says
  "DP_final proportional to N^(1/3)") or in N^(-1/3) (interface cells are a fraction ~ N^(-1/3)
  of a cube's cells, so 1 - DP_max ~ N^(-1/3)).
- :func:`sorting_run` — DP(t) from a random mixed start, time in units of the measured
  self-diffusion time; :func:`sorting_campaign` — the paper's four tensions at N = 512,
  advanced in turns under a wall-clock budget and resumable (``sim/sorting.toml``,
  ``hitgeom paper sorting``); :func:`sorting_table` — their logs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: the paper's system sizes span 64 ... 4096 cells
SIZES = (64, 125, 216, 512, 1000, 1728, 4096)


def flat_bilayer(n: int, seed: int = 0):
    """A maximally segregated bilayer: ``n`` Poisson points in a cube of unit mean cell volume,
    types split by z (two flat interfaces). Returns ``(points, types, box)``."""
    from ..sim.initial import assign_types, random_points

    rng = np.random.default_rng([int(n), int(seed)])
    p, box = random_points(int(n), rng)
    return p, assign_types(p, box, "slab", rng), box


def dp_max(sizes=SIZES, seeds=(0, 1, 2)) -> pd.DataFrame:
    """DP of maximally segregated bilayers (Poisson points, types split by z).

    Parameters
    ----------
    sizes : sequence of int
        Numbers of cells N (cubic boxes, unit mean cell volume).
    seeds : sequence of int

    Returns
    -------
    pandas.DataFrame
        One row per (n, seed): ``n, seed, n_cbrt`` (N^(1/3)), ``dp`` (mean DP_i),
        ``interface_fraction`` (cells with a heterotypic neighbour) and ``dp_interface``
        (mean DP_i of those).
    """
    from ..geometry import tessellate
    from ..sim.observables import demixing

    rows = []
    for n in sizes:
        for seed in seeds:
            p, t, box = flat_bilayer(n, seed)
            dp = demixing(tessellate(p, box), t)
            interface = dp < 1.0
            rows.append({"n": int(n), "seed": int(seed), "n_cbrt": float(n) ** (1 / 3), "dp": float(dp.mean()),
                         "interface_fraction": float(interface.mean()),
                         "dp_interface": float(dp[interface].mean())})
    return pd.DataFrame(rows)


def domain_structure(points, types, box) -> dict:
    """How a tissue is sorted: its same-type domains and how much interface they have.

    DP falls short of DP_max (one flat slab of each type) either because the types are not
    fully segregated (several domains of a type, each with its own interface) or because one
    domain per type has a larger, curved interface. This tells the two apart.

    Parameters
    ----------
    points : (N, 3) array
        Cell centres (any periodic images; wrapped here).
    types : (N,) array
        Cell types (two values).
    box : (3,) array
        Periodic box lengths (l0).

    Returns
    -------
    dict
        ``dp`` (mean DP_i); for each type t: ``domains_t`` (connected components of same-type
        contacts, a periodic slab counting once) and ``largest_t`` (fraction of that type's
        cells in its largest domain); ``interface_fraction`` (cells with a heterotypic
        neighbour); ``interface_area`` (total heterotypic facet area, l0^2) and
        ``interface_area_over_flat`` (that over 2 Lx Ly, the area of the two flat interfaces
        of a z-split slab; other orientations of a flat slab give Ly Lz or Lx Lz instead, equal
        in a cubic box).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from ..geometry import tessellate
    from ..geometry import wrap
    from ..sim.observables import demixing

    box = np.asarray(box, float).reshape(3)
    types = np.asarray(types)
    tess = tessellate(wrap(np.asarray(points, float), box), box)
    n = tess.n_cells
    pairs = tess.facet_pairs
    area = tess.facet_areas
    live = ~tess.facet_zero_area
    i, j = pairs[live, 0], pairs[live, 1]
    same = types[i] == types[j]
    graph = coo_matrix((np.ones(int(same.sum())), (i[same], j[same])), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    dp = demixing(tess, types)
    out = {"n": int(n), "dp": float(dp.mean())}
    for t in np.unique(types):
        mine = comp[types == t]
        sizes = np.bincount(np.unique(mine, return_inverse=True)[1])
        out[f"domains_{t}"] = int(len(sizes))
        out[f"largest_{t}"] = float(sizes.max() / len(mine))
    het = np.zeros(n, dtype=bool)
    het[i[~same]] = True
    het[j[~same]] = True
    out["interface_fraction"] = float(het.mean())
    out["interface_area"] = float(area[live][~same].sum())
    out["interface_area_over_flat"] = out["interface_area"] / (2.0 * box[0] * box[1])
    return out


def dp_scaling(table: pd.DataFrame) -> pd.DataFrame:
    """Straight-line fits of DP_max against N^(1/3) and against N^(-1/3).

    Returns one row per form: ``x`` ("N^(1/3)" or "N^(-1/3)"), ``slope, intercept``, ``r2`` and
    ``rms`` (residual, in DP) of a least-squares line through the per-N means.
    """
    m = table.groupby("n")["dp"].mean()
    n = m.index.to_numpy(float)
    y = m.to_numpy(float)
    rows = []
    for name, x in (("N^(1/3)", n ** (1 / 3)), ("N^(-1/3)", n ** (-1 / 3))):
        slope, icpt = np.polyfit(x, y, 1)
        res = y - (slope * x + icpt)
        rows.append({"x": name, "slope": float(slope), "intercept": float(icpt),
                     "r2": float(1 - res.var() / y.var()), "rms": float(np.sqrt(np.mean(res**2)))})
    return pd.DataFrame(rows)


def self_diffusion_time(log: pd.DataFrame, l0: float = 1.0) -> float:
    """tau_s = l0^2 / (6 D), D from a straight-line fit of the MSD over the second half of a run
    (time units of the model). NaN when the MSD does not grow."""
    late = log[log["time"] >= log["time"].max() / 2]
    if len(late) < 2:
        return float("nan")
    slope = np.polyfit(late["time"], late["msd"], 1)[0]
    return float(l0**2 / slope) if slope > 0 else float("nan")


def _checkpoint_every(steps: int, log_every: int) -> int:
    every = max(1, min(steps // 10, 10_000))
    return max(log_every, every - every % log_every if log_every else every)


def sorting_run(sigma: float, *, n: int = 512, s0: float = 5.5, steps: int = 100_000, seed: int = 0,
                run_dir=None, log_every: int = 100, until: int | None = None,
                progress: bool = False) -> pd.DataFrame:
    """DP(t) of a random mixed start (paper figure 1c).

    Parameters
    ----------
    sigma, s0 : float
        Heterotypic tension (energy per l0^2) and preferred shape index.
    n, steps, seed : int
        Cells, total length of the run (steps of dt = 0.01) and seed (initial state and noise).
    run_dir : path, optional
        Run directory (checkpoints, log; resumable with ``hitgeom simulate -o RUN --resume``); a
        temporary one by default. A directory that already holds a run with these parameters
        is resumed from its checkpoint, so calling again with a larger ``until`` continues it.
    log_every : int
        Log interval (steps); checkpoints every ``min(steps // 10, 10000)`` steps, rounded down
        to a multiple of it.
    until : int, optional
        Stop at this step (a partial run; default: run to ``steps``).
    progress : bool

    Returns
    -------
    pandas.DataFrame
        The run's log so far with ``sigma``, ``tau_s`` (its own self-diffusion time,
        :func:`self_diffusion_time`, model time units) and ``t_over_tau`` (NaN if tau_s cannot
        be measured).
    """
    import tempfile
    from pathlib import Path

    from ..sim import SimParams, Simulation

    params = SimParams(n=n, s0=s0, sigma=sigma, steps=steps, initial="random", seed=seed, kinetic=True,
                       log_every=log_every, checkpoint_every=_checkpoint_every(steps, log_every),
                       trajectory_every=0)
    run_dir = Path(run_dir or tempfile.mkdtemp(prefix="hitgeom-sorting-"))
    resume = (run_dir / "checkpoint.npz").exists()
    sim = Simulation(params, run_dir, resume=resume, progress=progress)
    sim.run(until=until)
    log = sim.log()
    tau = self_diffusion_time(log)
    return log.assign(sigma=sigma, tau_s=tau, t_over_tau=log["time"] / tau)


#: the tensions of the paper's sorting figure (s0 = 5.5, N = 512)
SORTING_SIGMAS = (0.001, 0.003, 0.010, 0.032)
#: defaults of :func:`sorting_campaign` (the keys a ``[sorting]`` table may set)
SORTING_DEFAULTS = {"sigma": SORTING_SIGMAS, "n": 512, "s0": 5.5, "steps": 2_000_000, "seed": 0,
                    "log_every": 500, "chunk": 10_000}


def read_sorting_config(path) -> dict:
    """The ``[sorting]`` table of a campaign file (``sim/sorting.toml``) merged over
    :data:`SORTING_DEFAULTS`; an unknown key is a ValueError that lists the known ones."""
    from .._toml import read_toml

    d = read_toml(path, "sorting campaign").get("sorting", {})
    unknown = sorted(set(d) - set(SORTING_DEFAULTS))
    if unknown:
        raise ValueError(f"{path}: unknown [sorting] keys {', '.join(unknown)}; known: {', '.join(SORTING_DEFAULTS)}")
    return {**SORTING_DEFAULTS, **d}


def _run_name(sigma: float) -> str:
    return f"sigma-{sigma:.4f}"


def _reached(run_dir) -> int:
    """The step of a run directory's checkpoint (0 without one)."""
    ckpt = run_dir / "checkpoint.npz"
    if not ckpt.exists():
        return 0
    with np.load(ckpt) as d:
        return int(d["step"])


def _advance_sorting(sigma: float, *, outdir: str, steps: int, chunk: int, deadline: float | None, kw: dict) -> int:
    """One task of :func:`sorting_campaign`: advance the run of ``sigma`` by chunks until it
    reaches ``steps`` or the wall clock passes ``deadline`` (seconds since the epoch); returns
    the step reached."""
    import time
    from pathlib import Path

    run_dir = Path(outdir) / _run_name(sigma)
    at = _reached(run_dir)
    while at < steps and (deadline is None or time.time() < deadline):
        sorting_run(sigma, run_dir=run_dir, until=min(steps, (at // chunk + 1) * chunk), **kw)
        at = _reached(run_dir)
    return at


def sorting_campaign(outdir, *, sigma=SORTING_SIGMAS, n: int = 512, s0: float = 5.5, steps: int = 2_000_000,
                     seed: int = 0, log_every: int = 500, chunk: int = 10_000, max_wall_s: float | None = None,
                     scheduler=None, n_workers: int | None = None, progress: bool = False) -> pd.DataFrame:
    """Sorting runs at several tensions, resumable across sessions, on Dask.

    Each tension gets a run directory ``OUTDIR/sigma-X.XXXX/`` (a :func:`sorting_run`, all from
    the same mixed start and noise seed) and one task of
    :func:`hitgeom.calibrate.tasks.run_tasks`, which advances it ``chunk`` steps at a time until
    it reaches ``steps`` or ``max_wall_s`` has passed. The runs furthest behind are submitted
    first, so over several budgeted calls they advance together; calling again continues where
    the runs stopped (a killed call loses at most the chunk in progress).

    Parameters
    ----------
    outdir : path
    sigma : sequence of float
        Tensions (default the paper's 0.001, 0.003, 0.010, 0.032).
    n, s0, steps, seed, log_every
        As :func:`sorting_run` (the paper: N = 512, s0 = 5.5; ``steps`` the target length).
    chunk : int
        Steps between budget checks (a multiple of the checkpoint interval keeps resumed runs
        bit for bit).
    max_wall_s : float, optional
        Wall-clock budget of this call (seconds); a chunk is begun only while it lasts.
    scheduler : str or distributed.Client, optional
        A Dask scheduler; default a local cluster of ``n_workers`` processes (one per core;
        ``n_workers=1`` runs in this process).
    n_workers : int, optional
    progress : bool
        A bar of runs finished (with ETA).

    Returns
    -------
    pandas.DataFrame
        :func:`sorting_table` of ``outdir``.
    """
    import time
    from pathlib import Path

    from ..calibrate.tasks import run_tasks

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    deadline = None if max_wall_s is None else time.time() + max_wall_s
    kw = {"n": n, "s0": s0, "steps": steps, "seed": seed, "log_every": log_every, "progress": False}
    behind = sorted((s for s in sigma if _reached(outdir / _run_name(s)) < steps),
                    key=lambda s: _reached(outdir / _run_name(s)))
    failed = run_tasks(_advance_sorting, behind, keys=[f"hitgeom-sorting-{_run_name(s)}" for s in behind],
                       kwargs={"outdir": str(outdir), "steps": steps, "chunk": chunk, "deadline": deadline, "kw": kw},
                       scheduler=scheduler, n_workers=n_workers, progress=progress, desc="sorting", unit="run",
                       total=len(sigma))
    if failed:
        key, why = next(iter(failed.items()))
        raise ValueError(f"{len(failed)} sorting run(s) failed (rerun to continue them), e.g. {key}: {why}")
    return sorting_table(outdir)


def sorting_domains(outdir, *, n: int | None = None) -> pd.DataFrame:
    """:func:`domain_structure` of the last checkpoint of every run of a
    :func:`sorting_campaign` directory, one row per run (``sigma``, ``step``, ``time``), and,
    with ``n``, a last row for the flat bilayer of that size that DP_max is made of
    (:func:`flat_bilayer`, seed 0; ``sigma`` NaN)."""
    from pathlib import Path

    from ..sim import SimParams

    rows = []
    for d in sorted(Path(outdir).glob("sigma-*")):
        if not (d / "checkpoint.npz").exists():
            continue
        c = np.load(d / "checkpoint.npz")
        sigma = SimParams.from_toml(d / "params.toml").sigma
        rows.append({"sigma": sigma, "step": int(c["step"]), "time": float(c["time"]),
                     **domain_structure(c["positions"], c["types"], c["box"])})
    if n is not None:
        rows.append({"sigma": np.nan, "step": 0, "time": 0.0, **domain_structure(*flat_bilayer(n))})
    return pd.DataFrame(rows)


def sorting_table(outdir) -> pd.DataFrame:
    """The logs of a :func:`sorting_campaign` directory, one row per run and logged step.

    Columns: the run log's, plus ``sigma``, ``tau_s`` (each run's own self-diffusion time),
    ``tau_pooled`` (l0^2 / (6 D) with D the mean over the runs: the tensions are small enough
    to share one time scale, as the paper's tau_s^0) and ``t_over_tau`` (time / tau_pooled).
    """
    from pathlib import Path

    from ..sim import SimParams

    logs = []
    for d in sorted(Path(outdir).glob("sigma-*")):
        if not (d / "log.csv").exists():
            continue
        log = pd.read_csv(d / "log.csv")
        logs.append(log.assign(sigma=SimParams.from_toml(d / "params.toml").sigma, tau_s=self_diffusion_time(log)))
    if not logs:
        raise FileNotFoundError(f"no sorting runs under {outdir}")
    t = pd.concat(logs, ignore_index=True)
    rates = 1.0 / t.groupby("sigma")["tau_s"].first()
    pooled = float(1.0 / rates.mean()) if np.isfinite(rates).all() else float("nan")
    return t.assign(tau_pooled=pooled, t_over_tau=t["time"] / pooled)
