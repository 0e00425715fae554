"""Sorting (paper figure 1 and SM "Maximum demixing value with respect to system size").

- :func:`dp_max` — the demixing parameter of maximally segregated bilayers (two flat
  interfaces in a periodic box) versus N: the largest DP a tissue of N cells can show.
- :func:`dp_scaling` — which way DP_max is linear: in N^(1/3) (the paper's SM says
  "DP_final proportional to N^(1/3)") or in N^(-1/3) (interface cells are a fraction ~ N^(-1/3)
  of a cube's cells, so 1 - DP_max ~ N^(-1/3)).
- :func:`sorting_run` — DP(t) from a random mixed start, time in units of the measured
  self-diffusion time.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: the paper's system sizes span 64 ... 4096 cells
SIZES = (64, 125, 216, 512, 1000, 1728, 4096)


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
    from ..sim.initial import assign_types, random_points
    from ..sim.observables import demixing

    rows = []
    for n in sizes:
        for seed in seeds:
            rng = np.random.default_rng([int(n), int(seed)])
            p, box = random_points(int(n), rng)
            t = assign_types(p, box, "slab", rng)
            dp = demixing(tessellate(p, box), t)
            interface = dp < 1.0
            rows.append({"n": int(n), "seed": int(seed), "n_cbrt": float(n) ** (1 / 3), "dp": float(dp.mean()),
                         "interface_fraction": float(interface.mean()),
                         "dp_interface": float(dp[interface].mean())})
    return pd.DataFrame(rows)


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


def sorting_run(sigma: float, *, n: int = 512, s0: float = 5.5, steps: int = 100_000, seed: int = 0,
                run_dir=None, log_every: int = 100, progress: bool = False) -> pd.DataFrame:
    """DP(t) of a random mixed start (paper figure 1c).

    Parameters
    ----------
    sigma, s0 : float
    n, steps, seed : int
    run_dir : path, optional
        Run directory (checkpoints, log, trajectory; resumable with
        ``hitgeom simulate -o RUN --resume``); a temporary one by default.
    log_every : int
    progress : bool

    Returns
    -------
    pandas.DataFrame
        The run's log with ``t_over_tau`` (time over the run's own self-diffusion time
        :func:`self_diffusion_time`; NaN if it cannot be measured) and ``sigma``.
    """
    import tempfile

    from ..sim import SimParams, Simulation

    params = SimParams(n=n, s0=s0, sigma=sigma, steps=steps, initial="random", seed=seed, kinetic=True,
                       log_every=log_every, checkpoint_every=max(log_every, steps // 10), trajectory_every=0)
    run_dir = run_dir or tempfile.mkdtemp(prefix="hitgeom-sorting-")
    sim = Simulation(params, run_dir, progress=progress)
    sim.run()
    log = sim.log()
    tau = self_diffusion_time(log)
    return log.assign(sigma=sigma, tau_s=tau, t_over_tau=log["time"] / tau)
