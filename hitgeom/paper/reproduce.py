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


def restoring(outdir: Path, *, quick=False, table=None, progress=False, sweep=False, budget_min=None,
              grown=False, n=None, steps=None, spacing=None, max_iter=None, **_) -> dict:
    """Restoring forces on interface cells of minimised bilayer steady states (SM).

    ``sweep=True``: the paper's sigma = 0.16 ... 0.32 on three states each
    (:func:`hitgeom.paper.restoring.restoring_sweep`), resumable in ``OUTDIR/states/`` and
    limited to ``budget_min`` wall-clock minutes per call; ``max_iter`` FIRE iterations per
    state (default 3000). With ``grown=True`` the states are grown at each target sigma
    (:func:`hitgeom.paper.restoring.grown_states`: ``n`` cells, default 216, ``steps``
    dynamics steps, default 20000, independent runs or, with ``spacing``, snapshots of one run
    per sigma that many steps apart; in ``OUTDIR/grow/`` and ``OUTDIR/grown/``) instead of
    taken from the calibration snapshots."""
    from .restoring import EPSILONS, bulk_restoring_study

    if sweep:
        return _restoring_sweep(outdir, quick=quick, table=table, progress=progress, budget_min=budget_min,
                                grown=grown, n=n, steps=steps, spacing=spacing, max_iter=max_iter)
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


def _restoring_sweep(outdir: Path, *, quick, table, progress, budget_min, grown=False, n=None, steps=None,
                     spacing=None, max_iter=None) -> dict:
    import time

    from .restoring import EPSILONS, NOISE_FLOOR, grown_states, restoring_sweep

    plt = _agg()
    t0 = time.perf_counter()
    wall = None if budget_min is None else 60.0 * budget_min
    workers = 1 if quick else None  # a quick run is not worth a cluster
    kw = ({"sigma": (0.16, 0.32), "n_states": 1, "max_iter": 30, "n_cells": 2, "epsilons": EPSILONS[::4]}
          if quick else {})
    if max_iter is not None:
        kw["max_iter"] = max_iter
    if grown:
        grow = {"sigma": kw.pop("sigma", None), "n_states": kw.pop("n_states", None),
                "n": n if n is not None else (64 if quick else 216),
                "steps": steps if steps is not None else (200 if quick else 20_000), "spacing": spacing}
        kw["states"] = grown_states(outdir, s0=5.5, max_wall_s=wall, progress=progress, n_workers=workers,
                                    **{k: v for k, v in grow.items() if v is not None})
        if wall is not None:
            wall = max(0.0, wall - (time.perf_counter() - t0))
        if not len(kw["states"]):
            raise ValueError(f"no grown state finished within --budget-min {budget_min}: rerun with the same OUT "
                             "to continue growing")
    res = restoring_sweep(outdir, s0=5.5, table_dir=table, progress=progress, max_wall_s=wall, n_workers=workers,
                          **kw)
    sc, fr = res["scaling"], res["forces"]
    sigmas = sorted(sc["sigma"].unique())
    cmap = plt.get_cmap("Blues")
    colour = {s: cmap(0.35 + 0.65 * k / max(1, len(sigmas) - 1)) for k, s in enumerate(sigmas)}
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.4))
    small = fr[fr["epsilon"] == fr["epsilon"].min()]
    bins = np.linspace(-9, 0, 28)
    for s in sigmas:
        f = small.loc[small["sigma"] == s, "force"].to_numpy()
        axes[0].hist(np.log10(f[f > 0]), bins=bins, histtype="step", color=colour[s], lw=1.5, label=f"sigma = {s:g}")
    axes[0].axvline(np.log10(NOISE_FLOOR), color="k", ls=":", lw=1)
    axes[0].set_xlabel(f"log10 f_R at epsilon = {fr['epsilon'].min():.0e}")
    axes[0].set_ylabel("cells")
    axes[0].legend(fontsize=7)
    keys = ["sigma", "state", "cell"]
    f = fr.join(sc.set_index(keys)["kind"], on=keys)
    for s in sigmas:
        for kind, marker in (("cusp", "*"), ("hookean", "o")):
            m = f[(f["sigma"] == s) & (f["kind"] == kind)].groupby("epsilon")["force"].mean()
            if len(m):
                axes[1].loglog(m.index, m.to_numpy(), marker=marker, ms=4, color=colour[s], lw=0.8,
                               mfc="none" if kind == "hookean" else colour[s])
    e = np.asarray(sorted(fr["epsilon"].unique()))
    axes[1].loglog(e, e, "k--", lw=0.8, label="slope 1 (Hookean)")
    axes[1].set_xlabel("epsilon (l0)")
    axes[1].set_ylabel("<f_R>: * cusp cells, o Hookean cells")
    axes[1].legend(fontsize=7)
    summ = res["summary"]
    axes[2].plot(summ["sigma"], summ["fraction_converged"], "s-", label=f"converged (max|F| <= {NOISE_FLOOR:g})")
    axes[2].plot(summ["sigma"], summ["fraction_cusp"], "*-", label="cusp-like cells")
    axes[2].plot(summ["sigma"], summ["fraction_above_floor"], "o--", label="f_R above the noise floor")
    axes[2].set_xlabel("sigma")
    axes[2].set_ylabel("fraction")
    axes[2].set_ylim(-0.05, 1.05)
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    out = {k: _csv(v, outdir / f"restoring_sweep_{k}.csv") for k, v in res.items()}
    if grown:  # the grown states with their steadiness check
        out["grown"] = _csv(kw["states"], outdir / "restoring_sweep_grown.csv")
    out["figure"] = _png(fig, outdir / "restoring_sweep.png")
    return out


def sorting(outdir: Path, *, quick=False, config=None, budget_min=None, progress=False, **_) -> dict:
    """DP(t) from a mixed start (paper figure 1c), time over the measured self-diffusion time.

    The runs live in ``OUTDIR/runs/`` and are resumed by the next call with the same
    ``outdir``; ``config`` is a campaign file (``sim/sorting.toml``), ``budget_min`` the
    wall-clock minutes this call may spend (default: until every run is done)."""
    from .demixing import SORTING_DEFAULTS, dp_max, read_sorting_config, sorting_campaign, sorting_domains

    plt = _agg()
    cfg = read_sorting_config(config) if config else dict(SORTING_DEFAULTS)
    if quick:
        cfg.update(sigma=(0.01, 1.0), n=64, steps=400, log_every=50, chunk=200)
    t = sorting_campaign(outdir / "runs", max_wall_s=None if budget_min is None else 60.0 * budget_min,
                         progress=progress, n_workers=1 if quick else None, **cfg)
    rows = []
    for sigma, g in t.groupby("sigma"):
        g = g.sort_values("step")
        tail = g[g["time"] >= 0.9 * g["time"].max()]
        rows.append({"sigma": sigma, "steps": int(g["step"].max()), "time": float(g["time"].max()),
                     "tau_s": float(g["tau_s"].iloc[0]), "tau_pooled": float(g["tau_pooled"].iloc[0]),
                     "t_over_tau": float(g["t_over_tau"].max()), "dp_start": float(g["demixing"].iloc[0]),
                     "dp_final": float(tail["demixing"].mean()), "msd_final": float(g["msd"].iloc[-1])})
    # the paper plots DP over the largest DP of its size (flat bilayers, SM "dp_max")
    top = float(dp_max(sizes=(int(cfg["n"]),))["dp"].mean())
    summary = pd.DataFrame(rows).assign(dp_max=top)
    summary["dp_final_over_max"] = summary["dp_final"] / top
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.3))
    for k, (sigma, g) in enumerate(t.groupby("sigma")):
        axes[0].plot(g["t_over_tau"], g["demixing"] / top, color=f"C{k}", lw=1, label=f"sigma = {sigma:g}")
        axes[1].loglog(g["time"].iloc[1:], g["msd"].iloc[1:], color=f"C{k}", lw=1)
    axes[0].set_xlabel("t / tau_s")
    axes[0].set_ylabel(f"DP / DP_max (DP_max = {top:.3f}, N = {cfg['n']})")
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("t (model units)")
    axes[1].set_ylabel("MSD (l0^2)")
    fig.tight_layout()
    domains = sorting_domains(outdir / "runs", n=int(cfg["n"]))
    return {"table": _csv(t, outdir / "sorting_log.csv"), "summary": _csv(summary, outdir / "sorting_summary.csv"),
            "domains": _csv(domains, outdir / "sorting_domains.csv"), "figure": _png(fig, outdir / "sorting.png")}


def prisms(outdir: Path, **_) -> dict:
    """New facets of a hexagonal prism pushed perpendicular / parallel to the interface (SM)."""
    from .toy import prism_perturbation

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
    from .toy import nine_cell_energy, paper_expansion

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
    from .toy import bcc as toy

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


#: one-sided offsets (in R) at which :func:`bcc_constructions` reads the slopes at R = 0 and 1:
#: the string's, and the layer and block slides' (down to 1e-5: a kink keeps its slope)
KINK_STEPS = (0.02, 0.01, 0.005, 0.0025)
SLIDE_KINK_STEPS = (1e-2, 1e-3, 1e-4, 1e-5)


def bcc_constructions(outdir: Path, *, quick=False, **_) -> dict:
    """Does any construction of the BCC toy give the paper's cusp-like minima?

    The string (a row of two cells, :mod:`hitgeom.paper.toy.bcc`): tension on the strip, on the
    sliding string's heterotypic facets ("interface") or on every heterotypic facet ("all");
    the rest of the crystal rigid or relaxed at zero tension ("shape"); with tension
    "interface", also relaxed with the tension on ("full") at sigma = 2 and 3. The layer and
    block slides (:mod:`hitgeom.paper.toy.bcc_slides`): rigid with the tension on the strip
    or the whole interface, relaxed at zero tension, and relaxed with the model's tension
    ("all") on at sigma = 2, 3, 4. ``quick``: the rigid cases only, on coarser grids."""
    from .toy.bcc_constructions import read_construction

    sigmas = np.concatenate([[0.001, 0.25, 0.5, 0.75], np.arange(1.0, 4.0001, 0.25)])
    step = 0.25 if quick else 0.05
    slide_sigmas = np.round(np.concatenate([[0.001], np.arange(step, 4.5001, step)]), 6)
    grid = np.linspace(0.0, 1.0, 11 if quick else 41)
    cases = [("string", "strip", False), ("string", "interface", False), ("string", "all", False)]
    if not quick:
        cases += [("string", "interface", "shape"), ("string", "all", "shape"), ("string", "interface", "full")]
    cases += [("layer", "strip", False), ("layer", "interface", False), ("block", "strip", False),
              ("block", "all", False)]
    if not quick:
        cases += [("layer", "interface", "shape"), ("block", "all", "shape"), ("layer", "all", "full"),
                  ("block", "all", "full")]
    read = []
    for construction, tension, relax in cases:
        string = construction == "string"
        read.append(read_construction(construction, tension, relax, grid=grid, sigmas=sigmas if string else slide_sigmas,
                                      steps=KINK_STEPS if string else SLIDE_KINK_STEPS,
                                      full_sigmas=(2.0, 3.0) if string else (2.0, 3.0, 4.0)))

    def table(key, which=lambda r: True):
        parts = [r[key] for r in read if which(r) and len(r[key])]
        return pd.concat(parts, ignore_index=True)

    def slides(r):
        return r["row"]["construction"] != "string"

    out = {"summary": _csv(pd.DataFrame([r["row"] for r in read]), outdir / "bcc_constructions.csv"),
           "minima": _csv(table("minima"), outdir / "bcc_constructions_minima.csv"),
           "kinks": _csv(table("kinks"), outdir / "bcc_constructions_kinks.csv"),
           "slide_scans": _csv(table("scan", slides), outdir / "bcc_slides_scans.csv"),
           "slide_ground": _csv(table("ground", slides), outdir / "bcc_slides_ground_state.csv")}
    out["slide_figure"] = _png(_slides_figure(table("scan", slides), table("ground", slides)),
                               outdir / "bcc_slides.png")
    return out


def _slides_figure(scans: pd.DataFrame, ground: pd.DataFrame, sigmas=(1.0, 2.0, 2.5, 3.0, 3.5, 4.0)):
    """E(R) - E(0) of the layer and block slides for several sigma (one panel per rigid or
    relaxed case), and the ground-state R versus sigma against the paper's sigma_c ~ 3 and its
    cusp branch from sigma ~ 2."""
    plt = _agg()
    keys = ["construction", "tension", "relax"]
    cases = list(scans.groupby(keys, sort=False).groups)
    ncol = 4
    nrow = -(-(len(cases) + 1) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(15.5, 3.3 * nrow), squeeze=False)
    cmap = plt.get_cmap("cool")
    for ax, case in zip(axes.flat, cases):
        g = scans[(scans[keys] == pd.Series(case, index=keys)).all(axis=1)]
        g = g[(g["slide"] >= 0) & (g["slide"] <= 1)].sort_values(["sigma", "slide"])
        for k, sg in enumerate(sigmas):
            if case[2] == "full":
                c = g[np.isclose(g["sigma"], sg)]
                if not len(c):
                    continue
                e = c["energy"].to_numpy()
                x = c["registry"].to_numpy()
            else:
                c = g.drop_duplicates("slide")
                e, x = (c["shape_energy"] + sg * c["shared_area"]).to_numpy(), c["registry"].to_numpy()
            ax.plot(x, e - e[0], color=cmap(k / max(1, len(sigmas) - 1)), lw=1.2, label=f"sigma = {sg:g}")
        ax.set_title(f"{case[0]}, tension on {case[1]}, {case[2]}", fontsize=9)
        ax.set_xlabel("registry R (imposed)")
        ax.set_ylabel("E(R) - E(0)")
    axes.flat[0].legend(fontsize=7)
    ax = axes.flat[len(cases)]
    for case, gg in ground.groupby(keys, sort=False):
        if case[2] == "full":
            ax.plot(gg["sigma"], gg["registry"], "s", ms=5, mfc="none", label=" / ".join(case))
        else:
            ax.plot(gg["sigma"], gg["registry"], "-", lw=1.2, label=" / ".join(case))
    ax.axvline(3.0, color="k", ls="--", lw=0.8, label="paper: sigma_c ~ 3")
    ax.axvline(2.0, color="k", ls=":", lw=0.8, label="paper: cusp branch from ~ 2")
    ax.set_xlabel("sigma")
    ax.set_ylabel("ground-state R")
    ax.legend(fontsize=6)
    for extra in list(axes.flat)[len(cases) + 1:]:
        extra.axis("off")
    fig.tight_layout()
    return fig


def hcp(outdir: Path, *, quick=False, **_) -> dict:
    """The HCP toy (paper figures "hcp_trial", "hcp_extra"): ground-state registry versus sigma
    for s0 = 5.4 ... 5.7."""
    from .toy import hcp_ground_state_registry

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


def noise_floor(outdir: Path, *, quick=False, progress=False, budget_min=None, n=None, steps=None, max_iter=None,
                states=None, **_) -> dict:
    """The paper's minimisation (steepest descent, dt = 0.001, up to 1e6 steps) of states grown at
    sigma = 0.16 ... 0.32, then minimisation at fixed topology
    (:func:`hitgeom.paper.noise_floor.noise_floor_study`), resumable: ``n`` cells (default 216),
    ``steps`` growth steps (default 40000), ``max_iter`` descent steps (default 1e6), ``states``
    independent states per sigma (default 3), ``budget_min`` wall-clock minutes per call."""
    from .noise_floor import noise_floor_figure, noise_floor_study

    kw = ({"sigma": (0.16, 0.32), "n": 64, "n_states": 1, "steps": 200, "max_steps": 300, "chunk": 100,
           "fixed_iter": 200, "n_workers": 1} if quick else {})
    for key, v in (("n", n), ("steps", steps), ("max_steps", max_iter), ("n_states", states)):
        if v is not None:
            kw[key] = v
    res = noise_floor_study(outdir, max_wall_s=None if budget_min is None else 60.0 * budget_min,
                            progress=progress, **kw)
    out = {k: _csv(res[k], outdir / f"noise_floor_{k}.csv") for k in ("summary", "traces", "rounds", "grown")}
    if len(res["traces"]):
        _agg()
        out["figure"] = _png(noise_floor_figure(res["traces"]), outdir / "noise_floor.png")
    return out


#: result name -> function(outdir, quick=..., table=..., progress=...)
RESULTS = {"bilayer": bilayer, "dp-max": dp_max, "restoring": restoring, "prisms": prisms, "nine-cell": nine_cell,
           "bcc": bcc, "bcc-constructions": bcc_constructions, "hcp": hcp, "sorting": sorting,
           "noise-floor": noise_floor}


def reproduce(name: str, outdir, *, quick: bool = False, table=None, progress: bool = False, **options) -> dict:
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
    options
        Options of the long, resumable results ("restoring", "sorting"): ``config`` (a
        campaign file), ``budget_min`` (wall-clock minutes of this call; rerun to continue).

    Returns
    -------
    dict
        What was written: key -> path.
    """
    if name not in RESULTS:
        raise ValueError(f"unknown result {name!r}; choose one of {', '.join(RESULTS)}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    return RESULTS[name](outdir, quick=quick, table=table, progress=progress, **options)
