"""Figures of the paper's bilayer results, drawn from the tables of :mod:`hitgeom.paper.bilayer`.

Every function takes tidy tables, returns the matplotlib figure and, given ``path``, saves it.
"""

from __future__ import annotations

import numpy as np

from .bilayer import nearest, sin_theta_reference


def _plt(path):
    import matplotlib.pyplot as plt

    return plt


def _finish(fig, path, *, dpi: int = 110):
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=dpi)
        _plt(path).close(fig)
    return fig


def _colours(n):
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("viridis")
    return [cmap(k / max(n - 1, 1)) for k in range(n)]


def curves_figure(curves, signatures=("s_boundary", "s_bulk"), path=None, *, sigma_floor=0.01):
    """Signatures against sigma + ``sigma_floor`` (log axis), one line per s0, error bars the
    single-snapshot spread (paper figure 2b for the shape indices)."""
    plt = _plt(path)
    fig, axes = plt.subplots(1, len(signatures), figsize=(4.2 * len(signatures), 3.3), squeeze=False)
    s0s = np.sort(curves["s0"].unique())
    for ax, k in zip(axes.flat, signatures):
        part = curves[curves["signature"] == k]
        for c, s0 in zip(_colours(len(s0s)), s0s):
            g = part[part["s0"] == s0].sort_values("sigma")
            ax.errorbar(g["sigma"] + sigma_floor, g["mean"], yerr=g["std"], color=c, marker="o", ms=3,
                        capsize=2, label=f"s0 = {s0:g}")
        ax.set_xscale("log")
        ax.set_xlabel(f"sigma + {sigma_floor:g}")
        ax.set_title(k)
    axes.flat[0].legend(fontsize=7)
    return _finish(fig, path)


def rose_panel(ax, theta_deg, edges, reference):
    """One rose plot on a polar axis: the fraction of angles (degrees, in [0, 90]) per bin of
    ``edges`` (degrees) as bars, ``reference`` (probability per bin) dashed."""
    p, _ = np.histogram(theta_deg, bins=edges)
    p = p / max(p.sum(), 1)
    ax.bar(np.radians(edges[:-1]), p, width=np.radians(np.diff(edges)), align="edge", alpha=0.7,
           edgecolor="k", linewidth=0.5)
    ax.plot(np.radians(0.5 * (edges[:-1] + edges[1:])), reference, "k--", lw=1)
    ax.set_thetamin(0)
    ax.set_thetamax(90)


def rose_figure(cells, s0, sigmas, path=None, *, bins=9):
    """Rose plots of the long-axis angle theta of interface cells to the interface normal, one
    panel per sigma, against the isotropic p(theta) ~ sin(theta) (dashed; paper figure 2c)."""
    plt = _plt(path)
    sel = cells[np.isclose(cells["s0"], s0)]
    sigmas = nearest(sel["sigma"], sigmas)
    edges = np.linspace(0.0, 90.0, bins + 1)
    ref = sin_theta_reference(edges)
    fig, axes = plt.subplots(1, len(sigmas), figsize=(2.9 * len(sigmas), 3.2), squeeze=False,
                             subplot_kw={"projection": "polar"})
    for ax, sg in zip(axes.flat, sigmas):
        th = sel.loc[np.isclose(sel["sigma"], sg), "theta_deg"].to_numpy()
        rose_panel(ax, th, edges, ref)
        ax.set_title(f"sigma = {sg:g} (n = {len(th)})", fontsize=9)
    fig.suptitle(f"long axis to the interface normal, s0 = {s0:g}; dashed: sin(theta)", fontsize=9)
    return _finish(fig, path)


def facet_area_figure(facets, s0, sigmas, path=None, *, bins=40, a_max=2.0):
    """P(a) of heterotypic facet areas (l0^2) at the given sigmas (paper SM figure S2)."""
    plt = _plt(path)
    sel = facets[np.isclose(facets["s0"], s0)]
    sigmas = nearest(sel["sigma"], sigmas)
    fig, ax = plt.subplots(figsize=(4.6, 3.4))
    edges = np.linspace(0.0, a_max, bins + 1)
    for c, sg in zip(_colours(len(sigmas)), sigmas):
        a = sel.loc[np.isclose(sel["sigma"], sg), "area_l0"].to_numpy()
        ax.hist(a, bins=edges, density=True, histtype="step", color=c, lw=1.5, label=f"sigma = {sg:g}")
    ax.set_xlabel("heterotypic facet area a (l0^2)")
    ax.set_ylabel("P(a)")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.set_title(f"s0 = {s0:g}", fontsize=9)
    return _finish(fig, path)


def _pdf_figure(cells, column, xlabel, s0, sigmas, path, edges):
    plt = _plt(path)
    sel = cells[np.isclose(cells["s0"], s0)]
    sigmas = nearest(sel["sigma"], sigmas)
    fig, ax = plt.subplots(figsize=(4.6, 3.4))
    for c, sg in zip(_colours(len(sigmas)), sigmas):
        x = sel.loc[np.isclose(sel["sigma"], sg), column].dropna().to_numpy()
        ax.hist(x, bins=edges, density=True, histtype="step", color=c, lw=1.5, label=f"sigma = {sg:g}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("pdf")
    ax.legend(fontsize=8)
    ax.set_title(f"interface cells, s0 = {s0:g}", fontsize=9)
    return _finish(fig, path)


def height_figure(cells, s0, sigmas, path=None):
    """pdf of interface-cell heights (signed distance from the local interface plane, l0) at the
    given sigmas (paper figure 3)."""
    return _pdf_figure(cells, "height", "height (l0)", s0, sigmas, path, np.linspace(-1.5, 1.5, 41))


def registry_pdf_figure(cells, s0, sigmas, path=None):
    """pdf of the registry R of interface cells at the given sigmas (paper figure 3)."""
    return _pdf_figure(cells, "registry", "registry R", s0, sigmas, path, np.linspace(-0.5, 1.0, 31))


def registry_heatmap(rmap, path=None):
    """The mean registry over (sigma, s0) (paper figure 6); ``rmap`` from
    :func:`~hitgeom.paper.bilayer.registry_map`."""
    plt = _plt(path)
    fig, ax = plt.subplots(figsize=(5.6, 3.6))
    sig = rmap.columns.to_numpy(float)
    s0 = rmap.index.to_numpy(float)
    im = ax.imshow(rmap.to_numpy(float), origin="lower", aspect="auto", cmap="magma", vmin=0, vmax=1,
                   extent=(-0.5, len(sig) - 0.5, -0.5, len(s0) - 0.5))
    ax.set_xticks(range(len(sig)), [f"{v:g}" for v in sig], rotation=60, fontsize=7)
    ax.set_yticks(range(len(s0)), [f"{v:g}" for v in s0])
    ax.set_xlabel("sigma")
    ax.set_ylabel("s0")
    fig.colorbar(im, ax=ax, label="<R>")
    return _finish(fig, path)
