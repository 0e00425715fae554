"""The paper's definitions beside ours: heights and registry against the planes z = const, and the
long axis of a cell (docs/paper-comparison.md, "Heights and registry as the paper measured them"
and "Orientation of the interface cells").

- Heights and registry: the paper reads Delta z as the spread of the interface cells' z and the
  registry from the (x, y) distance of partners' centres (:mod:`hitgeom.measure.flat_bilayer`);
  ours measure both against local interface planes. :func:`heights_registry_table` sets them
  side by side on the calibration table's stored steady states.
- Orientation: the paper takes "the major axis of its moment of inertia tensor". Its group's
  public code (Manning-Research-Group/3DVertVor, ``Cell::fitEllipsoidByUnitPointMassPolyhedron``)
  builds the inertia tensor of unit point masses at the cell's vertices about the Voronoi centre
  and writes out the ellipsoid's a-axis, the eigenvector of the *smallest* moment (the longest
  axis). :func:`state_tables` reads three axes: ours ("long", the gyration tensor's largest
  eigenvector), the perpendicular reading ("short", the axis of the largest moment of inertia)
  and that code's (:func:`vertex_moments`); :func:`orientation_table` and
  :func:`orientation_figure` compare them over sigma and over interface-cell sets.

Both run as scripts::

    python -m hitgeom.paper.definitions heights [RUN_DIR ...] -o OUT [--s0 5.5]
    python -m hitgeom.paper.definitions orientation RUN_DIR ... -o OUT [--sigma 0.1 0.9]

where each RUN_DIR is a ``hitgeom simulate`` run of the bilayer (its trajectory frames are the
states) and the calibration sigmas given with ``--sigma`` come from the shipped table.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from .bilayer import nearest, sin_theta_reference, snapshot_files

#: heterotypic facet area (l0^2) above which the group's code counts a pair in its registry
#: (exampleHeterogeneousCellTypes.cpp, ``interfacialArea > 0.5``)
PAIR_AREA_MIN = 0.5
#: the axis definitions compared: column of :func:`state_tables` -> what it is
AXES = {
    "theta_long": "long axis (ours): largest eigenvector of the gyration tensor = smallest moment of inertia",
    "theta_short": "short axis: smallest eigenvector of the gyration tensor = largest moment of inertia",
    "theta_vertex": "the paper's code: smallest moment of inertia of unit masses at the vertices, about the "
                    "Voronoi centre",
}
#: interface-cell sets compared: name -> the least area (l0^2) of a cell's largest heterotypic
#: facet (None: the detection threshold a_min)
CELL_SETS = {"any heterotypic facet": 0.0, "a facet >= a_min": None, "a facet >= 0.5 l0^2": PAIR_AREA_MIN}
#: the columns that name a state in the tables of :func:`calibration_states` and :func:`run_states`
STATE_KEYS = ["source", "run_id", "s0", "sigma", "dt", "snapshot", "time"]


def vertex_moments(tess, *, about: str = "centre") -> np.ndarray:
    """Second moments of unit point masses at each cell's vertices about its Voronoi centre.

    This is the tensor J of 3DVertVor's ``Cell::fitEllipsoidByUnitPointMassPolyhedron``: every
    vertex of every face of the cell counts once per face (so a vertex where three of the cell's
    faces meet counts three times), positions relative to the cell's centre (the Voronoi
    generator, not the centroid). Its inertia tensor tr(J) 1 - J has the same eigenvectors in the
    reverse order, so the largest eigenvector of J is the axis of the smallest moment of inertia.

    Parameters
    ----------
    tess : hitgeom.geometry.Tessellation
    about : {"centre", "centroid"}
        "centre" (the code's): r relative to the Voronoi generator; "centroid": relative to the
        polyhedron's centroid (to tell the two ingredients of the code's tensor apart, the vertex
        weighting and the origin).

    Returns
    -------
    (N, 3, 3) float ndarray
        J = mean over the vertex occurrences of r r^T, in length^2 (l0^2 for hitgeom's
        simulations).
    """
    if about not in ("centre", "centroid"):
        raise ValueError(f"about must be 'centre' or 'centroid'; got {about!r}")
    off, ids, verts = tess.facet_vertex_offsets, tess.facet_vertex_indices, tess.vertices
    pairs, shifts = tess.facet_pairs, tess.facet_shifts
    keep = ~tess.facet_zero_area & (pairs[:, 0] != pairs[:, 1])
    counts = np.diff(off)
    facet = np.repeat(np.arange(len(counts)), counts)
    sel = keep[facet]
    facet, v = facet[sel], verts[ids[sel]]
    pts = tess.points if about == "centre" else tess.centroids  # centroids: in the image of points[i]
    box = tess.box
    n = tess.n_cells
    acc = np.zeros((n, 3, 3))
    cnt = np.zeros(n)
    for cell, origin in ((pairs[facet, 0], pts[pairs[facet, 0]]),
                         (pairs[facet, 1], pts[pairs[facet, 1]] + box * shifts[facet])):
        r = v - origin  # the facet's vertices are in the frame of its cell i
        np.add.at(acc, cell, r[:, :, None] * r[:, None, :])
        np.add.at(cnt, cell, 1.0)
    return acc / np.maximum(cnt, 1.0)[:, None, None]


def centre_tissue(tissue, points):
    """The same tissue with every cell's centre at its Voronoi generator instead of its centroid.

    Parameters
    ----------
    tissue : hitgeom.measure.Tissue
        From :meth:`~hitgeom.measure.Tissue.from_tessellation`.
    points : (N, 3) float ndarray
        The tessellation's points, one per cell, in the tissue's unit.

    Returns
    -------
    hitgeom.measure.Tissue
        Cells ``x, y, z`` replaced by ``points`` (the paper's "cell centres" in its Voronoi model);
        facets, volumes and second moments unchanged.
    """
    p = np.asarray(points, float)
    cells = tissue.cells.assign(x=p[:, 0], y=p[:, 1], z=p[:, 2])
    return dataclasses.replace(tissue, cells=cells)


def _max_facet(tissue):
    """Per cell (rows of ``tissue.cells``): the area of its largest heterotypic facet and the sum
    of its heterotypic facets (tissue unit^2)."""
    from ..measure import heterotypic_facets

    f = heterotypic_facets(tissue)
    row = pd.Series(np.arange(len(tissue.cells)), index=tissue.cells["label"].to_numpy())
    a = f["area"].to_numpy(float)
    n = len(tissue.cells)
    largest, total = np.zeros(n), np.zeros(n)
    for side in ("i", "j"):
        c = row[f[side].to_numpy()].to_numpy()
        np.maximum.at(largest, c, a)
        np.add.at(total, c, a)
    return largest, total


def state_tables(positions, types, box) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Heights, registry and orientation of one bilayer state, by each definition.

    Parameters
    ----------
    positions : (N, 3) float array
        Cell centres, in l0.
    types : (N,) int array
        0 / 1 cell types.
    box : (3,) float array
        Periodic box, in l0.

    Returns
    -------
    cells : pandas.DataFrame
        One row per interface cell: ``label, type``; the angles (degrees) of the three axes of
        :data:`AXES` to the local interface normal (``theta_long, theta_short, theta_vertex``)
        and of the paper's code's axis to z (``theta_vertex_z``); ``elongation`` (ours);
        ``max_het_area`` and ``het_area`` (its largest and total heterotypic facet area, l0^2);
        heights (l0) from the local plane (``height_local``), from the plane z = const for the
        centroid (``height_paper``) and for the Voronoi centre (``height_paper_centre``); the
        registry with the largest-facet partner, the same three ways (``registry_local,
        registry_paper, registry_paper_centre``). The paper's readings are NaN where the state
        is not a flat bilayer normal to z (:class:`hitgeom.measure.NotFlatBilayer`).
    pairs : pandas.DataFrame
        One row per heterotypic facet: ``shared_area`` (l0^2), ``registry_local`` and
        ``registry_paper`` (all pairs).
    """
    from .. import measure
    from ..geometry import tessellate

    tess = tessellate(np.asarray(positions, float), np.asarray(box, float))
    tissue = measure.Tissue.from_tessellation(tess, np.asarray(types))
    l0 = tissue.l0
    local = measure.interface_normals(tissue)
    centres = centre_tissue(tissue, tess.points)
    try:
        flat = measure.bilayer_planes(tissue, local=local)
        planes = measure.bilayer_normals(tissue, planes=flat)
        planes_c = measure.bilayer_normals(centres, planes=flat)
    except measure.NotFlatBilayer:  # no planes z = const: the paper's readings are NaN
        planes = planes_c = local.assign(**{k: np.nan for k in ("nx", "ny", "nz", "px", "py", "pz")})
    jv = vertex_moments(tess)
    o = measure.orientation(tissue, normals=local)
    cells = o[["label", "type", "theta_deg", "elongation"]].rename(columns={"theta_deg": "theta_long"})
    cells["theta_short"] = measure.orientation(tissue, normals=local, axis="short")["theta_deg"].to_numpy()
    cells["theta_vertex"] = measure.orientation(tissue, normals=local, tensors=jv)["theta_deg"].to_numpy()
    cells["theta_vertex_z"] = measure.orientation(tissue, normals=planes, tensors=jv)["theta_deg"].to_numpy()
    largest, total = _max_facet(tissue)
    row = pd.Series(np.arange(len(tissue.cells)), index=tissue.cells["label"].to_numpy())[cells["label"]].to_numpy()
    cells["max_het_area"] = largest[row] / l0**2
    cells["het_area"] = total[row] / l0**2

    def by_label(table, column):
        return table.set_index("label")[column].reindex(cells["label"]).to_numpy()

    cells["height_local"] = by_label(measure.heights(tissue, normals=local), "height_l0")
    cells["height_paper"] = by_label(measure.heights(tissue, normals=planes), "height_l0")
    cells["height_paper_centre"] = by_label(measure.heights(centres, normals=planes_c), "height_l0")
    cells["registry_local"] = by_label(measure.registry(tissue, normals=local), "registry")
    cells["registry_paper"] = by_label(measure.registry(tissue, normals=planes), "registry")
    cells["registry_paper_centre"] = by_label(measure.registry(centres, normals=planes_c), "registry")
    r_all = measure.registry(tissue, partner="all", normals=local)
    r_all_paper = measure.registry(tissue, partner="all", normals=planes)
    pairs = pd.DataFrame({"shared_area": r_all["shared_area"].to_numpy() / l0**2,
                          "registry_local": r_all["registry"].to_numpy(),
                          "registry_paper": r_all_paper["registry"].to_numpy()})
    return cells, pairs


def _stack(items):
    """Concatenate (cells, pairs, key) triples into two tables keyed by run and state (``state``:
    a running number)."""
    cells, pairs = [], []
    for k, (c, p, key) in enumerate(items):
        cells.append(c.assign(state=k, **key))
        pairs.append(p.assign(state=k, **key))
    order = ["state"] + list(items[0][2]) if items else []

    def tidy(parts):
        t = pd.concat(parts, ignore_index=True)
        return t[order + [k for k in t.columns if k not in order]]

    return tidy(cells), tidy(pairs)


def calibration_states(table_dir=None, *, s0=5.5, sigma=None, progress: bool = False):
    """:func:`state_tables` of every stored snapshot of a calibration table.

    Parameters
    ----------
    table_dir : path, optional
        A calibration table (default: the shipped one).
    s0, sigma : float or sequence, optional
        Grid values to include (default s0 = 5.5, every sigma).
    progress : bool
        Show a progress bar.

    Returns
    -------
    cells, pairs : pandas.DataFrame
        As :func:`state_tables`, with ``state`` (a running number), ``source`` ("calibration"),
        ``run_id, s0, sigma, dt`` (the run's time step), ``snapshot`` and ``time`` (NaN: the
        table's snapshots are 25 time units apart after t = 100).
    """
    import json

    from .bilayer import _table

    files = snapshot_files(table_dir, s0=s0, sigma=sigma)
    runs = _table(table_dir)[1].runs.set_index("run_id")
    step = {r: float(json.loads(p)["dt"]) for r, p in runs["params"].items()}
    it = files.itertuples()
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, total=len(files), desc="snapshots", unit="state")
    items = []
    for f in it:
        d = np.load(f.path)
        c, p = state_tables(d["positions"], d["types"], d["box"])
        items.append((c, p, {"source": "calibration", "run_id": f.run_id, "s0": f.s0, "sigma": f.sigma,
                             "dt": step[f.run_id], "snapshot": f.snapshot, "time": float("nan")}))
    return _stack(items)


def run_states(run_dirs, *, t_min: float = 0.0):
    """:func:`state_tables` of the trajectory frames of ``hitgeom simulate`` runs.

    Parameters
    ----------
    run_dirs : sequence of path
        Run directories (``params.toml`` and ``trajectory.gsd``).
    t_min : float
        Leave out frames before this time (model time units).

    Returns
    -------
    cells, pairs : pandas.DataFrame
        As :func:`state_tables`, with ``state`` (a running number), ``source`` ("run"),
        ``run_id`` (the directory's name), ``s0, sigma, dt``, ``snapshot`` (frame index) and
        ``time``.
    """
    import gsd.hoomd

    from ..sim import SimParams

    items = []
    for run in map(Path, run_dirs):
        params = SimParams.from_toml(run / "params.toml")
        with gsd.hoomd.open(str(run / "trajectory.gsd"), "r") as traj:
            for k, f in enumerate(traj):
                t = float(f.configuration.step) * params.dt
                if t < t_min:
                    continue
                box = np.asarray(f.configuration.box[:3], float)
                pos = np.mod(np.asarray(f.particles.position, float) + box / 2, box)
                c, p = state_tables(pos, f.particles.typeid.astype(int), box)
                items.append((c, p, {"source": "run", "run_id": run.name, "s0": params.s0, "sigma": params.sigma,
                                     "dt": params.dt, "snapshot": k, "time": t}))
    if not items:
        raise ValueError(f"no trajectory frame at t >= {t_min:g} in {', '.join(map(str, run_dirs))}")
    return _stack(items)



def state_statistics(cells: pd.DataFrame, pairs: pd.DataFrame) -> pd.DataFrame:
    """The scalar readings of every state, by each definition.

    Returns
    -------
    pandas.DataFrame
        One row per state (:data:`STATE_KEYS`): ``delta_z_local``, ``delta_z_paper``,
        ``delta_z_paper_centre`` (l0; per-type spread, mean over the types, as
        :func:`hitgeom.measure.height_spread`) and ``delta_z_paper_<type>`` per type;
        ``registry_local``, ``registry_paper``, ``registry_paper_centre`` (largest-facet
        partner), ``registry_paper_sd`` (its spread over the cells), ``registry_paper_all`` (all
        heterotypic pairs) and ``registry_paper_pairs05`` (pairs sharing more than
        :data:`PAIR_AREA_MIN` l0^2, as the group's code), dimensionless.
    """
    from ..measure import height_spread

    rows = []
    by_state = dict(list(pairs.groupby("state")))
    for state, c in cells.groupby("state", sort=True):
        p = by_state[state]
        types = tuple(sorted(c["type"].astype(str).unique()))
        t = c["type"].astype(str).to_numpy()
        row = {k: c[k].iloc[0] for k in STATE_KEYS}
        for col in ("height_local", "height_paper", "height_paper_centre"):
            row[col.replace("height", "delta_z")] = height_spread(c[col].to_numpy(), t, types)
        for ty in types:
            row[f"delta_z_paper_{ty}"] = float(np.std(c.loc[t == ty, "height_paper"]))
        for col in ("registry_local", "registry_paper", "registry_paper_centre"):
            row[col] = float(c[col].mean())
        row["registry_paper_sd"] = float(c["registry_paper"].std(ddof=0))
        row["registry_paper_all"] = float(p["registry_paper"].mean())
        big = p["shared_area"] > PAIR_AREA_MIN
        row["registry_paper_pairs05"] = float(p.loc[big, "registry_paper"].mean()) if big.any() else float("nan")
        rows.append(row)
    return pd.DataFrame(rows)


def heights_registry_table(stats: pd.DataFrame) -> pd.DataFrame:
    """Per (s0, sigma): mean and single-state spread of every reading of :func:`state_statistics`.

    Returns
    -------
    pandas.DataFrame
        ``s0, sigma, n_states, n_runs`` and ``<reading>_mean``, ``<reading>_std`` (over the states
        of all runs at that grid point, ddof = 1).
    """
    readings = [k for k in stats.columns if k.startswith(("delta_z", "registry"))]
    g = stats.groupby(["s0", "sigma"])
    out = g.size().rename("n_states").to_frame()
    out["n_runs"] = g["run_id"].nunique()
    for k in readings:
        out[f"{k}_mean"] = g[k].mean()
        out[f"{k}_std"] = g[k].std()
    return out.reset_index()


def _cell_set(cells, name, a_min):
    threshold = CELL_SETS[name]
    return cells["max_het_area"] >= (a_min if threshold is None else threshold)


def orientation_table(cells: pd.DataFrame, *, a_min: float | None = None) -> pd.DataFrame:
    """Nematic order of the interface cells' axes, per sigma (and time, for runs), axis
    definition and interface-cell set.

    Parameters
    ----------
    cells : pandas.DataFrame
        From :func:`calibration_states` or :func:`run_states`.
    a_min : float, optional
        Facet detection threshold of the cell set "a facet >= a_min" (l0^2; default
        :data:`hitgeom.measure.A_MIN`).

    Returns
    -------
    pandas.DataFrame
        One row per ``source, sigma, dt, time, axis, cell_set``: ``n_cells``, ``S_n`` (mean (3 cos^2
        theta - 1) / 2), ``mean_theta_deg``, ``frac_above_60`` (fraction of cells with theta >
        60 deg; isotropic: 0.5), ``elongation`` (ours, mean). ``time`` is NaN for the
        calibration's states, which are pooled.
    """
    from ..measure import A_MIN

    a_min = A_MIN if a_min is None else a_min
    rows = []
    cols = list(AXES) + ["theta_vertex_z"]
    for (source, sigma, dt, time), g in cells.groupby(["source", "sigma", "dt", "time"], dropna=False):
        for name in CELL_SETS:
            sub = g[_cell_set(g, name, a_min)]
            for axis in cols:
                th = np.radians(sub[axis].to_numpy())
                rows.append({"source": source, "sigma": sigma, "dt": dt, "time": time, "axis": axis, "cell_set": name,
                             "n_cells": len(th), "S_n": float(np.mean(1.5 * np.cos(th) ** 2 - 0.5)),
                             "mean_theta_deg": float(np.degrees(th.mean())),
                             "frac_above_60": float(np.mean(th > np.radians(60.0))),
                             "elongation": float(sub["elongation"].mean())})
    return pd.DataFrame(rows)


def orientation_figure(cells: pd.DataFrame, sigmas=None, path=None, *, bins: int = 9,
                       cell_set: str = "any heterotypic facet", dpi: int = 70):
    """Rose plots of the angle between each axis definition and the interface normal.

    One row per axis of :data:`AXES`, one column per sigma, source and time step in ``cells``
    (calibration snapshots, or a run's frames, titled with their times), against the isotropic p(theta) ~
    sin(theta) (dashed). ``sigmas``, if given, keeps the nearest of them. Returns the figure;
    saves it at ``path`` (``dpi`` dots per inch).
    """
    from ..measure import A_MIN
    from .figures import _finish, _plt, rose_panel

    plt = _plt(path)
    if sigmas is not None:
        cells = cells[np.isin(cells["sigma"], nearest(cells["sigma"], sigmas))]
    columns = sorted(cells.groupby(["sigma", "source", "dt"]).groups)
    edges = np.linspace(0.0, 90.0, bins + 1)
    ref = sin_theta_reference(edges)
    fig, axes = plt.subplots(len(AXES), len(columns), figsize=(1.6 * len(columns), 1.8 * len(AXES) + 0.3),
                             squeeze=False, subplot_kw={"projection": "polar"})
    labels = {"theta_long": "long axis (ours)", "theta_short": "short axis",
              "theta_vertex": "paper's code (vertices)"}
    for j, (sg, source, dt) in enumerate(columns):
        g = cells[(cells["sigma"] == sg) & (cells["source"] == source) & (cells["dt"] == dt)]
        t0, t1 = g["time"].min(), g["time"].max()
        when = "calibration" if source == "calibration" else (f"t = {t0:g}" if t0 == t1 else f"t = {t0:g}-{t1:g}")
        head = f"sigma = {sg:g}" + ("" if dt == 0.01 else f", dt = {dt:g}") + f"\n{when}\n"
        g = g[_cell_set(g, cell_set, A_MIN)]
        for i, axis in enumerate(AXES):
            ax = axes[i, j]
            rose_panel(ax, g[axis].to_numpy(), edges, ref)
            ax.set_xticks(np.radians([0, 30, 60, 90]))
            ax.tick_params(labelsize=6)
            ax.set_yticklabels([])
            ax.grid(linewidth=0.3)
            th = np.radians(g[axis].to_numpy())
            s_n = float(np.mean(1.5 * np.cos(th) ** 2 - 0.5)) if len(th) else float("nan")
            ax.set_title((head if i == 0 else "") + f"S_n = {s_n:.2f}", fontsize=7)
            if j == 0:
                ax.text(-0.35, 0.5, labels[axis], transform=ax.transAxes, rotation=90, va="center", fontsize=7)
    fig.suptitle(f"theta to the interface normal (0 deg: along it), interface cells with {cell_set}; "
                 "dashed: sin(theta)", fontsize=7)
    return _finish(fig, path, dpi=dpi)


def heights_registry_figure(table: pd.DataFrame, path=None, *, s0: float = 5.5, sigma_floor: float = 0.01):
    """Delta z and mean registry against sigma + ``sigma_floor``, ours (local planes) beside the
    paper's (planes z = const), error bars the single-state spread. Returns the figure."""
    from .figures import _finish, _plt

    plt = _plt(path)
    t = table[np.isclose(table["s0"], s0)].sort_values("sigma")
    x = t["sigma"] + sigma_floor
    fig, axes = plt.subplots(1, 2, figsize=(7.6, 3.0))
    for ax, (k, what) in zip(axes, (("delta_z", "Delta z (l0)"), ("registry", "mean registry R"))):
        for col, label, style in ((f"{k}_local", "ours (local planes)", "o-"),
                                  (f"{k}_paper", "paper's (planes z = const)", "s--")):
            ax.errorbar(x, t[f"{col}_mean"], yerr=t[f"{col}_std"], fmt=style, ms=3, capsize=2, label=label)
        ax.set_xscale("log")
        ax.set_xlabel(f"sigma + {sigma_floor:g}")
        ax.set_title(f"{what}, s0 = {s0:g}", fontsize=9)
    axes[0].legend(fontsize=7)
    return _finish(fig, path)


def main(argv=None) -> int:
    """``python -m hitgeom.paper.definitions {heights,orientation} ... -o OUT``: tables as CSV,
    figures as PNG in OUT."""
    ap = argparse.ArgumentParser(prog="python -m hitgeom.paper.definitions", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    h = sub.add_parser("heights", help="Delta z and registry, ours and the paper's, over the calibration table")
    h.add_argument("runs", nargs="*", help="hitgeom simulate run directories too, frame by frame")
    h.add_argument("--table", help="calibration table directory (default: the shipped one)")
    h.add_argument("--s0", type=float, nargs="+", default=[5.5])
    o = sub.add_parser("orientation", help="rose plots of three axis definitions over sigma")
    o.add_argument("runs", nargs="*", help="hitgeom simulate run directories (bilayer, trajectory frames)")
    o.add_argument("--table", help="calibration table directory (default: the shipped one)")
    o.add_argument("--sigma", type=float, nargs="*", default=[0.1, 0.9], help="calibration sigmas at s0 = 5.5")
    o.add_argument("--t-min", type=float, default=500.0, help="first frame time of the runs drawn (default 500)")
    for p in (h, o):
        p.add_argument("-o", "--output", required=True)
    args = ap.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    if args.what == "heights":
        cells, pairs = calibration_states(args.table, s0=args.s0, progress=True)
        stats = state_statistics(cells, pairs)
        stats.to_csv(out / "definitions_states.csv", index=False)
        table = heights_registry_table(stats)
        table.to_csv(out / "definitions_heights_registry.csv", index=False)
        for s0 in args.s0:
            heights_registry_figure(table, out / f"definitions_heights_registry_s0-{s0:g}.png", s0=s0)
        print(table.round(3).to_string(index=False))
        if args.runs:
            runs = state_statistics(*run_states(args.runs))
            runs.to_csv(out / "definitions_runs.csv", index=False)
            show = ["sigma", "time", "delta_z_local", "delta_z_paper", "registry_local", "registry_paper",
                    "registry_paper_all", "registry_paper_pairs05"]
            print(runs[show].round(3).to_string(index=False))
        return 0
    parts = []
    if args.sigma:
        parts.append(calibration_states(args.table, s0=5.5, sigma=nearest(
            snapshot_files(args.table, s0=5.5)["sigma"], args.sigma), progress=True))
    if args.runs:
        parts.append(run_states(args.runs, t_min=0.0))
    cells = pd.concat([c for c, _ in parts], ignore_index=True)
    cells.to_csv(out / "orientation_cells.csv.gz", index=False)
    table = orientation_table(cells)
    table.to_csv(out / "orientation.csv", index=False)
    steady = cells[(cells["source"] == "calibration") | (cells["time"] >= args.t_min)]
    for name in CELL_SETS:
        slug = {"any heterotypic facet": "", "a facet >= a_min": "_observable", "a facet >= 0.5 l0^2": "_pairs05"}[name]
        orientation_figure(steady, path=out / f"orientation_rose{slug}.png", cell_set=name)
    show = table[table["cell_set"] == "any heterotypic facet"].fillna({"time": -1.0}).pivot_table(
        index=["source", "sigma", "dt", "time"], columns="axis", values="S_n")
    print("S_n of the interface cells (time -1: the calibration's snapshots, pooled)")
    print(show.round(3).to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
