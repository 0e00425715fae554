"""The calibration curves: every signature against sigma, one line per s0."""

from __future__ import annotations

import numpy as np

from ..signatures_registry import ESTIMATE_SIGNATURES, SIGMA_FLOOR


def calibration_figure(table, path=None, *, signatures=ESTIMATE_SIGNATURES + ("demixing",)):
    """Grid-point means (with the single-snapshot spread as error bars) of each signature
    against sigma + 0.01 (log axis), one colour per s0. Returns the matplotlib figure."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    agg = table.aggregate.sort_values(["s0", "sigma"])
    names = [k for k in signatures if f"{k}_mean" in agg.columns]
    ncols = 3
    nrows = int(np.ceil(len(names) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.0 * nrows), squeeze=False)
    cmap = plt.get_cmap("viridis")
    s0s = np.sort(agg["s0"].unique())
    for ax, k in zip(axes.flat, names):
        for c, s0 in enumerate(s0s):
            g = agg[agg["s0"] == s0]
            ax.errorbar(g["sigma"] + SIGMA_FLOOR, g[f"{k}_mean"], yerr=g[f"{k}_std"], marker="o", ms=3, capsize=2,
                        color=cmap(c / max(len(s0s) - 1, 1)), label=f"s0 = {s0:g}")
        ax.set_xscale("log")
        ax.set_title(k, fontsize=9)
        ax.set_xlabel(f"sigma + {SIGMA_FLOOR}")
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    n = sorted(int(v) for v in table.runs["n"].unique()) if len(table.runs) else []
    fig.suptitle(f"calibration: {len(table.runs)} runs, N = {n}; bars: single-snapshot spread", fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
