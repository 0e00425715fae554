"""One call per result of the paper: compute its tables, draw its figure, write both to a folder.

``reproduce(name, outdir)`` is what ``hitgeom paper NAME -o OUT/`` runs; :data:`RESULTS` lists
the names. Every table is written as CSV (atomically), every figure as PNG; ``quick=True``
makes the expensive ones small (the test suite's setting).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .._atomic import atomic_path


def _csv(df: pd.DataFrame, path: Path) -> Path:
    with atomic_path(path) as tmp:
        df.to_csv(tmp, index=False)
    return path


def _png(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def _agg():
    # no backend switch: headless matplotlib falls back to Agg by itself, and a notebook keeps
    # its inline backend for what it draws afterwards
    import matplotlib.pyplot as plt

    return plt


def bilayer(outdir: Path, *, quick=False, table=None, s0=5.5, progress=False) -> dict:
    """Figures 2, 3, 6 and SM S2 from a calibration table and its snapshots."""
    from . import bilayer as b
    from . import figures as f

    _agg()
    out = {}
    curves = b.steady_state_curves(table)
    out["curves"] = _csv(curves, outdir / "bilayer_curves.csv")
    out["registry_onset"] = _csv(b.registry_onset(table), outdir / "registry_onset.csv")
    sigmas = sorted(float(v) for v in curves["sigma"].unique())
    use = b.nearest(sigmas, [0.0, 0.3, 2.0] if quick else [0.0, 0.1, 0.3, 1.0, 2.0])
    geo = b.bilayer_geometry(table, s0=s0, sigma=use, max_snapshots=1 if quick else None, progress=progress)
    out["cells"] = _csv(geo.cells, outdir / "bilayer_cells.csv")
    out["facets"] = _csv(geo.facets, outdir / "bilayer_facets.csv")
    out["fig_shape"] = _png(f.curves_figure(curves, ["s_boundary", "s_bulk"]), outdir / "shape_index.png")
    out["fig_rose"] = _png(f.rose_figure(geo.cells, s0, use), outdir / "rose.png")
    out["fig_facets"] = _png(f.facet_area_figure(geo.facets, s0, b.nearest(sigmas, [0.32, 1.0, 2.0])),
                             outdir / "facet_areas.png")
    out["fig_heights"] = _png(f.height_figure(geo.cells, s0, use), outdir / "heights.png")
    out["fig_registry"] = _png(f.registry_pdf_figure(geo.cells, s0, use), outdir / "registry_pdf.png")
    out["fig_curves"] = _png(f.curves_figure(curves, ["nematic_order", "registry", "delta_z",
                                                      "facet_mean_observable_area_l0"]), outdir / "curves.png")
    out["fig_map"] = _png(f.registry_heatmap(b.registry_map(table)), outdir / "registry_map.png")
    return out


def dp_max(outdir: Path, *, quick=False, **_) -> dict:
    """DP_max versus N (SM) and which way it is linear."""
    from .demixing import SIZES, dp_max as compute, dp_scaling

    plt = _agg()
    t = compute(sizes=(64, 216, 512) if quick else SIZES, seeds=(0, 1) if quick else (0, 1, 2))
    fit = dp_scaling(t)
    m = t.groupby("n")["dp"].mean()
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.3))
    for ax, (name, x) in zip(axes, (("N^(1/3)", m.index ** (1 / 3)), ("N^(-1/3)", m.index ** (-1 / 3)))):
        row = fit.set_index("x").loc[name]
        ax.plot(x, m.to_numpy(), "o")
        xx = np.linspace(float(np.min(x)), float(np.max(x)), 50)
        ax.plot(xx, row["slope"] * xx + row["intercept"], "k--", lw=1, label=f"line, r2 = {row['r2']:.4f}")
        ax.set_xlabel(name)
        ax.set_ylabel("DP_max")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return {"table": _csv(t, outdir / "dp_max.csv"), "fit": _csv(fit, outdir / "dp_max_fit.csv"),
            "figure": _png(fig, outdir / "dp_max.png")}


def restoring(outdir: Path, *, quick=False, table=None, progress=False, **_) -> dict:
    """Restoring forces on interface cells of minimised bilayer steady states (SM)."""
    from .restoring import EPSILONS, bulk_restoring_study

    plt = _agg()
    res = bulk_restoring_study(table, s0=5.5, sigma=(0.3,) if quick else (0.2, 0.3),
                               max_snapshots=1, max_iter=50 if quick else 5000,
                               n_cells=3 if quick else 20, epsilons=EPSILONS[::4] if quick else EPSILONS,
                               progress=progress)
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.3))
    kinds = res["scaling"].set_index(["run_id", "snapshot", "cell"])["kind"]
    for (key, g) in res["forces"].groupby(["run_id", "snapshot", "cell"]):
        kind = kinds.loc[key]
        colour = {"cusp": "C3", "hookean": "C0"}.get(kind, "0.6")
        g = g.sort_values("epsilon")
        axes[0].loglog(g["epsilon"], np.abs(g["force"]), color=colour, lw=0.8, alpha=0.7)
    axes[0].set_xlabel("epsilon (l0)")
    axes[0].set_ylabel("|restoring force|")
    axes[0].set_title("red: cusp-like, blue: Hookean", fontsize=9)
    s = res["scaling"].dropna(subset=["slope"])
    axes[1].hist(s["slope"], bins=20)
    axes[1].set_xlabel("d log f / d log epsilon (1 Hookean, 0 cusp)")
    fig.tight_layout()
    out = {k: _csv(v, outdir / f"restoring_{k}.csv") for k, v in res.items()}
    out["figure"] = _png(fig, outdir / "restoring.png")
    return out


def prisms(outdir: Path, **_) -> dict:
    """New facets of a hexagonal prism pushed perpendicular / parallel to the interface (SM)."""
    from ..sim.toy import prism_perturbation

    rows = []
    for direction in ("perpendicular", "parallel"):
        for eps in (1e-3, 1e-2):
            f = prism_perturbation(direction, eps)
            rows.append(f.assign(direction=direction, epsilon=eps))
    t = pd.concat(rows, ignore_index=True)
    counts = t.groupby(["direction", "epsilon"]).size().rename("new_facets").reset_index()
    return {"facets": _csv(t, outdir / "prism_facets.csv"), "counts": _csv(counts, outdir / "prism_counts.csv")}


def nine_cell(outdir: Path, **_) -> dict:
    """The SM's 2D nine-cell calculation against its leading-order expression (eq. S5)."""
    from ..sim.toy import nine_cell_energy, paper_expansion

    plt = _agg()
    eps = np.geomspace(1e-4, 2e-2, 25)
    rows = []
    for g0 in (0.1, 1.0):
        for e in eps:
            exact = nine_cell_energy(e, g0)
            rows.append({"gamma0": g0, "epsilon": e, **exact, "change": exact["energy"] - 3 * g0,
                         "paper_change": float(paper_expansion(e, g0)) - 3 * g0})
    t = pd.DataFrame(rows)
    fig, ax = plt.subplots(figsize=(4.8, 3.4))
    for c, (g0, g) in enumerate(t.groupby("gamma0")):
        ax.loglog(g["epsilon"], g["change"], color=f"C{c}", label=f"exact, gamma0 = {g0:g}")
        ax.loglog(g["epsilon"], g["paper_change"], "--", color=f"C{c}", label=f"SM eq. S5, gamma0 = {g0:g}")
    ax.set_xlabel("epsilon (lattice units)")
    ax.set_ylabel("E - 3 gamma0")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return {"table": _csv(t, outdir / "nine_cell.csv"), "figure": _png(fig, outdir / "nine_cell.png")}


def bcc(outdir: Path, *, quick=False, **_) -> dict:
    """The BCC toy (paper figure "bcc_panel"): rigid string slides, tension on the strip between
    the two strings and on all the sliding string's heterotypic facets."""
    from ..sim.toy import bcc as toy

    plt = _agg()
    registry = np.linspace(0.0, 1.0, 21 if quick else 81)
    sigmas = np.concatenate([[0.001, 0.25, 0.5, 0.75], np.arange(1.0, 4.0001, 0.25)])
    scans, ground, minima, crit = [], [], [], []
    for tension in ("strip", "interface"):
        sc = toy.bcc_string_scan(0.0, registry, tension=tension)
        gs = toy.ground_state_registry(sigmas, scan=sc)
        scans.append(sc.assign(tension=tension))
        ground.append(gs.assign(tension=tension))
        minima.append(gs.attrs["minima"].assign(tension=tension))
        crit.append({"tension": tension, "sigma_c": gs.attrs.get("sigma_c", np.nan)})
    scans, ground = pd.concat(scans, ignore_index=True), pd.concat(ground, ignore_index=True)
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.4))
    for tension, g in scans.groupby("tension"):
        axes[0].plot(g["registry"], g["shared_area"], label=f"tension on {tension}")
    axes[0].set_xlabel("registry R")
    axes[0].set_ylabel("shared area (l0^2)")
    axes[0].legend(fontsize=8)
    g = scans[scans["tension"] == "interface"]
    cmap = plt.get_cmap("cool")
    for k, sg in enumerate(np.arange(1.0, 4.0001, 0.25)):
        e = g["shape_energy"] + sg * g["shared_area"]
        axes[1].plot(g["registry"], e - e.iloc[0], color=cmap(k / 12))
    axes[1].set_xlabel("registry R")
    axes[1].set_ylabel("E(R) - E(0), sigma 1 ... 4")
    for tension, gg in ground.groupby("tension"):
        axes[2].plot(gg["sigma"], gg["registry"], "o-", ms=3, label=f"tension on {tension}")
    axes[2].set_xlabel("sigma")
    axes[2].set_ylabel("ground-state R")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    return {"scans": _csv(scans, outdir / "bcc_scans.csv"), "ground": _csv(ground, outdir / "bcc_ground_state.csv"),
            "minima": _csv(pd.concat(minima, ignore_index=True), outdir / "bcc_minima.csv"),
            "sigma_c": _csv(pd.DataFrame(crit), outdir / "bcc_sigma_c.csv"), "figure": _png(fig, outdir / "bcc.png")}


def hcp(outdir: Path, *, quick=False, **_) -> dict:
    """The HCP toy (paper figures "hcp_trial", "hcp_extra"): ground-state registry versus sigma
    for s0 = 5.4 ... 5.7."""
    from ..sim.toy import hcp_ground_state_registry

    plt = _agg()
    sigmas = [0.001, 0.003, 0.01, 0.031, 0.1, 0.31, 1.0, 3.0]
    kw = {"s0s": (5.5,), "registry": np.linspace(0.0, 1.0, 3), "max_eval": 60} if quick else {}
    gs = hcp_ground_state_registry(sigmas=sigmas, **kw)
    fig, ax = plt.subplots(figsize=(4.8, 3.4))
    for s0, g in gs.groupby("s0"):
        ax.semilogx(g["sigma"], g["registry"], "h-", label=f"s0 = {s0:g}")
    ax.set_xlabel("sigma")
    ax.set_ylabel("ground-state R")
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = {"ground": _csv(gs, outdir / "hcp_ground_state.csv"), "figure": _png(fig, outdir / "hcp.png")}
    if "scans" in gs.attrs:
        out["scans"] = _csv(gs.attrs["scans"], outdir / "hcp_scans.csv")
    return out


#: result name -> function(outdir, quick=..., table=..., progress=...)
RESULTS = {"bilayer": bilayer, "dp-max": dp_max, "restoring": restoring, "prisms": prisms, "nine-cell": nine_cell,
           "bcc": bcc, "hcp": hcp}


def reproduce(name: str, outdir, *, quick: bool = False, table=None, progress: bool = False) -> dict:
    """Compute one of the paper's results and write its tables and figures to ``outdir``.

    Parameters
    ----------
    name : str
        One of :data:`RESULTS`.
    outdir : path
        Created if missing.
    quick : bool
        Small version (seconds to a minute).
    table : path, optional
        Calibration table directory for the results built on the sweep (default: shipped).
    progress : bool

    Returns
    -------
    dict
        What was written: key -> path.
    """
    if name not in RESULTS:
        raise ValueError(f"unknown result {name!r}; choose one of {', '.join(RESULTS)}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    return RESULTS[name](outdir, quick=quick, table=table, progress=progress)
