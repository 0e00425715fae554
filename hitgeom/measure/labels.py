"""A tissue from a segmented 3D label volume (z, y, x) with voxel spacing.

Volumes and moments are exact voxel sums (each voxel a box of the given spacing). Contact areas
come from directional face counts: per pair of labels the voxel faces between them are counted
separately along z, y and x, and combined as sqrt(Az^2 + Ay^2 + Ax^2) with A_d the counted area
along axis d — exact for a planar facet of any orientation, unlike the raw face count, which
overestimates by ~1.5x on average. Curved surfaces are underestimated (a sphere by ~13 %), so
surfaces against background are not reliable: cells that touch background or the image border
are flagged and left out of the signatures.

The volume is read slab by slab along z (one slice of halo), so arrays that live on disk (zarr,
HDF5 datasets) are measured without loading them whole; every sum is additive over slabs.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from .quality import FLAGS, segmentation_quality
from .smoothing import smoothed_slab
from .tissue import Tissue
from .types import majority_types, resolve_types

#: z slices per slab
SLAB = 32
#: default passes of the majority filter (:mod:`.smoothing`) before measuring
SMOOTHING = 1
#: label values are renumbered when the largest exceeds this many times the number of labels
#: (plus 1024): the sums are sized by the largest label otherwise
COMPACT_ABOVE = 4


def check_labels(labels) -> None:
    """Refuse, with a one-line message, what is not a 3D integer label volume."""
    dtype = np.dtype(labels.dtype)
    shape = tuple(labels.shape)
    if len(shape) != 3:
        raise ValueError(
            f"labels must be a 3D volume (z, y, x); got {len(shape)} dimension(s) {shape}"
            + (": for a 2D image there is no 3D geometry to measure" if len(shape) == 2 else "")
        )
    if min(shape) < 2:
        raise ValueError(f"labels must be at least 2 voxels along every axis; got shape {shape}")
    if not np.issubdtype(dtype, np.integer):
        if np.issubdtype(dtype, np.floating):
            raise ValueError(
                f"labels are {dtype}; segmentations are integer images — convert with "
                "labels.astype(np.uint32) if the values are whole numbers"
            )
        raise ValueError(f"labels must be an integer image; got dtype {dtype}")


def _check_spacing(spacing) -> np.ndarray:
    if spacing is None:
        raise ValueError(
            "the voxel spacing is unknown: give it as (dz, dy, dx) in micrometres "
            "(--spacing DZ DY DX on the command line)"
        )
    s = np.asarray(spacing, dtype=float).ravel()
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"spacing must be three positive numbers (dz, dy, dx); got {np.asarray(spacing).tolist()}")
    if s.max() / s.min() > 100:
        raise ValueError(f"spacing {s.tolist()} is absurdly anisotropic (ratio > 100): check its units and order (z, y, x)")
    return s


def _pair_faces(a, b, K):
    """Keys (lo * K + hi) and orientation signs of the faces between different labels."""
    m = a != b
    a, b = a[m].astype(np.int64), b[m].astype(np.int64)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    sign = np.where(a == lo, 1.0, -1.0)  # +1 when the face normal (a -> b) points lo -> hi
    return m, lo * K + hi, sign


class _Accumulator:
    """Per-label voxel sums and per-pair face sums, added slab by slab."""

    def __init__(self, K):
        self.K = K
        self.n = np.zeros(K)
        self.s = np.zeros((K, 3))  # sums of z, y, x (voxel index units)
        self.ss = np.zeros((K, 6))  # zz, yy, xx, zy, zx, yx
        self.cut = np.zeros(K, dtype=bool)
        self.parts = []  # per-slab face tables

    def voxels(self, slab, z0):
        K = self.K
        nz, ny, nx = slab.shape
        yy, xx = np.meshgrid(np.arange(ny, dtype=float), np.arange(nx, dtype=float), indexing="ij")
        for k in range(nz):
            lab = slab[k].ravel().astype(np.int64)
            z = float(z0 + k)
            y, x = yy.ravel(), xx.ravel()
            c = np.bincount(lab, minlength=K)
            sy = np.bincount(lab, weights=y, minlength=K)
            sx = np.bincount(lab, weights=x, minlength=K)
            self.n += c
            self.s[:, 0] += z * c
            self.s[:, 1] += sy
            self.s[:, 2] += sx
            self.ss[:, 0] += z * z * c
            self.ss[:, 1] += np.bincount(lab, weights=y * y, minlength=K)
            self.ss[:, 2] += np.bincount(lab, weights=x * x, minlength=K)
            self.ss[:, 3] += z * sy
            self.ss[:, 4] += z * sx
            self.ss[:, 5] += np.bincount(lab, weights=y * x, minlength=K)

    def faces(self, a, b, axis, origin):
        """Faces between voxel arrays a and b (b is a's neighbour along ``axis``); ``origin`` is
        the (z, y, x) index of a[0, 0, 0]."""
        m, key, sign = _pair_faces(a, b, self.K)
        if key.size == 0:
            return
        idx = np.nonzero(m)
        centre = [idx[d].astype(float) + origin[d] for d in range(3)]
        centre[axis] = centre[axis] + 0.5
        uk, inv = np.unique(key, return_inverse=True)
        cnt = np.bincount(inv)
        sgn = np.bincount(inv, weights=sign)
        cs = [np.bincount(inv, weights=c) for c in centre]
        self.parts.append((axis, uk, cnt, sgn, cs))

    def mark_border(self, labels_face):
        self.cut[np.unique(labels_face.astype(np.int64))] = True


def _iter_slabs(labels, slab, smoothing=0):
    nz = labels.shape[0]
    for z0 in range(0, nz, slab):
        z1 = min(nz, z0 + slab)
        # one slice of halo below for the faces between slabs
        if smoothing:
            block = smoothed_slab(labels, z0, min(nz, z1 + 1), smoothing)
        else:
            block = np.asarray(labels[z0 : min(nz, z1 + 1)])
        yield z0, z1, block


class Downsampled:
    """Every ``steps``-th voxel of a (Z, Y, X) array, read lazily slab by slab: a label volume
    at a coarser resolution (nearest-voxel sampling, which keeps labels labels).

    Parameters
    ----------
    array : (Z, Y, X) array-like (numpy, zarr, h5py)
    steps : int or (3,) int
        Stride along z, y, x.
    """

    def __init__(self, array, steps):
        st = np.broadcast_to(np.asarray(steps, dtype=np.int64), (3,))
        if np.any(st < 1):
            raise ValueError(f"downsampling steps must be whole numbers >= 1; got {np.asarray(steps).tolist()}")
        self.array, self.steps = array, tuple(int(v) for v in st)
        self.shape = tuple(-(-n // k) for n, k in zip(array.shape, self.steps))
        self.dtype = array.dtype

    def __getitem__(self, key):
        if not isinstance(key, slice) or key.step not in (None, 1):
            raise TypeError("a Downsampled volume is read in z slabs: volume[z0:z1]")
        z0, z1, _ = key.indices(self.shape[0])
        kz, ky, kx = self.steps
        return np.asarray(self.array[z0 * kz : z1 * kz : kz, ::ky, ::kx])


def from_labels(labels, spacing, *, types, unit: str = "um", background: int = 0, interface_types=None,
                smoothing: int = SMOOTHING, quality: bool = True, keep_flagged: bool = False, downsample=None,
                slab: int = SLAB, progress: bool = False) -> Tissue:
    """Measure the cells and contacts of a 3D label volume.

    Parameters
    ----------
    labels : (Z, Y, X) integer array-like
        Segmentation; ``background`` marks no cell. numpy, zarr and h5py arrays are read slab
        by slab.
    spacing : (3,) float
        Voxel size (dz, dy, dx) in ``unit``.
    types : mapping, pandas Series, path to a CSV (label,type), or a (Z, Y, X) type image
        Cell types; a type image gives each cell its majority type.
    unit : str
        Length unit of ``spacing`` ("um" by default; "l0" for a rasterised simulation). The
        signatures do not depend on it: they are dimensionless or in units of l0.
    background : int
        Label of the background.
    interface_types : (str, str), optional
        The two types of the interface; default the two types present (when there are two).
    smoothing : int
        Passes of the majority filter (:mod:`hitgeom.measure.smoothing`) applied to the labels
        before measuring (default :data:`SMOOTHING`): 1 denoises boundaries uncertain by a
        voxel, 0 measures the labels as they are. An estimate compares the
        tissue with calibration snapshots filtered the same way.
    quality : bool
        Run the segmentation's quality control (:func:`hitgeom.measure.quality.segmentation_quality`,
        on the labels as given): its per-cell measures and flags (``pieces``, ``solidity``,
        ``volume_ratio``, ``flag_pieces``, ``flag_merged``, ``flag_split``,
        ``flag_background_like``, ``flag_reason``) join the cell table, its report (counts,
        roughness, warnings) goes to ``tissue.measurement["quality"]``, and flagged cells are
        left out of every statistic.
    keep_flagged : bool
        Keep flagged cells in the statistics (the flags are still reported).
    downsample : int or (3,) int, optional
        Measure every k-th voxel along z, y, x (:class:`Downsampled`; a type image is sampled
        alike): a stack much finer than a cell needs (more than ~16 voxels per l0) is measured
        faster, and its calibration is computed at the coarser resolution.
    slab : int
        Z slices read at a time.
    progress : bool
        Show a progress bar.

    Returns
    -------
    Tissue
    """
    check_labels(labels)
    sp = _check_spacing(spacing)
    if downsample is not None:
        labels = Downsampled(labels, downsample)
        sp = sp * np.asarray(labels.steps, float)
        if hasattr(types, "shape") and len(getattr(types, "shape")) == 3:
            types = Downsampled(types, downsample)
    nz, ny, nx = labels.shape
    # the labels present decide the table size: scan once
    values = np.unique(np.concatenate([np.unique(block) for _, _, block in _iter_slabs(labels, slab)]))
    if values[0] < 0:
        raise ValueError(f"labels must be >= 0; found {int(values[0])}")
    if values[-1] == 0 or np.all(values == background):
        raise ValueError("the label volume holds no cell (it is all background)")
    # sparse label values (e.g. 2**40) are renumbered 0..n-1 for the sums, and back at the end
    lut = values.astype(np.int64) if values[-1] >= COMPACT_ABOVE * len(values) + 1024 else None
    bg_value = int(background)
    if lut is not None:  # the background's index, or one that no voxel has
        background = int(np.searchsorted(lut, bg_value)) if bg_value in lut else -1
    K = len(lut) if lut is not None else int(values[-1]) + 1
    acc = _Accumulator(K)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=nz, unit="slice", desc="measure", dynamic_ncols=True)
    for z0, z1, block in _iter_slabs(labels, slab, int(smoothing)):
        if lut is not None:
            block = np.searchsorted(lut, block)
        core = block[: z1 - z0]
        acc.voxels(core, z0)
        acc.faces(core[:, :, :-1], core[:, :, 1:], 2, (z0, 0, 0))
        acc.faces(core[:, :-1, :], core[:, 1:, :], 1, (z0, 0, 0))
        if block.shape[0] > 1:
            acc.faces(block[:-1], block[1:], 0, (z0, 0, 0))
        acc.mark_border(core[:, 0, :])
        acc.mark_border(core[:, -1, :])
        acc.mark_border(core[:, :, 0])
        acc.mark_border(core[:, :, -1])
        if z0 == 0:
            acc.mark_border(core[0])
        if z1 == nz:
            acc.mark_border(core[-1])
        if bar is not None:
            bar.update(z1 - z0)
    if bar is not None:
        bar.close()
    if hasattr(types, "shape") and len(getattr(types, "shape")) == 3:
        types = majority_types(labels, types, K, slab, lut=lut)
    measurement = {"smoothing": int(smoothing), "background": bg_value, "shape_zyx": list(labels.shape),
                   "downsample": list(labels.steps) if isinstance(labels, Downsampled) else [1, 1, 1]}
    tissue = _tissue(acc, sp, background, types, interface_types, labels.shape, unit, measurement, lut)
    if quality:
        tissue = with_quality(tissue, *segmentation_quality(labels, sp, background=bg_value, slab=slab,
                                                             progress=progress), keep_flagged=keep_flagged)
    return tissue


#: the quality-control columns that join a tissue's cell table
QUALITY_COLUMNS = ("pieces", "solidity", "volume_ratio", *FLAGS, "flag_reason")


def with_quality(tissue: Tissue, cells: pd.DataFrame, report: dict, *, keep_flagged: bool = False) -> Tissue:
    """The tissue with the quality control's per-cell flags in its cell table (``flagged``
    leaves a cell out of the statistics unless ``keep_flagged``) and its report in
    ``measurement["quality"]``."""
    qc = cells.set_index("label")[list(QUALITY_COLUMNS)]
    table = tissue.cells.drop(columns=[c for c in (*QUALITY_COLUMNS, "flagged") if c in tissue.cells.columns])
    table = table.join(qc, on="label")
    for f in FLAGS:  # labels the quality control did not see (none in practice) are clean
        table[f] = table[f].fillna(False).astype(bool)
    table["flag_reason"] = table["flag_reason"].fillna("")
    table["flagged"] = table[list(FLAGS)].any(axis=1) & (not keep_flagged)
    report = {**report, "keep_flagged": bool(keep_flagged)}
    return replace(tissue, cells=table, measurement={**tissue.measurement, "quality": report})


def _tissue(acc, sp, background, types, interface_types, shape, unit, measurement, lut=None) -> Tissue:
    K = acc.K
    present = np.flatnonzero(acc.n > 0)
    present = present[present != background]
    n = acc.n[present]
    vox = float(np.prod(sp))
    # moments in index units, then physical (z, y, x)
    mean = acc.s[present] / n[:, None]
    ss = acc.ss[present] / n[:, None]
    cov = np.empty((len(present), 3, 3))
    pairs = [(0, 0, 0), (1, 1, 1), (2, 2, 2), (3, 0, 1), (4, 0, 2), (5, 1, 2)]
    for q, a, b in pairs:
        cov[:, a, b] = cov[:, b, a] = (ss[:, q] - mean[:, a] * mean[:, b]) * sp[a] * sp[b]
    for a in range(3):
        cov[:, a, a] += sp[a] ** 2 / 12.0  # each voxel's own extent
    pos = mean * sp  # z, y, x

    # faces: merge the slab tables per pair and axis
    face_area = np.array([sp[1] * sp[2], sp[0] * sp[2], sp[0] * sp[1]])  # faces normal to z, y, x
    keys = np.concatenate([p[1] for p in acc.parts]) if acc.parts else np.zeros(0, np.int64)
    uk, inv = np.unique(keys, return_inverse=True)
    F = len(uk)
    counts = np.zeros((F, 3))
    signed = np.zeros((F, 3))
    csum = np.zeros((F, 3))
    start = 0
    for axis, k, cnt, sgn, cs in acc.parts:
        sl = inv[start : start + len(k)]
        start += len(k)
        np.add.at(counts[:, axis], sl, cnt)
        np.add.at(signed[:, axis], sl, sgn)
        for d in range(3):
            np.add.at(csum[:, d], sl, cs[d])
    lo, hi = np.divmod(uk, K)
    proj = counts * face_area  # counted area along z, y, x
    area = np.sqrt((proj**2).sum(axis=1))
    total = counts.sum(axis=1)
    centroid = csum / np.maximum(total, 1)[:, None] * sp
    nvec = signed * face_area
    nn = np.linalg.norm(nvec, axis=1)
    normal = np.where(nn[:, None] > 0, nvec / np.where(nn > 0, nn, 1)[:, None], 0.0)

    # cell surfaces: all contacts, background included
    surf = np.zeros(K)
    np.add.at(surf, lo, area)
    np.add.at(surf, hi, area)
    touches_bg = np.zeros(K, dtype=bool)
    bgpair = (lo == background) | (hi == background)
    touches_bg[lo[bgpair]] = True
    touches_bg[hi[bgpair]] = True

    if lut is not None:  # back to the segmentation's own label values
        lo, hi = lut[lo], lut[hi]
        labels_present = lut[present]
    else:
        labels_present = present
    type_names = resolve_types(types, labels_present, shape=shape)
    cells = pd.DataFrame({
        "label": labels_present, "type": type_names,
        "x": pos[:, 2], "y": pos[:, 1], "z": pos[:, 0],
        "volume": n * vox, "area": surf[present],
        # tensor in (x, y, z) order from the (z, y, x) one
        "gxx": cov[:, 2, 2], "gyy": cov[:, 1, 1], "gzz": cov[:, 0, 0],
        "gxy": cov[:, 2, 1], "gxz": cov[:, 2, 0], "gyz": cov[:, 1, 0],
        "cut": acc.cut[present], "background": touches_bg[present],
        "n_voxels": n.astype(np.int64),
    })
    cellpair = ~bgpair
    facets = pd.DataFrame({
        "i": lo[cellpair], "j": hi[cellpair], "area": area[cellpair],
        "x": centroid[cellpair, 2], "y": centroid[cellpair, 1], "z": centroid[cellpair, 0],
        "nx": normal[cellpair, 2], "ny": normal[cellpair, 1], "nz": normal[cellpair, 0],
    })
    present_types = sorted(set(type_names))
    if interface_types is None:
        if len(present_types) > 2:
            raise ValueError(
                f"the tissue has {len(present_types)} cell types ({', '.join(present_types)}): "
                "name the two of the interface (interface_types=, --interface A B)"
            )
        interface_types = tuple(present_types)
    return Tissue(cells=cells, facets=facets, box=None, types=tuple(str(t) for t in interface_types), unit=unit,
                  spacing=sp.copy(), source="labels", measurement=measurement)
