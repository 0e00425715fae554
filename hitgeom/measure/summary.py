"""Scalar signatures with bootstrap confidence intervals."""

from __future__ import annotations

import numpy as np

from . import flat_bilayer as flat
from . import signatures as sig
from .bootstrap import representative
from .tissue import Tissue


def _bootstrap(values, stat, n_boot, rng, level):
    """Statistic, percentile CI and sample size; values is an array or a tuple of arrays
    resampled together (same rows)."""
    cols = values if isinstance(values, tuple) else (values,)
    n = len(cols[0])
    if n == 0:
        return {"value": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"), "n": 0}
    value = float(stat(*cols))
    if n < 2 or n_boot <= 0:
        return {"value": value, "ci_low": float("nan"), "ci_high": float("nan"), "n": int(n)}
    idx = rng.integers(0, n, size=(n_boot, n))
    boots = np.array([stat(*(c[row] for c in cols)) for row in idx], dtype=float)
    if np.isnan(boots).all():
        return {"value": value, "ci_low": float("nan"), "ci_high": float("nan"), "n": int(n)}
    lo, hi = np.nanpercentile(boots, [50 * (1 - level), 50 * (1 + level)])
    return {"value": value, "ci_low": float(lo), "ci_high": float(hi), "n": int(n)}


def _bootstrap_difference(x, y, n_boot, rng, level):
    """mean(x) - mean(y) of two independent samples, each resampled on its own."""
    if len(x) == 0 or len(y) == 0:
        return {"value": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"), "n": int(min(len(x), len(y)))}
    value = float(np.mean(x) - np.mean(y))
    if min(len(x), len(y)) < 2 or n_boot <= 0:
        return {"value": value, "ci_low": float("nan"), "ci_high": float("nan"), "n": int(len(x))}
    bx = x[rng.integers(0, len(x), size=(n_boot, len(x)))].mean(axis=1)
    by = y[rng.integers(0, len(y), size=(n_boot, len(y)))].mean(axis=1)
    lo, hi = np.percentile(bx - by, [50 * (1 - level), 50 * (1 + level)])
    return {"value": value, "ci_low": float(lo), "ci_high": float(hi), "n": int(len(x))}


def _reliable_shape(s, group):
    """Shape indices of the cells of ``group`` with a reliable surface, or none when they are
    too few to stand for the group (as :func:`~.bootstrap.signature_samples` decides)."""
    ok = s["surface_reliable"].to_numpy()[s[group].to_numpy()]
    values = s["shape_index"].to_numpy()[s[group].to_numpy()]
    return values[ok] if representative(ok) else values[:0]


def summary(tissue: Tissue, *, n_boot: int = 1000, seed: int = 0, level: float = 0.95,
            a_min: float = sig.A_MIN, radius: float = sig.NORMAL_RADIUS) -> dict:
    """Every scalar signature of a tissue with a bootstrap confidence interval.

    Cell-based signatures are resampled over interface (or bulk) cells, facet-based ones over
    heterotypic facets. Each entry is ``{"value", "ci_low", "ci_high", "n"}`` with ``n`` the
    number of cells or facets it rests on. ``delta_z_paper`` and ``registry_paper`` (the paper's
    definitions, :mod:`.flat_bilayer`) are measured on a flat periodic bilayer normal to z only;
    on any other tissue they are NaN with n = 0, and ``_meta["paper_definitions"]`` says why.

    Raises
    ------
    ValueError
        If the tissue has no heterotypic contact at all. (When every interface cell is flagged,
        the values are NaN with n = 0 and ``_meta["warnings"]`` says why.)
    """
    het, _, _, _ = sig._heterotypic(tissue)
    if not het.any():
        raise ValueError(
            f"no heterotypic contact between {tissue.types[0]} and {tissue.types[1]} cells: there is "
            "no interface to measure (check the type map)"
        )
    normals = sig.interface_normals(tissue, radius=radius)
    flags = sig.interface_cells(tissue)
    quality = tissue.measurement.get("quality")
    warnings = list(quality["warnings"]) if quality else []
    if not flags["interface"].any():
        warnings.append(f"no interface cell to measure: {sig.exclusions(tissue)['reason']}; cells cut by the "
                        "image border or touching background are left out (image a larger, confluent region)")
    rng = np.random.default_rng(seed)
    s = sig.shape_index(tissue)
    o = sig.orientation(tissue, normals=normals)
    f = sig.heterotypic_facets(tissue, a_min=a_min)
    r = sig.registry(tissue, normals=normals)
    h = sig.heights(tissue, normals=normals)
    dp = sig.demixing(tissue)
    fl = sig.interface_flatness(tissue, normals=normals)
    types = tissue.types

    def spread(hv, tv):
        return sig.height_spread(hv, tv, types)

    def mean_obs(a, obs):
        return float(np.mean(a[obs])) if obs.any() else float("nan")

    res = {
        "s_boundary": _bootstrap(_reliable_shape(s, "interface"), np.mean, n_boot, rng, level),
        "s_bulk": _bootstrap(_reliable_shape(s, "bulk"), np.mean, n_boot, rng, level),
        "nematic_order": _bootstrap(o["nematic"].to_numpy(), np.mean, n_boot, rng, level),
        "mean_theta_deg": _bootstrap(o["theta_deg"].to_numpy(), np.mean, n_boot, rng, level),
        "elongation": _bootstrap(o["elongation"].to_numpy(), np.mean, n_boot, rng, level),
        "registry": _bootstrap(r["registry"].to_numpy(), np.mean, n_boot, rng, level),
        "delta_z": _bootstrap((h["height_l0"].to_numpy(), h["type"].astype(str).to_numpy()), spread, n_boot, rng, level),
        "facet_fraction_below_min": _bootstrap((~f["observable"].to_numpy()).astype(float), np.mean, n_boot, rng, level),
        "facet_mean_observable_area_l0": _bootstrap((f["area_l0"].to_numpy(), f["observable"].to_numpy()),
                                                    mean_obs, n_boot, rng, level),
        "facet_bimodality": _bootstrap(f["area_l0"].to_numpy(), sig.bimodality, n_boot, rng, level),
        "demixing": _bootstrap(dp["demixing"].to_numpy()[~dp["excluded"].to_numpy()], np.mean, n_boot, rng, level),
        "interface_flatness": _bootstrap((fl["projected_area"].to_numpy(), fl["area"].to_numpy()),
                                         lambda p, a: p.sum() / a.sum(), n_boot, rng, level),
        "shape_index_excess": _bootstrap_difference(_reliable_shape(s, "interface"), _reliable_shape(s, "bulk"),
                                                    n_boot, rng, level),
    }
    try:  # the paper's definitions, against the global planes z = const of a flat periodic bilayer
        planes = flat.bilayer_normals(tissue, local=normals)
        hp = sig.heights(tissue, normals=planes)
        rp = sig.registry(tissue, normals=planes)
        flat_bilayer = "measured against the planes z = const"
    except flat.NotFlatBilayer as err:
        hp, rp, flat_bilayer = h.iloc[:0], r.iloc[:0], f"not measured: {err}"
    res["delta_z_paper"] = _bootstrap((hp["height_l0"].to_numpy(), hp["type"].astype(str).to_numpy()), spread,
                                      n_boot, rng, level)
    res["registry_paper"] = _bootstrap(rp["registry"].to_numpy(), np.mean, n_boot, rng, level)
    res["_meta"] = {"types": list(types), "unit": tissue.unit, "l0": tissue.l0, "a_min_l0sq": a_min,
                    "normal_radius_l0": radius, "confidence_level": level, "n_boot": n_boot,
                    "n_cells": int(len(tissue.cells)), "n_interface_cells": int(flags["interface"].sum()),
                    "n_bulk_cells": int(flags["bulk"].sum()), "n_excluded_cells": int(flags["excluded"].sum()),
                    "exclusions": sig.exclusions(tissue), "source": tissue.source,
                    "measurement": {k: v for k, v in tissue.measurement.items() if k != "quality"},
                    "quality": quality, "warnings": warnings,
                    "paper_definitions": flat_bilayer}
    return res
