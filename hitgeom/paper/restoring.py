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

    Cells whose restoring force is not positive at every epsilon (an unstable or not quite
    minimised direction) are ``kind = "unstable"``."""
    rows = []
    for key, g in forces.groupby(list(by)):
        g = g.sort_values("epsilon")
        e, f = g["epsilon"].to_numpy(float), g["force"].to_numpy(float)
        row = dict(zip(by, key if isinstance(key, tuple) else (key,)))
        if (f <= 0).any():
            row.update({"slope": np.nan, "kind": "unstable", "stiffness": np.nan, "force_small": f[0]})
        else:
            slope = float(np.polyfit(np.log(e), np.log(f), 1)[0])
            row.update({"slope": slope, "kind": "cusp" if slope < CUSP_SLOPE else "hookean",
                        "stiffness": f[0] / e[0], "force_small": f[0]})
        rows.append(row)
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
        Grid tensions to use (the paper: 0.16 ... 0.32).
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
        ``minimisations`` (one row per state: energies, max force, converged, evaluations),
        ``forces`` (:func:`restoring_forces` rows with run_id, snapshot, sigma) and ``scaling``
        (:func:`epsilon_scaling` per state and cell).
    """
    from ..sim.minimize import minimize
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
        res = minimize(d["positions"], d["types"], d["box"], s0=f.s0, sigma=f.sigma, method="fire",
                       ftol=ftol, max_iter=max_iter)
        key = {"run_id": f.run_id, "snapshot": f.snapshot, "s0": f.s0, "sigma": f.sigma}
        mins.append({**key, "energy_per_cell": res.energy_per_cell, "max_force": res.max_force,
                     "converged": res.converged, "n_evaluations": res.n_evaluations, "message": res.message})
        fr = restoring_forces(res.points, d["types"], d["box"], s0=f.s0, sigma=f.sigma, epsilons=epsilons,
                              n_cells=n_cells, seed=int(f.snapshot))
        forces.append(fr.assign(**key))
    forces = pd.concat(forces, ignore_index=True)
    scaling = epsilon_scaling(forces, by=("run_id", "snapshot", "s0", "sigma", "cell"))
    return {"minimisations": pd.DataFrame(mins), "forces": forces, "scaling": scaling}
