"""``estimate(tissue)``: the heterotypic interfacial tension of a tissue, with its uncertainty."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
from scipy.stats import chi2 as chi2_dist

from ..calibrate.label_path import (COARSE_VOXELS_PER_L0, MAX_VOXELS_PER_L0, Resolution, is_cached,
                                    label_path_table, orientation_weights)
from ..calibrate.no_tension import no_tension_readings
from ..calibrate.table import CalibrationTable, default_table_path
from ..measure.bootstrap import signature_samples
from ..measure.model_free import model_free_readings
from ..measure.signatures import A_MIN, exclusions, interface_cells, interface_normals
from ..measure.summary import summary
from ..signatures_registry import ESTIMATE_SIGNATURES, from_u
from .model import CalibrationModel
from .posterior import DETECTION_DCHI2, log_likelihood, signature_variance, summarize_1d
from .result import EstimateResult, TooFewCells
from .systematics import activity_covariance, label_systematics

#: fewer interface cells than this give no estimate (the bootstrap and the rescaled
#: calibration spread are meaningless on a handful of cells)
MIN_INTERFACE_CELLS = 20
#: below this many interface cells the estimate carries a warning
FEW_INTERFACE_CELLS = 60
#: departure from the no-tension calibration (in standard deviations) above which a signature
#: is said to respond, as tension would move it or against
RESPONSE_Z = 2.0
#: a model-free reading shows a tense interface when its 95 % interval lies above the largest value
#: of the calibration's untensed tissues by this many of their standard deviations
TENSE_MARGIN_SD = 3.0


def load_calibration(calibration=None, names=ESTIMATE_SIGNATURES) -> CalibrationTable:
    """The calibration table at ``calibration`` (a directory), the shipped one by default."""
    if isinstance(calibration, CalibrationTable):
        return calibration
    path = default_table_path() if calibration is None else calibration
    return CalibrationTable.load(path, require=names)


def estimate(tissue, *, calibration=None, s0: float | None = None, signatures=ESTIMATE_SIGNATURES,
             n_boot: int = 1000, seed: int = 0, systematics: dict | None = None, activity: str = "unknown",
             label_calibration: str = "matched", scheduler=None, progress: bool = True) -> EstimateResult:
    """Estimate sigma (and s0) of a tissue by inverting the calibration curves.

    A tissue measured on a label volume is compared with the calibration seen through the
    same measurement: the calibration's snapshots rasterised at the tissue's own resolution
    (voxels per l0 and z anisotropy, from ``tissue.spacing`` and ``tissue.l0``), smoothed as
    the tissue was, and measured by the same code (:mod:`hitgeom.calibrate.label_path`; cached
    per resolution, computed on Dask the first time). A resolution too coarse to resolve cells
    is refused; one too coarse to resolve facets of ``A_MIN l0^2`` leaves the facet signatures
    out, with a warning, and so do rough boundaries (quality control) for the fraction of
    facets below ``A_MIN``.

    Parameters
    ----------
    tissue : Tissue
        From any source (:mod:`hitgeom.measure`); every signature is dimensionless or in units
        of its l0, so the unit of its lengths does not matter.
    calibration : path or CalibrationTable, optional
        Default: the table shipped with hitgeom.
    s0 : float, optional
        The preferred shape index if known; otherwise it is estimated from the data (the bulk
        shape index constrains it).
    signatures : sequence of str
        Signatures combined (default ``ESTIMATE_SIGNATURES``).
    n_boot : int
        Bootstrap resamples for the sampling covariance.
    seed : int
    systematics : dict, optional
        Extra systematic standard deviation per signature (same units as the signature), added
        in quadrature.
    activity : {"unknown", "table"}
        "unknown" (default): the tissue's activity (self-propulsion, polarity persistence) may
        differ from the calibration's, and the covariance of what that does to the signatures,
        measured with activity variants (:func:`~.systematics.activity_covariance`), is added to
        the error budget. "table": the tissue moves as the calibrated model does (a simulated
        tissue at the table's activity, for instance); no activity term.
    label_calibration : {"matched", "exact"}
        For a tissue from a label volume: "matched" (default) compares it with the calibration
        measured through the label path at its resolution; "exact" with the exact calibration,
        adding the bundled voxelisation error (measured at 12 voxels per l0) in quadrature.
    scheduler : str or distributed.Client, optional
        Dask scheduler for a matched calibration not yet cached (default: a local cluster).
    progress : bool
        Progress bar while a matched calibration is computed.

    Returns
    -------
    EstimateResult
        ``.sigma`` (map, median, ci68, ci95, upper95, lower95, below_detection, upper_open,
        above_range), ``.s0``,
        ``.per_signature``, ``.consistency``, ``.warnings``; ``.to_dict()`` for JSON.

    Raises
    ------
    ValueError
        A tissue with too few interface cells, a table that is incomplete or lacks a signature.
    """
    names = tuple(signatures)
    if activity not in ("unknown", "table"):
        raise ValueError(f"activity must be 'unknown' or 'table'; got {activity!r}")
    if label_calibration not in ("matched", "exact"):
        raise ValueError(f"label_calibration must be 'matched' or 'exact'; got {label_calibration!r}")
    quality = tissue.measurement.get("quality")
    warnings = list(quality["warnings"]) if quality else []
    resolution = None
    if tissue.source == "labels" and tissue.spacing is not None:
        resolution = Resolution.of(tissue)
        resolution.rounded().check()  # the resolution the calibration is seen at
        if resolution.coarse:
            warnings.append(f"the stack resolves a cell with {resolution.voxels_per_l0:.1f} voxels in x/y and "
                            f"{resolution.voxels_per_l0_z:.1f} in z per cell length: cell shapes are coarse and the "
                            f"interval is wide (at least {COARSE_VOXELS_PER_L0:g} along every axis for a precise "
                            "estimate)")
        unresolved = _unresolved_facets(tissue, names)
        if unresolved:
            warnings.append(f"a voxel face ({_largest_face_l0sq(tissue):.3f} l0^2) is larger than the facet detection "
                            f"threshold ({A_MIN:g} l0^2): {', '.join(unresolved)} cannot be measured at this "
                            "resolution and are left out")
            names = tuple(k for k in names if k not in unresolved)
        if quality and quality.get("rough") and "facet_fraction_below_min" in names:
            warnings.append(f"label boundaries are rough (roughness {quality['roughness']:.2f}): boundary noise makes "
                            "small spurious contacts between cells, so facet_fraction_below_min cannot be measured "
                            "and is left out")
            names = tuple(k for k in names if k != "facet_fraction_below_min")
    values, boots, counts = signature_samples(tissue, names=names, n_boot=n_boot, seed=seed)
    n_int = counts["n_interface_cells"]
    if n_int < MIN_INTERFACE_CELLS:
        raise TooFewCells(f"too few interface cells for an estimate ({MIN_INTERFACE_CELLS} needed): "
                          f"{exclusions(tissue)['reason']}; image a larger part of the interface",
                          n_interface_cells=n_int, needed=MIN_INTERFACE_CELLS, exclusions=exclusions(tissue),
                          model_free=_model_free(tissue, n_boot, seed))
    if resolution is not None and label_calibration == "matched":
        _refuse_too_fine(resolution, load_calibration(calibration))
    missing = [k for k in names if not np.isfinite(values[k])]
    if missing:
        if {"s_boundary", "s_bulk"} & set(missing) and tissue.cells.get("flag_merged", pd.Series(False)).any():
            warnings.append("the segmentation has merged cells (quality control): the contacts of their neighbours "
                            "are not planar and their shape indices read low, so cells next to merged labels are "
                            "left out of the shape index")
        if "s_bulk" in missing and s0 is None:
            warnings.append("no bulk cells: s0 is constrained only by the interface signatures")
        warnings.append(f"not measurable on this tissue, left out: {', '.join(missing)}")
        names = tuple(k for k in names if k not in missing)
        values, boots = values[list(names)], boots[list(names)]
    table = load_calibration(calibration, names)
    table_dir = table.path  # the table's own directory (its untensed readings), before any label-path view
    if resolution is not None and label_calibration == "matched":
        if table.path is None:
            raise ValueError("a label-volume tissue is compared with the calibration measured at its resolution, "
                             "which needs the table's directory: pass calibration as a path")
        rounded = resolution.rounded()
        table = label_path_table(table, table.path, rounded, weights=orientation_weights(interface_normal_vectors(tissue),
                                                                                      rounded),
                                 scheduler=scheduler, progress=progress)
    elif resolution is not None and systematics is None:
        if resolution.smoothing:
            raise ValueError("label_calibration='exact' adds voxelisation errors measured on unsmoothed labels: "
                             "measure the stack with smoothing=0 (--smoothing 0), or use the matched calibration")
        systematics = label_systematics(tissue.spacing)
    model = CalibrationModel.from_table(table, names)
    cov = np.cov(boots.to_numpy(float).T).reshape(len(names), len(names))
    syst = None if systematics is None else [float(systematics.get(k, 0.0)) for k in names]
    shared = activity_covariance(names, model.u) if activity == "unknown" else None
    result = infer(model, values.to_numpy(float), cov, n_int, s0=s0, systematics=syst, warnings=warnings,
                   counts=counts, activity=shared)
    model_free = _model_free(tissue, n_boot, seed)
    return dataclasses.replace(result, model_free=model_free,
                               tense_readings=_tense_readings(model_free, table_dir))


def _tense_readings(model_free, table_dir) -> tuple:
    """The model-free readings whose 95 % interval lies beyond every untensed tissue of the
    calibration, on the side tension moves them to (beyond their extreme value by
    :data:`TENSE_MARGIN_SD` of their spread), with what those tissues read: (reading, value,
    interval bound, untensed extreme) tuples."""
    if model_free is None or table_dir is None:
        return ()
    try:
        ref = no_tension_readings(table_dir)
    except ValueError:
        return ()
    out = []
    for r in model_free.itertuples():
        lim = ref.get(r.reading)
        if not lim:
            continue
        if r.with_tension == "falls":
            bound, edge = r.ci_high, lim["min"] - TENSE_MARGIN_SD * lim["sd"]
            tense = np.isfinite(bound) and bound < edge
        else:
            bound, edge = r.ci_low, lim["max"] + TENSE_MARGIN_SD * lim["sd"]
            tense = np.isfinite(bound) and bound > edge
        if tense:
            out.append((r.reading, float(r.value), float(bound), float(lim["min" if r.with_tension == "falls" else "max"])))
    return tuple(out)


def _model_free(tissue, n_boot: int, seed: int):
    """The tissue's model-free readings, or None where it has no interface to read."""
    try:
        return model_free_readings(summary(tissue, n_boot=n_boot, seed=seed))
    except ValueError:
        return None


FACET_SIGNATURES = ("facet_fraction_below_min", "facet_mean_observable_area_l0")


def _refuse_too_fine(resolution, table) -> None:
    """A stack far finer than a cell needs, whose calibration is not computed yet, is refused with
    the downsampling that brings it to ~12 voxels per l0 (its calibration would take hours)."""
    rounded = resolution.rounded()
    if rounded.voxels_per_l0 <= MAX_VOXELS_PER_L0 or table.path is None or is_cached(table, table.path, rounded):
        return
    k = int(np.ceil(resolution.voxels_per_l0 / 12.0))
    kz = max(1, int(np.ceil(resolution.voxels_per_l0_z / 12.0)))
    raise ValueError(
        f"the stack resolves a cell with {resolution.voxels_per_l0:.0f} voxels per l0 in x/y, finer than a cell's "
        f"shape needs (its calibration would take hours): measure it downsampled, downsample=({kz}, {k}, {k}) "
        f"(--downsample {kz} {k} {k})")


def _largest_face_l0sq(tissue) -> float:
    dz, dy, dx = (float(v) for v in tissue.spacing)
    return max(dy * dx, dz * dx, dz * dy) / tissue.l0**2


def _unresolved_facets(tissue, names) -> list:
    """The facet signatures a stack cannot measure: its largest voxel face exceeds A_MIN l0^2."""
    if _largest_face_l0sq(tissue) <= A_MIN:
        return []
    return [k for k in names if k in FACET_SIGNATURES]


def interface_normal_vectors(tissue) -> np.ndarray:
    """(M, 3) local interface normals of the tissue's interface cells (NaN-free)."""
    nrm = interface_normals(tissue)[["nx", "ny", "nz"]].to_numpy(float)
    sel = interface_cells(tissue)["interface"].to_numpy() & np.isfinite(nrm).all(axis=1)
    return nrm[sel]


def infer(model: CalibrationModel, values, cov, n_interface, *, s0=None, systematics=None, warnings=None,
          counts=None, activity=None) -> EstimateResult:
    """The posterior of (s0, sigma) for measured signature ``values`` with sampling covariance
    ``cov`` on ``n_interface`` interface cells (the core of :func:`estimate`); ``activity`` is the
    activity systematic's covariance along ``model.u`` (len(u), K, K), or None."""
    warnings = list(warnings or [])
    names = model.names
    if s0 is not None and not (model.s0[0] - 1e-9 <= s0 <= model.s0[-1] + 1e-9):
        raise ValueError(f"s0 = {s0} lies outside the calibrated range {model.s0[0]:g}-{model.s0[-1]:g}")
    bad = [n for k, n in enumerate(names) if not np.isfinite(values[k]) or not np.isfinite(model.mean[..., k]).all()]
    if bad:
        raise ValueError(f"{', '.join(bad)} cannot be compared with the calibration (not a finite number in the tissue "
                         "or in the calibration at this resolution): leave them out with signatures=")
    logl, chi2 = log_likelihood(model, values, cov, n_interface, systematics=systematics, s0=s0, shared=activity)
    if not np.isfinite(logl).all():
        raise ValueError("the likelihood is not finite everywhere on the calibration grid (a degenerate covariance): "
                         "check the tissue's signatures and their bootstrap spread")
    s0_axis = model.s0 if s0 is None else np.array([float(s0)])
    # consistency of the signatures at the best point, and the scale factor of their errors
    i, j = np.unravel_index(np.argmax(logl), logl.shape)
    dof = max(len(names) - (1 if s0 is not None else 2), 1)
    chi2_min = float(chi2[i, j])
    p_value = float(chi2_dist.sf(chi2_min, dof))
    scale = max(1.0, chi2_min / dof)
    if scale > 1.0:
        logl, chi2 = log_likelihood(model, values, cov, n_interface, systematics=systematics, s0=s0, scale=scale,
                                    shared=activity)
        i, j = np.unravel_index(np.argmax(logl), logl.shape)
    # marginals (flat priors in s0 and u)
    m = logl.max()
    post = np.exp(logl - m)
    lu = np.log(np.maximum(post.sum(axis=0), 1e-300))
    sigma, p_u = summarize_1d(model.u, lu, from_u)
    if s0 is None:
        s0_res, p_s0 = summarize_1d(model.s0, np.log(np.maximum(post.sum(axis=1), 1e-300)), lambda x: x)
        s0_res["given"] = False
    else:
        s0_res = {"map": float(s0), "median": float(s0), "ci68": [float(s0)] * 2, "ci95": [float(s0)] * 2,
                  "given": True}
        p_s0 = np.ones(1)
    s0_res.pop("upper95", None)
    s0_res.pop("lower95", None)
    # detection: is the best sigma = 0 fit acceptable?
    d2 = float(2.0 * (m - logl[:, 0].max()))
    # ... or is the whole 95 % range below the smallest tension the table resolves?
    positive = model.table.sigma_grid[model.table.sigma_grid > 0]
    floor = float(positive.min()) if len(positive) else 0.0
    below = d2 < DETECTION_DCHI2 or sigma["upper95"] < floor
    sigma["below_detection"] = bool(below)
    sigma["delta_chi2_sigma0"] = d2
    # the other end: does the table's largest tension fit as well as the best? Then the upper end
    # of the interval is the table's, not the data's; where the fit still improves at the edge,
    # the tissue reads at or above the calibrated range
    d2_top = float(2.0 * (m - logl[:, -1].max()))
    sigma["delta_chi2_top"] = d2_top
    sigma["upper_open"] = bool(d2_top < DETECTION_DCHI2)
    sigma["above_range"] = bool(sigma["upper_open"] and not below and int(np.argmax(lu)) == len(model.u) - 1)
    consistency = {"chi2": chi2_min, "dof": int(dof), "p_value": p_value, "consistent": bool(p_value >= 0.01),
                   "error_scale_factor": float(np.sqrt(scale))}
    if p_value < 0.01:
        warnings.append(f"the signatures disagree with each other at the best fit (chi2 = {chi2_min:.1f} for "
                        f"{dof} dof, p = {p_value:.1e}): the tissue is unlike the calibrated model in some "
                        f"respect; errors scaled by {np.sqrt(scale):.2f}; compare the per-signature estimates")
    # one signature at a time (with s_bulk for s0 when s0 is estimated)
    rows = []
    sd_all = np.sqrt(np.diag(cov))
    at_map = model.at_s0(s0_axis[i])[0][0, j]
    # each signature's departure from no tension at the best s0, and how the model's tension would
    # move it: a value some tension of the table gives, one beyond every tension, or one on the side
    # no tension moves it to
    mean_s0 = model.at_s0(s0_axis[i])[0][0]
    var0 = signature_variance(model, np.diag(cov).copy(), n_interface, systematics=systematics, s0=s0_axis[i],
                              shared=None if activity is None else activity[0])[0, 0]
    no_tension, lo_curve, hi_curve = mean_s0[0], mean_s0.min(axis=0), mean_s0.max(axis=0)
    for k, name in enumerate(names):
        tol = RESPONSE_Z * np.sqrt(var0[k])
        z = float((values[k] - no_tension[k]) / np.sqrt(var0[k]))
        extreme = hi_curve[k] if z > 0 else lo_curve[k]
        if abs(z) < RESPONSE_Z:
            response = "none"
        elif (extreme - no_tension[k]) * np.sign(z) <= 0.1 * tol:  # no tension moves it this way
            response = "against_tension"
        else:
            response = "as_tension" if lo_curve[k] - tol <= values[k] <= hi_curve[k] + tol else "beyond_model"
        row = {"signature": name, "value": float(values[k]), "sd": float(sd_all[k]),
               "calibrated_at_map": float(at_map[k]), "calibrated_no_tension": float(no_tension[k]),
               "departure_z": z, "response": response}
        if name == "s_bulk" and "s_bulk" in names and s0 is None:
            row.update({"sigma_median": float("nan"), "sigma_ci68_low": float("nan"), "sigma_ci68_high": float("nan")})
            rows.append(row)
            continue
        keep = [k] + ([names.index("s_bulk")] if (s0 is None and "s_bulk" in names and name != "s_bulk") else [])
        sub = _submodel(model, keep)
        sl, _ = log_likelihood(sub, values[keep], cov[np.ix_(keep, keep)], n_interface,
                               systematics=None if systematics is None else np.asarray(systematics)[keep], s0=s0,
                               scale=scale, shared=None if activity is None else activity[:, keep][:, :, keep])
        spost = np.exp(sl - sl.max()).sum(axis=0)
        r1, _ = summarize_1d(model.u, np.log(np.maximum(spost, 1e-300)), from_u)
        row.update({"sigma_median": r1["median"], "sigma_ci68_low": r1["ci68"][0], "sigma_ci68_high": r1["ci68"][1]})
        rows.append(row)
    per = pd.DataFrame(rows)
    # outside the table?
    if "s_bulk" in names and s0 is None:
        k = names.index("s_bulk")
        lo = float((model.mean[..., k] - 3 * model.std[..., k]).min())
        hi = float((model.mean[..., k] + 3 * model.std[..., k]).max())
        if not lo <= values[k] <= hi:
            warnings.append(f"s_bulk = {values[k]:.3f} lies outside what any calibrated s0 gives "
                            f"({lo:.3f}-{hi:.3f}): the tissue's bulk is unlike the model's; sigma and s0 are "
                            "extrapolations")
    edge = max(1, len(model.u) // 50)
    if p_u[-edge:].sum() / max(p_u.sum(), 1e-300) > 0.05:
        warnings.append(f"the posterior piles up at the table's largest tension (sigma = {model.sigma[-1]:g}): "
                        "sigma may be larger than the table covers")
    if s0 is None and len(model.s0) > 1:
        e = max(1, len(model.s0) // 20)
        frac_lo, frac_hi = p_s0[:e].sum() / p_s0.sum(), p_s0[-e:].sum() / p_s0.sum()
        if max(frac_lo, frac_hi) > 0.2:
            side = model.s0[0] if frac_lo > frac_hi else model.s0[-1]
            warnings.append(f"the s0 posterior piles up at the table's edge (s0 = {side:g}): s0 may lie outside "
                            "the calibrated range")
    if n_interface < FEW_INTERFACE_CELLS:
        warnings.append(f"only {n_interface} interface cells: the interval is wide and rests on a small sample")
    meta = model.table.meta
    planned = None
    if meta.get("campaign"):
        c = meta["campaign"]["campaign"]
        planned = len(c["s0"]) * len(c["sigma"]) * c["replicates"]
        points = len(model.table.aggregate)
        if points < len(c["s0"]) * len(c["sigma"]):
            warnings.append(f"the calibration table is partial ({points} of {len(c['s0']) * len(c['sigma'])} "
                            "grid points have runs)")
    if model.between_ratio is None:
        warnings.append("the calibration table has no grid point with replicate runs: the interval leaves out "
                        "how much independent tissues at the same tension differ and is too narrow")
    if model.dropped_s0:
        warnings.append(f"s0 rows {', '.join(f'{v:g}' for v in model.dropped_s0)} of the table are incomplete and "
                        f"left out: s0 is estimated within {model.s0[0]:g}-{model.s0[-1]:g}")
    if model.filled_points:
        points = "; ".join(f"{k} at s0 = {a:g}, sigma = {b:g}" for k, a, b in model.filled_points)
        warnings.append(f"the calibration table has no settled value of {points} (every run there still drifted): "
                        "interpolated from the neighbouring grid points, with the interpolation error added")
    return EstimateResult(
        sigma=sigma, s0=s0_res, per_signature=per, consistency=consistency, warnings=warnings,
        n_interface_cells=int(n_interface), counts=counts or {"n_interface_cells": int(n_interface)},
        signatures=names, values=np.asarray(values, float), covariance=np.asarray(cov, float),
        u=model.u, sigma_grid=model.sigma, s0_grid=s0_axis, log_posterior=logl - m, posterior_u=p_u,
        calibration={"format": meta.get("format"), "created_with": meta.get("created_with"),
                     "n_runs": meta.get("n_runs"), "planned_runs": planned,
                     "replicated_points": int(model.replicated_points),
                     "filled_points": [{"signature": k, "s0": a, "sigma": b} for k, a, b in model.filled_points],
                     "s0_range": [float(model.s0[0]), float(model.s0[-1])],
                     "sigma_range": [float(model.sigma[0]), float(model.sigma[-1])],
                     "label_path": meta.get("label_path")},
        model=model, systematics=None if systematics is None else np.asarray(systematics, float),
        activity_covariance=activity)


def _submodel(model: CalibrationModel, keep) -> CalibrationModel:
    return CalibrationModel(names=tuple(model.names[k] for k in keep), s0=model.s0, u=model.u,
                            mean=model.mean[..., keep], std=model.std[..., keep], sem=model.sem[..., keep],
                            n_cal=model.n_cal, table=model.table, dropped_s0=model.dropped_s0,
                            interp_sd=None if model.interp_sd is None else model.interp_sd[keep],
                            between_ratio=None if model.between_ratio is None else model.between_ratio[keep],
                            replicated_points=model.replicated_points,
                            filled_points=tuple(p for p in model.filled_points if p[0] in {model.names[k] for k in keep}))
