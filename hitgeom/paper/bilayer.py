"""Bilayer steady states versus sigma (paper figures 2, 3 and 6, SM figure S2), from the
calibration sweep.

The calibration campaign (``sim/calibration.toml``) is the paper's bilayer protocol: segregated
start, fluctuations on, statistics after the steady state. Its grid-point means are the curves
(:func:`steady_state_curves`, :func:`registry_map`); its stored snapshots
(``TABLE/work/RUN_ID/snapshot_K.npz``, positions, types and box of every measured state) give the
distributions (:func:`bilayer_geometry`): long-axis angles for the rose plots, heterotypic facet
areas for P(a), heights, registry.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

#: the curve signatures of the paper's bilayer figures, as named in the calibration table
CURVES = ("s_boundary", "s_bulk", "nematic_order", "elongation", "registry", "delta_z",
          "facet_mean_observable_area_l0", "facet_fraction_below_min")


@dataclass(frozen=True)
class BilayerGeometry:
    """Per-cell and per-facet measurements of bilayer steady states.

    Attributes
    ----------
    cells : pandas.DataFrame
        One row per interface cell and snapshot: ``run_id, s0, sigma, snapshot, label, type,
        shape_index, theta_deg`` (long axis to the local normal, degrees), ``nematic,
        elongation, height`` (signed distance from the local interface plane, l0) and
        ``registry`` (R = 1 - d / l0 with the largest-facet partner).
    facets : pandas.DataFrame
        One row per heterotypic facet and snapshot: ``run_id, s0, sigma, snapshot, area_l0,
        observable``.
    """

    cells: pd.DataFrame
    facets: pd.DataFrame


def _table(table):
    from ..calibrate.table import CalibrationTable, default_table_path

    if table is None:
        table = default_table_path()
    if isinstance(table, CalibrationTable):
        raise TypeError("pass the table's directory (its snapshots are read from TABLE/work/)")
    return Path(table), CalibrationTable.load(table)


def nearest(values, targets) -> list[float]:
    """For each target, the closest of ``values`` (e.g. the grid's sigma nearest the paper's)."""
    values = np.unique(np.asarray(values, float))
    return [float(values[np.argmin(np.abs(values - t))]) for t in np.atleast_1d(targets)]


def snapshot_files(table_dir=None, *, s0=None, sigma=None) -> pd.DataFrame:
    """The stored snapshots of a calibration table: one row per file with ``run_id, s0, sigma,
    replicate, snapshot, path``, optionally restricted to the given s0 and sigma values.

    Raises
    ------
    FileNotFoundError
        If the table keeps no snapshots (the shipped table carries them, 17 kB per state;
        ``hitgeom calibrate ... -o DIR`` writes them for a table of one's own).
    """
    from ..calibrate.runner import stored_states

    path, table = _table(table_dir)
    runs = table.runs
    if s0 is not None:
        runs = runs[np.isin(runs["s0"].round(6), np.round(np.atleast_1d(s0), 6))]
    if sigma is not None:
        runs = runs[np.isin(runs["sigma"].round(6), np.round(np.atleast_1d(sigma), 6))]
    rows = []
    for r in runs.itertuples():
        for f in stored_states(path / "work" / r.run_id):
            rows.append({"run_id": r.run_id, "s0": float(r.s0), "sigma": float(r.sigma),
                         "replicate": int(r.replicate), "snapshot": int(f.stem.split("_")[1]), "path": str(f)})
    if not rows:
        raise FileNotFoundError(
            f"no stored snapshots under {path / 'work'} for the requested runs: use a table made by "
            "'hitgeom calibrate', which keeps them in TABLE/work/")
    return pd.DataFrame(rows)


def _measure_snapshot(path):
    from .. import measure
    from ..geometry import tessellate

    d = np.load(path)
    tess = tessellate(d["positions"], d["box"])
    tissue = measure.Tissue.from_tessellation(tess, d["types"])
    normals = measure.interface_normals(tissue)
    orient = measure.orientation(tissue, normals=normals)
    h = measure.heights(tissue, normals=normals)
    reg = measure.registry(tissue, normals=normals)
    s = measure.shape_index(tissue).set_index("label")["shape_index"]
    cells = orient[["label", "type", "theta_deg", "nematic", "elongation"]].copy()
    cells["shape_index"] = s.reindex(cells["label"]).to_numpy()
    cells["height"] = h.set_index("label")["height"].reindex(cells["label"]).to_numpy()
    cells["registry"] = reg.set_index("label")["registry"].reindex(cells["label"]).to_numpy()
    facets = measure.heterotypic_facets(tissue)[["area_l0", "observable"]]
    return cells, facets


def bilayer_geometry(table_dir=None, *, s0=None, sigma=None, max_snapshots: int | None = None,
                     progress: bool = False) -> BilayerGeometry:
    """Measure the stored steady-state snapshots of a calibration table cell by cell.

    Parameters
    ----------
    table_dir : path, optional
        A calibration table directory (default: the shipped table).
    s0, sigma : float or sequence, optional
        Grid values to include (default: all).
    max_snapshots : int, optional
        Use at most this many snapshots per run (the first ones).
    progress : bool
        Show a progress bar.

    Returns
    -------
    BilayerGeometry
    """
    files = snapshot_files(table_dir, s0=s0, sigma=sigma)
    if max_snapshots is not None:
        files = files[files["snapshot"] < max_snapshots]
    it = files.itertuples()
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, total=len(files), desc="snapshots", unit="state")
    cells, facets = [], []
    for f in it:
        c, fa = _measure_snapshot(f.path)
        key = {"run_id": f.run_id, "s0": f.s0, "sigma": f.sigma, "snapshot": f.snapshot}
        cells.append(c.assign(**key))
        facets.append(fa.assign(**key))
    order = ["run_id", "s0", "sigma", "snapshot"]
    cells = pd.concat(cells, ignore_index=True)
    facets = pd.concat(facets, ignore_index=True)
    return BilayerGeometry(cells[order + [k for k in cells.columns if k not in order]],
                           facets[order + [k for k in facets.columns if k not in order]])


def steady_state_curves(table=None, signatures=CURVES) -> pd.DataFrame:
    """The bilayer signatures against sigma, one row per (s0, sigma, signature): ``mean`` over
    snapshots and runs, ``std`` (single-snapshot spread) and ``sem``."""
    if not hasattr(table, "aggregate"):
        _, table = _table(table)
    agg = table.aggregate
    rows = []
    for k in signatures:
        if f"{k}_mean" not in agg.columns:
            raise KeyError(f"the calibration table has no signature {k!r}")
        part = agg[["s0", "sigma"]].copy()
        part["signature"] = k
        for stat in ("mean", "std", "sem"):
            part[stat] = agg[f"{k}_{stat}"].to_numpy()
        rows.append(part)
    return pd.concat(rows, ignore_index=True).sort_values(["signature", "s0", "sigma"], ignore_index=True)


def registry_map(table=None, signature: str = "registry") -> pd.DataFrame:
    """The mean registry over the (sigma, s0) grid (paper figure 6): rows s0, columns sigma."""
    curves = steady_state_curves(table, signatures=(signature,))
    return curves.pivot(index="s0", columns="sigma", values="mean")


def registry_onset(table=None, level: float = 0.9) -> pd.DataFrame:
    """Per s0, the smallest grid sigma whose mean registry reaches ``level`` (NaN if none does):
    the threshold tension of the paper's phase diagram."""
    m = registry_map(table)
    out = []
    for s0, row in m.iterrows():
        hit = row.index[row.to_numpy() >= level]
        out.append({"s0": float(s0), "level": level, "sigma_onset": float(hit.min()) if len(hit) else float("nan")})
    return pd.DataFrame(out)


def sin_theta_reference(bins) -> np.ndarray:
    """Probability per bin of the long-axis angle of isotropic cells, p(theta) ~ sin(theta):
    cos(lo) - cos(hi) for bin edges in degrees."""
    e = np.radians(np.asarray(bins, float))
    return np.cos(e[:-1]) - np.cos(e[1:])
