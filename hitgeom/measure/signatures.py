"""The geometric signatures of heterotypic interfacial tension (the paper's, defined in docs/measure.md).

Every function takes a :class:`~hitgeom.measure.Tissue` first and its options as keywords, and
returns a tidy pandas table (one row per cell or per facet); :func:`summary` turns them into
the scalar signatures with bootstrap confidence intervals.

Lengths are in the tissue's unit; ``l0`` is the characteristic cell length (mean volume)^(1/3).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..geometry.neighbours import demixing_of_pairs
from .tissue import Tissue

#: default detection threshold for heterotypic facet areas, in units of l0^2 (the paper leaves
#: it open; 0.05 l0^2 is ~7 voxel faces at 12 voxels per cell length)
A_MIN = 0.05
#: default radius of the neighbourhood whose heterotypic facets give the local interface normal,
#: in units of l0 (about two cells, so that curved interfaces are followed)
NORMAL_RADIUS = 2.0


def _heterotypic(tissue: Tissue):
    """Facet mask of heterotypic facets and the orientation sign that makes their normals point
    from types[0] to types[1]."""
    codes = tissue.type_codes
    fi, fj = tissue.facet_index
    het = (codes[fi] >= 0) & (codes[fj] >= 0) & (codes[fi] != codes[fj])
    sign = np.where(codes[fi] == 0, 1.0, -1.0)
    return het, sign, fi, fj


def _excluded(tissue: Tissue) -> np.ndarray:
    c = tissue.cells
    out = c["cut"].to_numpy(bool) | c["background"].to_numpy(bool)
    if "flagged" in c.columns:
        out |= c["flagged"].to_numpy(bool)
    return out


def interface_cells(tissue: Tissue) -> pd.DataFrame:
    """Per cell: ``interface`` (has a heterotypic facet), ``bulk`` (has none) and ``excluded``
    (cut by the image border, touching background or flagged by the segmentation's quality
    control: in neither group)."""
    het, _, fi, fj = _heterotypic(tissue)
    n = len(tissue.cells)
    has = np.zeros(n, dtype=bool)
    has[fi[het]] = True
    has[fj[het]] = True
    excluded = _excluded(tissue)
    return pd.DataFrame({
        "label": tissue.cells["label"].to_numpy(), "type": tissue.cells["type"].to_numpy(),
        "interface": has & ~excluded, "bulk": ~has & ~excluded, "excluded": excluded,
    })


def exclusions(tissue: Tissue) -> dict:
    """How many cells are left out of the statistics, and why, with one sentence (``reason``)
    that says so: ``n_cells``, ``cut`` (touch the image border), ``background`` (touch
    background), ``flagged`` (by quality control), ``kept`` and ``interface`` (kept cells with
    a heterotypic facet)."""
    c = tissue.cells
    cut, bg = c["cut"].to_numpy(bool), c["background"].to_numpy(bool)
    flagged = c["flagged"].to_numpy(bool) if "flagged" in c.columns else np.zeros(len(c), bool)
    flags = interface_cells(tissue)
    out = {"n_cells": int(len(c)), "cut": int(cut.sum()), "background": int(bg.sum()),
           "flagged": int(flagged.sum()), "kept": int((~flags["excluded"]).sum()),
           "interface": int(flags["interface"].sum())}
    parts = [f"{out['cut']} touch the image border" if out["cut"] else "",
             f"{out['background']} touch background" if out["background"] else "",
             f"{out['flagged']} are flagged by quality control" if out["flagged"] else ""]
    why = ", ".join(p for p in parts if p)
    out["reason"] = (f"{out['kept']} of {out['n_cells']} cells are whole and unflagged"
                     + (f" ({why})" if why else "") + f", {out['interface']} of them at the interface")
    return out


def shape_index(tissue: Tissue) -> pd.DataFrame:
    """Per cell shape index ``s = area / volume^(2/3)`` with the interface / bulk flags and
    ``surface_reliable``: False for a cell that touches a label flagged as merged cells, whose
    contact with it is not planar (two facets or more) and reads ~3 % small in directional face
    counts, so the cell's shape index reads low. s_boundary and s_bulk are means over the
    interface and bulk cells with a reliable surface."""
    out = interface_cells(tissue)
    out["shape_index"] = (tissue.cells["area"].to_numpy(float)
                          / tissue.cells["volume"].to_numpy(float) ** (2.0 / 3.0))
    reliable = np.ones(len(out), dtype=bool)
    if "flag_merged" in tissue.cells.columns:
        merged = tissue.cells["flag_merged"].to_numpy(bool)
        if merged.any():
            fi, fj = tissue.facet_index
            reliable[fi[merged[fj]]] = False
            reliable[fj[merged[fi]]] = False
    out["surface_reliable"] = reliable
    return out


def local_normals(tissue: Tissue, points, *, radius: float = NORMAL_RADIUS):
    """Local interface normal and plane point at arbitrary positions.

    The normal at a point is the area-weighted sum of the oriented normals (types[0] ->
    types[1]) of the heterotypic facets whose centroids lie within ``radius * l0`` of it; the
    plane point is their area-weighted centroid. Flat and curved interfaces alike.

    Parameters
    ----------
    tissue : Tissue
    points : (n, 3) array
        Positions (x, y, z) in the tissue's unit.
    radius : float
        Neighbourhood radius in units of l0.

    Returns
    -------
    normal, point : (n, 3) ndarray
        Unit normals and plane points (NaN where no heterotypic facet is near).
    count : (n,) ndarray of int
        Heterotypic facets in each neighbourhood.
    """
    from scipy.spatial import cKDTree

    het, sign, fi, _ = _heterotypic(tissue)
    points = np.asarray(points, float).reshape(-1, 3)
    f = tissue.facets[het]
    fpos = f[["x", "y", "z"]].to_numpy(float)
    fnorm = f[["nx", "ny", "nz"]].to_numpy(float) * sign[het][:, None]
    fa = f["area"].to_numpy(float)
    n = len(points)
    normal = np.zeros((n, 3))
    point = np.zeros((n, 3))
    weight = np.zeros(n)
    count = np.zeros(n, dtype=np.int64)
    r = radius * tissue.l0
    if len(fa) and n:
        if tissue.box is not None:
            box = tissue.box
            kw = {"boxsize": box}
            a, b = np.mod(points, box), np.mod(fpos, box)
            a[a >= box] = 0.0
            b[b >= box] = 0.0
        else:
            kw, a, b = {}, points, fpos
        pairs = cKDTree(a, **kw).sparse_distance_matrix(cKDTree(b, **kw), r, output_type="ndarray")
        ci, fk = pairs["i"], pairs["j"]
        np.add.at(normal, ci, fa[fk, None] * fnorm[fk])
        rel = tissue.delta(points[ci], fpos[fk])  # facet centroid relative to the point
        np.add.at(point, ci, fa[fk, None] * rel)
        np.add.at(weight, ci, fa[fk])
        np.add.at(count, ci, 1)
    norm = np.linalg.norm(normal, axis=1)
    ok = norm > 0
    nrm = np.full((n, 3), np.nan)
    nrm[ok] = normal[ok] / norm[ok, None]
    pp = np.full((n, 3), np.nan)
    pp[ok] = points[ok] + point[ok] / weight[ok, None]
    return nrm, pp, count


def interface_normals(tissue: Tissue, *, radius: float = NORMAL_RADIUS) -> pd.DataFrame:
    """Local interface normal and plane point for every cell near the interface
    (:func:`local_normals` at the cell centroids).

    Returns a table with ``label``, ``nx, ny, nz`` (NaN where no heterotypic facet is near),
    ``px, py, pz`` and ``n_facets``.
    """
    nrm, pp, count = local_normals(tissue, tissue.positions, radius=radius)
    return pd.DataFrame({
        "label": tissue.cells["label"].to_numpy(),
        "nx": nrm[:, 0], "ny": nrm[:, 1], "nz": nrm[:, 2],
        "px": pp[:, 0], "py": pp[:, 1], "pz": pp[:, 2], "n_facets": count,
    })


def _normals_array(tissue, normals):
    if normals is None:
        normals = interface_normals(tissue)
    return normals[["nx", "ny", "nz"]].to_numpy(float), normals[["px", "py", "pz"]].to_numpy(float)


def _facet_plane_normals(nrm, fi, fj):
    """The smooth interface normal at facets between cells fi and fj: the mean of the two
    cells' local normals (both oriented types[0] -> types[1]), unit length."""
    plane = nrm[fi] + nrm[fj]
    return plane / np.linalg.norm(plane, axis=1, keepdims=True)


#: the axis a cell's orientation is read along (:func:`orientation`): "long" is the
#: eigenvector of the largest eigenvalue of the second-moment tensor, i.e. the axis of the
#: *smallest* moment of inertia, the major axis of the equivalent ellipsoid (ours, and the one the
#: paper's group's code writes out as the ellipsoid's a-axis, docs/paper-comparison.md); "short"
#: the eigenvector of the smallest eigenvalue, the axis of the *largest* moment of inertia (the
#: other reading of "the major axis of its moment of inertia tensor")
ORIENTATION_AXES = ("long", "short")


def orientation(tissue: Tissue, *, normals: pd.DataFrame | None = None, axis: str = "long",
                tensors: np.ndarray | None = None) -> pd.DataFrame:
    """Long axis of every interface cell and its angle to the local interface normal.

    Parameters
    ----------
    tissue : Tissue
    normals : pandas.DataFrame, optional
        Its :func:`interface_normals`, if already computed.
    axis : {"long", "short"}
        "long" (default, the calibrated signature): the eigenvector of the largest eigenvalue
        of the cell's second-moment tensor, i.e. the axis of the smallest moment of inertia.
        "short": the eigenvector of the smallest eigenvalue, the axis of the largest moment of
        inertia; for an oblate cell the two are perpendicular (:data:`ORIENTATION_AXES`).
    tensors : (n_cells, 3, 3) float ndarray, optional
        Second-moment tensors to read the axis from, one per row of ``tissue.cells`` (length^2);
        default: the cells' gyration tensors (``tissue.gyration_tensors``, volume second moments about
        the centroid).

    Returns
    -------
    pandas.DataFrame
        Per interface cell: ``label, type``, the unit axis ``axis_x, axis_y, axis_z``,
        ``theta_deg`` in [0, 90] degrees (isotropic cells give p(theta) ~ sin(theta)),
        ``nematic`` = (3 cos^2 theta - 1) / 2, whose mean is S_n, and ``elongation`` =
        sqrt(largest / smallest eigenvalue).
    """
    if axis not in ORIENTATION_AXES:
        raise ValueError(f"axis must be one of {', '.join(map(repr, ORIENTATION_AXES))}; got {axis!r}")
    flags = interface_cells(tissue)
    sel = flags["interface"].to_numpy()
    nrm, _ = _normals_array(tissue, normals)
    g = tissue.gyration_tensors if tensors is None else np.asarray(tensors, float)
    if g.shape != (len(tissue.cells), 3, 3):
        raise ValueError(f"tensors must have shape ({len(tissue.cells)}, 3, 3), one per cell; got {g.shape}")
    w, v = np.linalg.eigh(g[sel])
    vec = v[:, :, 2] if axis == "long" else v[:, :, 0]
    c = np.abs(np.einsum("ij,ij->i", vec, nrm[sel]))
    c = np.clip(c, 0.0, 1.0)
    return pd.DataFrame({
        "label": flags["label"].to_numpy()[sel], "type": flags["type"].to_numpy()[sel],
        "axis_x": vec[:, 0], "axis_y": vec[:, 1], "axis_z": vec[:, 2],
        "theta_deg": np.degrees(np.arccos(c)), "nematic": 1.5 * c**2 - 0.5,
        "elongation": np.sqrt(w[:, 2] / np.maximum(w[:, 0], 1e-300)),
    })


def heterotypic_facets(tissue: Tissue, *, a_min: float = A_MIN) -> pd.DataFrame:
    """Per heterotypic facet: its area, its area in units of l0^2 and whether it is
    ``observable`` (area >= a_min l0^2). Facets of flagged cells are left out."""
    het, _, fi, fj = _heterotypic(tissue)
    flags = interface_cells(tissue)["excluded"].to_numpy()
    keep = het & ~flags[fi] & ~flags[fj]
    f = tissue.facets[keep]
    a = f["area"].to_numpy(float)
    l0 = tissue.l0
    return pd.DataFrame({"i": f["i"].to_numpy(), "j": f["j"].to_numpy(), "area": a,
                         "area_l0": a / l0**2, "observable": a / l0**2 >= a_min})


def interface_flatness(tissue: Tissue, *, normals: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per heterotypic facet: its area and the area of its projection onto the smooth interface.

    The smooth interface at a facet is the mean of the local interface planes of its two cells
    (:func:`interface_normals`: the heterotypic facets within ``NORMAL_RADIUS`` l0 of each); the
    facet's projected area is ``area * |n_facet . n_plane|``. The interface flatness is the sum of
    the projected areas over the sum of the areas: 1 for a flat (or smoothly curved) interface,
    less where the contact between the two tissues folds and interdigitates (its inverse is the
    heterotypic contact area per unit of smooth interface area). It needs no model. Facets of
    excluded cells are left out.
    """
    het, _, fi, fj = _heterotypic(tissue)
    flags = interface_cells(tissue)["excluded"].to_numpy()
    keep = het & ~flags[fi] & ~flags[fj]
    nrm, _ = _normals_array(tissue, normals)
    plane = _facet_plane_normals(nrm, fi[keep], fj[keep])
    f = tissue.facets[keep]
    a = f["area"].to_numpy(float)
    c = np.abs(np.einsum("ij,ij->i", f[["nx", "ny", "nz"]].to_numpy(float), plane))
    return pd.DataFrame({"i": f["i"].to_numpy(), "j": f["j"].to_numpy(), "area": a,
                         "projected_area": a * np.clip(c, 0.0, 1.0)})


def bimodality(x) -> float:
    """Sarle's bimodality coefficient (skewness^2 + 1) / (excess kurtosis + 3 (n-1)^2/((n-2)(n-3)));
    above 5/9 ~ 0.555 suggests a bimodal (or strongly skewed) distribution."""
    from scipy.stats import kurtosis, skew

    x = np.asarray(x, float)
    n = len(x)
    if n < 4 or np.ptp(x) <= 1e-12 * max(1.0, float(np.abs(x).max())):
        return float("nan")  # undefined for fewer than 4 values or a constant
    g, k = skew(x, bias=False), kurtosis(x, bias=False)
    return float((g * g + 1.0) / (k + 3.0 * (n - 1) ** 2 / ((n - 2) * (n - 3))))


def registry(tissue: Tissue, *, partner: str = "largest_facet",
             normals: pd.DataFrame | None = None) -> pd.DataFrame:
    """Registry R = 1 - d / l0 across the interface.

    ``partner="largest_facet"``: one row per interface cell, its partner being the heterotypic
    neighbour with the largest shared facet. ``partner="all"``: one row per heterotypic facet.
    d is the distance between the two cell centres with the component along the local normal
    (of cell i) removed.

    The partner is chosen among all heterotypic neighbours, excluded ones (cut by the image
    border, touching background, flagged) included; a cell whose partner is excluded has no
    row: the partner's centre is not reliable, and the next-largest neighbour is not the cell's
    partner in registry (standing in, it gives R ~ 0).
    """
    if partner not in ("largest_facet", "all"):
        raise ValueError(f"partner must be 'largest_facet' or 'all'; got {partner!r}")
    het, _, fi, fj = _heterotypic(tissue)
    flags = interface_cells(tissue)
    excl = flags["excluded"].to_numpy()
    keep = het if partner == "largest_facet" else het & ~excl[fi] & ~excl[fj]
    a = tissue.facets["area"].to_numpy(float)[keep]
    ii, jj = fi[keep], fj[keep]
    if partner == "largest_facet":
        # both orientations: each cell picks among all its heterotypic facets
        cell = np.concatenate([ii, jj])
        other = np.concatenate([jj, ii])
        area = np.concatenate([a, a])
        order = np.lexsort((-area, cell))
        first = np.ones(len(order), dtype=bool)
        first[1:] = cell[order][1:] != cell[order][:-1]
        pick = order[first]
        ii, jj, a = cell[pick], other[pick], area[pick]
        ok = ~excl[ii] & ~excl[jj]
        ii, jj, a = ii[ok], jj[ok], a[ok]
    pos = tissue.positions
    nrm, _ = _normals_array(tissue, normals)
    d = tissue.delta(pos[ii], pos[jj])
    n = nrm[ii]
    d_plane = d - np.einsum("ij,ij->i", d, n)[:, None] * n
    dist = np.linalg.norm(d_plane, axis=1)
    labels = tissue.cells["label"].to_numpy()
    return pd.DataFrame({"label": labels[ii], "partner": labels[jj], "type": tissue.cells["type"].to_numpy()[ii],
                         "shared_area": a, "d": dist, "registry": 1.0 - dist / tissue.l0})


def heights(tissue: Tissue, *, normals: pd.DataFrame | None = None) -> pd.DataFrame:
    """Signed distance of every interface cell's centre from its local interface plane (positive
    on the types[1] side): ``height`` in the tissue's unit and ``height_l0`` in units of l0.
    Their spread per type, in units of l0, is Delta z (:func:`height_spread`)."""
    flags = interface_cells(tissue)
    sel = flags["interface"].to_numpy()
    nrm, pp = _normals_array(tissue, normals)
    pos = tissue.positions
    h = np.einsum("ij,ij->i", pos[sel] - pp[sel], nrm[sel])
    return pd.DataFrame({"label": flags["label"].to_numpy()[sel], "type": flags["type"].to_numpy()[sel],
                         "height": h, "height_l0": h / tissue.l0})


def height_spread(height_l0, type_labels, types) -> float:
    """Delta z: the standard deviation of the heights per type, mean over the types.

    Parameters
    ----------
    height_l0 : (n,) float array
        Heights of interface cells (:func:`heights`), in units of l0.
    type_labels : (n,) str array
        Their types.
    types : pair of str
        The two interface types (``tissue.types``); a type with fewer than two cells is left out.

    Returns
    -------
    float
        In units of l0; NaN if neither type has two cells.
    """
    h, t = np.asarray(height_l0, float), np.asarray(type_labels)
    out = [np.std(h[t == ty]) for ty in types if np.count_nonzero(t == ty) > 1]
    return float(np.mean(out)) if out else float("nan")


def demixing(tissue: Tissue) -> pd.DataFrame:
    """Per cell demixing parameter DP_i = 2 (N_s / N_t - 1/2) over its distinct neighbours."""
    fi, fj = tissue.facet_index
    t = tissue.cells["type"].astype(str).to_numpy()
    pairs = np.unique(np.stack([np.concatenate([fi, fj]), np.concatenate([fj, fi])], axis=1), axis=0)
    flags = interface_cells(tissue)
    return pd.DataFrame({"label": tissue.cells["label"].to_numpy(), "type": t,
                         "demixing": demixing_of_pairs(pairs[:, 0], pairs[:, 1], t, len(t)),
                         "excluded": flags["excluded"].to_numpy()})
