"""The distributions of a measured tissue in one figure (matplotlib, no display needed)."""

from __future__ import annotations

import numpy as np


def signature_figure(orientation, facets, registry, heights, path=None, *, title: str = "", reason: str = ""):
    """Rose plot of theta against sin(theta), P(a) of heterotypic facets, P(R) and the pdf of
    heights, saved to ``path`` (PNG, PDF or SVG by its suffix) or, without a path, returned as
    a matplotlib figure. When no interface cell is left to draw, the figure says why
    (``reason``) instead of drawing empty axes."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len(orientation) == 0:
        import textwrap

        fig, ax = plt.subplots(figsize=(8, 3))
        ax.axis("off")
        text = "No interface cell to measure" + (":\n" + "\n".join(textwrap.wrap(reason, 70)) if reason else "")
        ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=11)
        if title:
            fig.suptitle(title)
        return _finish(fig, path)
    fig = plt.figure(figsize=(10, 8))
    ax = fig.add_subplot(2, 2, 1, projection="polar")
    theta = np.radians(orientation["theta_deg"].to_numpy())
    bins = np.linspace(0, np.pi / 2, 10)
    if theta.size:
        hist, _ = np.histogram(theta, bins=bins, density=True)
        ax.bar(bins[:-1], hist, width=np.diff(bins), align="edge", alpha=0.6, label="cells")
    t = np.linspace(0, np.pi / 2, 100)
    ax.plot(t, np.sin(t), "k--", lw=1, label="isotropic: sin(theta)")
    ax.set_thetamin(0)
    ax.set_thetamax(90)
    ax.set_title("long axis vs interface normal")
    ax.legend(loc="lower left", fontsize=7)
    ax = fig.add_subplot(2, 2, 2)
    a = facets["area_l0"].to_numpy()
    if a.size:
        ax.hist(a, bins=30, density=True, alpha=0.7)
    ax.set_xlabel("heterotypic facet area a / l0^2")
    ax.set_ylabel("P(a)")
    ax = fig.add_subplot(2, 2, 3)
    r = registry["registry"].to_numpy()
    if r.size:
        ax.hist(r, bins=20, range=(min(0.0, r.min()), 1.0), density=True, alpha=0.7)
    ax.set_xlabel("registry R = 1 - d / l0")
    ax.set_ylabel("P(R)")
    ax = fig.add_subplot(2, 2, 4)
    for name, grp in heights.groupby("type"):
        if len(grp) > 1:
            ax.hist(grp["height_l0"], bins=20, density=True, alpha=0.5, label=str(name))
    ax.set_xlabel("height from the local interface plane / l0")
    ax.set_ylabel("pdf")
    if len(heights):
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _finish(fig, path)


def _finish(fig, path):
    """Save and close ``fig`` when a path is given; return it otherwise."""
    if path is None:
        return fig
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=120)
    plt.close(fig)
    return None
