"""Reading a construction of the BCC toy: its scan, one-sided slopes at R = 0 and 1, minima,
ground states and one summary row, the same way for every construction (the string of
:mod:`.bcc`, the layer and block slides of :mod:`.bcc_slides`).

- :func:`construction_scan` — E(R) of one construction (dispatches on its name).
- :func:`read_construction` — the scan read into tables and a summary row.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from ._registry_scan import one_sided_slopes
from .bcc import bcc_string_scan, ground_state_registry
from .bcc_slides import CONSTRUCTIONS as SLIDES
from .bcc_slides import bcc_slide_scan

CONSTRUCTIONS = ("string",) + SLIDES
#: a local minimum at this registry or above belongs to the registered branch
REGISTERED = 0.75


def construction_scan(construction: str, sigma: float, registry, *, tension: str, relax=False,
                      **kwargs) -> pd.DataFrame:
    """E(R) of the string (:func:`.bcc.bcc_string_scan`) or of a layer / block slide
    (:func:`.bcc_slides.bcc_slide_scan`); ``kwargs`` go to the scan. The table gains a
    ``construction`` column."""
    if construction == "string":
        return bcc_string_scan(sigma, registry, tension=tension, relax=relax, **kwargs).assign(construction="string")
    if construction in SLIDES:
        return bcc_slide_scan(sigma, registry, construction=construction, tension=tension, relax=relax, **kwargs)
    raise ValueError(f"construction must be one of {', '.join(CONSTRUCTIONS)}; got {construction!r}")


def read_construction(construction: str, tension: str, relax=False, *, grid, sigmas, steps,
                      full_sigmas=(2.0, 3.0), full_grid=None) -> dict:
    """Scan one construction and read it: ground states, minima, kinks, a summary row.

    Parameters
    ----------
    construction : {"string", "layer", "block"}
    tension : str
        Which facets carry sigma (see the scans).
    relax : {False, "shape", "full"}
        Rigid, relaxed at zero tension, or relaxed with the tension on (one scan per
        ``full_sigmas`` value on ``full_grid``; no slopes read).
    grid : array_like
        Registries of the scan (in [0, 1]); the minima are found on it.
    sigmas : array_like
        Tensions at which a sigma-independent scan is read (energy per l0^2).
    steps : sequence of float
        One-sided offsets h (in R) next to R = 0 and 1 at which the slopes are read (added to
        the scan).
    full_sigmas, full_grid
        The tensions and registries of a "full" scan (default grid: 11 points).

    Returns
    -------
    dict
        ``row`` (dict): ``construction``, ``tension``, ``relax``, ``sigma_c`` (first sigma on
        the grid at which the ground-state R jumps by more than 0.25), ``cusp_onset`` (smallest
        sigma with a cusp minimum on the grid), ``registered_onset`` (smallest sigma with a
        local minimum at R >= 0.75), ``R1_minimum_from_sigma`` (sigma above which R = 1 is a
        local minimum, from the one-sided slopes at the smallest h: -shape_slope / area_slope;
        exact for a kink, where the grid only brackets it), ``n_cusp_minima``, ``n_minima``,
        ``R_ground_sigma1`` ... ``4``, ``max_force``, ``seconds``, ``area_slope_R1`` /
        ``shape_slope_R1`` (smallest h) and ``..._coarse`` (largest h). ``scan``, ``ground``,
        ``minima`` and ``kinks`` (DataFrames, the last empty for "full") carry the labels.
    """
    t0 = time.perf_counter()
    label = {"construction": construction, "tension": tension, "relax": relax or "rigid"}
    grid = np.asarray(grid, float)
    if relax == "full":
        full_grid = np.linspace(0.0, 1.0, 11) if full_grid is None else full_grid
        scan = pd.concat([construction_scan(construction, sg, full_grid, tension=tension, relax="full")
                          for sg in full_sigmas], ignore_index=True)
        ground = ground_state_registry(full_sigmas, relax="full", scan=scan)
        kinks = pd.DataFrame()
    else:
        fine = np.round(np.concatenate([[h, 1.0 - h] for h in steps]), 10)
        scan = construction_scan(construction, 0.0, np.unique(np.concatenate([grid, fine])), tension=tension,
                                 relax=relax)
        kinks = one_sided_slopes(scan, steps)
        on_grid = scan[np.isin(np.round(scan["slide"], 10), np.round(grid, 10))]
        ground = ground_state_registry(sigmas, relax=relax, scan=on_grid)
    mins = ground.attrs["minima"]
    at = ground.set_index("sigma")["registry"]
    registered = mins.loc[mins["registry"] >= REGISTERED, "sigma"]
    row = {**label, "sigma_c": ground.attrs["sigma_c"], "cusp_onset": ground.attrs["cusp_onset"],
           "registered_onset": float(registered.min()) if len(registered) else np.nan,
           "n_cusp_minima": int((mins["kind"] == "cusp").sum()), "n_minima": len(mins),
           **{f"R_ground_sigma{sg:g}": float(at.get(sg, np.nan)) for sg in (1.0, 2.0, 3.0, 4.0)},
           "max_force": float(scan["max_force"].max()) if "max_force" in scan else np.nan}
    if len(kinks):
        k1 = kinks[kinks["end"] == 1.0].sort_values("h")
        area, shape = float(k1["area_slope"].iloc[0]), float(k1["shape_slope"].iloc[0])
        row.update(area_slope_R1=area, shape_slope_R1=shape,
                   area_slope_R1_coarse=float(k1["area_slope"].iloc[-1]),
                   shape_slope_R1_coarse=float(k1["shape_slope"].iloc[-1]),
                   R1_minimum_from_sigma=-shape / area if area > 0 else np.nan)
    row["seconds"] = time.perf_counter() - t0
    return {"row": row, "scan": scan.assign(**label), "ground": ground.assign(**label),
            "minima": mins.assign(**label), "kinks": kinks.assign(**label) if len(kinks) else kinks}
