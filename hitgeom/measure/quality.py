"""Segmentation quality control for label volumes: cells in pieces, merged, split, background
measured as a cell, rough boundaries.

Cells of a confluent tissue, segmented well, look like Voronoi cells: each in one piece, convex,
of similar volume, with flat contacts. :func:`segmentation_quality` measures how far each label
is from that and flags the ones that are not cells:

- ``flag_pieces``: one label on separate regions (label collisions, fragments): the second
  largest 6-connected piece holds >= ``PIECE_MIN`` of the median cell volume.
- ``flag_merged``: two or more cells as one label: volume >= ``MERGED_VOLUME`` x median with
  solidity < ``MERGED_SOLIDITY``, or volume >= ``MERGED_VOLUME_ALONE`` x median.
- ``flag_split``: a cell cut in two, or a sliver: volume < ``SLIVER_VOLUME`` x median, or
  volume < ``SPLIT_VOLUME`` x median and a contact with another such small cell of area
  >= ``SPLIT_FACET`` (V + V')^(2/3).
- ``flag_background_like``: background or bulk tissue labelled as a cell: volume
  >= ``BACKGROUND_VOLUME_CUT`` x median touching the image border, or >= ``BACKGROUND_VOLUME``
  x median anywhere.

The median is over the cells clear of the image border, so it holds while fewer than about a
third of the cells are split or merged.

Solidity is the cell's voxel count over the number of voxel centres inside the convex hull of
its voxel centres (a lattice-point count, exact in voxel index space; volume ratios do not change
under the anisotropic scaling to physical units, so index space gives the physical solidity). A
rasterised convex cell has solidity 1: every voxel centre inside its hull lies inside the cell.
The hull is taken over the cell's core voxels (at least ``CORE_NEIGHBOURS`` of their six face
neighbours in the same cell), so that single stray boundary voxels do not inflate it; hence
clean cells can read slightly above 1.

Boundary roughness, for the whole stack: per pair of touching cells the voxel faces between them
are counted along z, y and x, unsigned (area vector A_u, as :func:`hitgeom.measure.from_labels`
measures contact areas) and signed by the direction they cross (A_s, the area vector of the
flat contact with the same rim). The roughness is sum |A_u| / sum |A_s| - 1 over all cell-cell
contacts: exactly 0 for a rasterised Voronoi tissue (each axis line crosses a planar contact
once, always in the same direction), and it grows with voxel-scale raggedness.

The volume is read slab by slab along z with a one-slice halo, so zarr and HDF5 datasets are not
loaded whole: per-label sums and per-pair face counts add over slabs, connected pieces are
labelled per slab (scikit-image) and joined across slab faces by connected components of the
graph of touching piece ids (a union-find), and the convex-hull candidates kept are the two
ends of each x-run of a cell's core voxels.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError

#: z slices per slab
SLAB = 32
#: a label is in pieces when its second largest piece holds this fraction of the median cell
#: volume: a planted collision gives ~1, the one-voxel islands of boundary noise far below
#: (their largest 0.01-0.02 of a cell at 30 % noise, 8-12 voxels per cell length)
PIECE_MIN = 0.05
#: merged: this much above the median volume *and* not convex (next constant), so that a
#: moderately large convex cell is not flagged on its volume alone
MERGED_VOLUME = 1.4
#: ... with a solidity below this: clean cells read 1.00-1.06 without noise and >= 0.91 at 30 %
#: boundary noise; the union of two Voronoi neighbours 0.65-0.98, median 0.81-0.86
MERGED_SOLIDITY = 0.9
#: merged whatever the shape: clean cells of the relaxed snapshots lie within 0.88-1.13x the
#: median, two merged 1.85-2.13x (a tissue with cells about to divide, up to 2x, will see them
#: flagged: raise this there)
MERGED_VOLUME_ALONE = 1.75
#: a sliver: far below any cell (a plane through the centroid leaves >= 0.42 of a cell)
SLIVER_VOLUME = 0.3
#: split halves: below this volume (halves of a cut through the centroid: 0.44-0.60x) ...
SPLIT_VOLUME = 0.7
#: ... and sharing a contact this large relative to their joint volume^(2/3): 0.91-1.35 for
#: the two halves (more with boundary noise). It separates only where clean cells are not small:
#: in a Poisson-Voronoi tissue pairs of small clean cells reach 0.8-1.2
SPLIT_FACET = 0.75
#: background-like at the image border: a partial cell cannot be larger than a whole one, and
#: no real cell is 3x the median
BACKGROUND_VOLUME_CUT = 3.0
#: background-like anywhere: a bulk region, not even a merge of a few cells
BACKGROUND_VOLUME = 8.0
#: rough boundaries: a clean rasterised Voronoi stack gives exactly 0 and merged cells add
#: ~0.01-0.02 (3 % of the touching pairs merged); 10 % boundary noise gives 0.09-0.2
ROUGH = 0.05
#: hull points: voxels with at least this many of their six face neighbours in their own cell
CORE_NEIGHBOURS = 3
#: volumes are judged against the median of the whole cells (clear of the image border) only
#: when there are this many; partial cells would bias it low
MIN_REFERENCE_CELLS = 5
#: warn when the whole cells' volumes spread more than this (1.4826 MAD / median): relaxed
#: tissues give 0.03-0.05, a Voronoi tessellation of Poisson points ~0.4, where small and large
#: clean cells overlap with split and merged ones (measured: 15 % of clean cells flagged)
VOLUME_SPREAD = 0.25

FLAGS = ("flag_pieces", "flag_merged", "flag_split", "flag_background_like")


def _check(labels, spacing):
    shape = tuple(labels.shape)
    if len(shape) != 3:
        raise ValueError(f"labels must be a 3D volume (z, y, x); got {len(shape)} dimension(s) {shape}")
    if min(shape) < 2:
        raise ValueError(f"labels must be at least 2 voxels along every axis; got shape {shape}")
    dtype = np.dtype(labels.dtype)
    if not np.issubdtype(dtype, np.integer):
        raise ValueError(
            f"labels are {dtype}; segmentations are integer images — convert with "
            "labels.astype(np.uint32) if the values are whole numbers"
        )
    s = np.asarray(spacing, dtype=float).ravel()
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"spacing must be three positive numbers (dz, dy, dx); got {np.asarray(spacing).tolist()}")
    return s


def _slabs(labels, slab):
    """(z0, z1, block) with block = labels[z0 - 1 : z1 + 1] clipped to the volume."""
    nz = labels.shape[0]
    for z0 in range(0, nz, slab):
        z1 = min(nz, z0 + slab)
        yield z0, z1, np.asarray(labels[max(0, z0 - 1) : min(nz, z1 + 1)])


def _present(labels, slab, background):
    """Sorted cell labels in the volume (one pass)."""
    found = []
    for _, _, block in _slabs(labels, slab):
        found.append(np.unique(block))
    u = np.unique(np.concatenate(found))
    if u.size and u[0] < 0:
        raise ValueError(f"labels must be >= 0; found {u[0]}")
    u = u[u != background]
    if not u.size:
        raise ValueError("the label volume holds no cell (it is all background)")
    return u.astype(np.int64)


class _Scan:
    """Per-label sums, per-pair face counts, slab pieces and hull candidates, added slab by slab.
    Labels are compact indices: 0 background, k + 1 for ``present[k]``."""

    def __init__(self, present, background, shape):
        self.present, self.background, self.shape = present, background, shape
        self.K = K = len(present) + 1
        self.n = np.zeros(K, np.int64)
        self.cut = np.zeros(K, bool)
        self.faces = []  # (axis, keys, unsigned counts, signed counts)
        self.comp_size, self.comp_label, self.edges = [], [], []
        self.n_comp = 0
        self.last = None  # (global piece ids, labels) of the previous slab's last slice
        self.hull = []  # (M, 4) int32: compact label, z, y, x

    def compact(self, block):
        idx = np.searchsorted(self.present, block)
        c = np.minimum(idx, len(self.present) - 1)
        if not np.all((self.present[c] == block) | (block == self.background)):
            raise ValueError("the label volume changed while it was read")
        return np.where(block == self.background, 0, idx + 1).astype(np.int64)

    def add(self, z0, z1, block):
        nz = self.shape[0]
        c = self.compact(block)
        h = 1 if z0 > 0 else 0
        core = c[h : h + z1 - z0]
        self.n += np.bincount(core.ravel(), minlength=self.K)
        for face in (core[:, 0], core[:, -1], core[:, :, 0], core[:, :, -1]):
            self.cut[face.ravel()] = True
        if z0 == 0:
            self.cut[core[0].ravel()] = True
        if z1 == nz:
            self.cut[core[-1].ravel()] = True
        self._faces(core[:, :, :-1], core[:, :, 1:], 2)
        self._faces(core[:, :-1], core[:, 1:], 1)
        below = c[h : h + z1 - z0 + (1 if z1 < nz else 0)]
        self._faces(below[:-1], below[1:], 0)
        self._pieces(core)
        self._hull_points(c, h, core, z0, z1)

    def _faces(self, a, b, axis):
        """Per pair of labels: faces between ``a`` and its neighbour ``b`` along ``axis``."""
        m = a != b
        if not m.any():
            return
        a, b = a[m], b[m]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        uk, inv = np.unique(lo * self.K + hi, return_inverse=True)
        sign = np.where(a == lo, 1.0, -1.0)  # +1 when stepping along +axis goes lo -> hi
        self.faces.append((axis, uk, np.bincount(inv), np.bincount(inv, weights=sign)))

    def _pieces(self, core):
        """Label the slab's pieces; record the ones touching the previous slab's last slice."""
        from skimage.measure import label  # imported here: it takes a while to load

        ids, m = label(core, background=0, connectivity=1, return_num=True)
        cell = ids > 0
        self.comp_size.append(np.bincount(ids[cell], minlength=m + 1)[1:])
        lab = np.zeros(m, np.int64)
        lab[ids[cell] - 1] = core[cell]
        self.comp_label.append(lab)
        gid = np.where(cell, ids - 1 + self.n_comp, -1)
        if self.last is not None:
            prev_id, prev_lab = self.last
            touch = (prev_lab == core[0]) & (core[0] > 0)
            if touch.any():
                self.edges.append(np.unique(np.stack([prev_id[touch], gid[0][touch]], axis=1), axis=0))
        self.last = (gid[-1], core[-1])
        self.n_comp += m

    def _hull_points(self, c, h, core, z0, z1):
        """The two ends of every x-run of core voxels (>= CORE_NEIGHBOURS face neighbours in the
        same cell): the hull of a cell's core is the hull of these, about two points per row of
        the cell, held until the end."""
        nz = self.shape[0]
        p = np.pad(c, ((1 - h, 1 if z1 == nz else 0), (1, 1), (1, 1)), mode="edge")
        dz, dy, dx = core.shape
        same = np.zeros(core.shape, np.int8)
        for sz, sy, sx in ((0, 1, 1), (2, 1, 1), (1, 0, 1), (1, 2, 1), (1, 1, 0), (1, 1, 2)):
            same += p[sz : sz + dz, sy : sy + dy, sx : sx + dx] == core
        cl = np.where((same >= CORE_NEIGHBOURS) & (core > 0), core, -1)
        run = cl >= 0
        start = run.copy()
        start[:, :, 1:] &= cl[:, :, 1:] != cl[:, :, :-1]
        end = run.copy()
        end[:, :, :-1] &= cl[:, :, :-1] != cl[:, :, 1:]
        z, y, x = np.nonzero(start | end)
        self.hull.append(np.stack([cl[z, y, x], z + z0, y, x], axis=1).astype(np.int32))


def _pieces_table(scan):
    """Per compact label: the number of pieces and the voxels of the second largest (0 for
    one), from the slab pieces joined by connected components of their touching graph."""
    size = np.concatenate(scan.comp_size) if scan.comp_size else np.zeros(0, np.int64)
    lab = np.concatenate(scan.comp_label) if scan.comp_label else np.zeros(0, np.int64)
    n = scan.n_comp
    e = np.concatenate(scan.edges) if scan.edges else np.zeros((0, 2), np.int64)
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    n_root, root = connected_components(graph, directed=False)
    psize = np.bincount(root, weights=size, minlength=n_root).astype(np.int64)
    plab = np.zeros(n_root, np.int64)
    plab[root] = lab
    pieces = np.bincount(plab, minlength=scan.K)
    order = np.lexsort((-psize, plab))
    plab, psize = plab[order], psize[order]
    first = np.r_[True, plab[1:] != plab[:-1]]
    second = np.zeros(scan.K, np.int64)
    is2 = np.r_[False, ~first[1:] & first[:-1]]
    second[plab[is2]] = psize[is2]
    return pieces, second


def _contacts(scan, spacing):
    """Per pair of labels (lo, hi compact): unsigned and signed face area vectors (z, y, x)."""
    face_area = np.array([spacing[1] * spacing[2], spacing[0] * spacing[2], spacing[0] * spacing[1]])
    if not scan.faces:
        z = np.zeros(0, np.int64)
        return z, z, np.zeros((0, 3)), np.zeros((0, 3))
    keys = np.concatenate([f[1] for f in scan.faces])
    uk, inv = np.unique(keys, return_inverse=True)
    unsigned = np.zeros((len(uk), 3))
    signed = np.zeros((len(uk), 3))
    start = 0
    for axis, k, cnt, sgn in scan.faces:
        sl = inv[start : start + len(k)]
        start += len(k)
        np.add.at(unsigned[:, axis], sl, cnt)
        np.add.at(signed[:, axis], sl, sgn)
    lo, hi = np.divmod(uk, scan.K)
    return lo, hi, unsigned * face_area, np.abs(signed) * face_area


def _lattice_points_in_hull(pts: np.ndarray) -> int:
    """Integer points inside (or on) the convex hull of integer points ``pts`` (P, 3), counted
    row by row along the last axis: each facet n . p + b <= 0 bounds x from above (n_x > 0) or
    below (n_x < 0), or excludes whole rows (n_x = 0)."""
    eq = ConvexHull(pts).equations  # |n| = 1, inside n . p + b <= 0
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    z, y = np.meshgrid(np.arange(lo[0], hi[0] + 1.0), np.arange(lo[1], hi[1] + 1.0), indexing="ij")
    zy1 = np.stack([z.ravel(), y.ravel(), np.ones(z.size)], axis=1)  # (R, 3)
    tol = 1e-7

    def bound(sel):  # x compared with (-b - n_z z - n_y y) / n_x for the facets ``sel``
        e = eq[sel]
        return (zy1 @ -e[:, [0, 1, 3]].T + tol) / e[:, 2]

    nx = eq[:, 2]
    up, down, flat = nx > 1e-12, nx < -1e-12, np.abs(nx) <= 1e-12
    xmax = np.minimum(bound(up).min(axis=1, initial=np.inf), hi[2])
    xmin = np.maximum(bound(down).max(axis=1, initial=-np.inf), lo[2])
    inside = np.all(zy1 @ eq[flat][:, [0, 1, 3]].T <= tol, axis=1)
    count = np.floor(xmax) - np.ceil(xmin) + 1
    return int(np.sum(np.where(inside, np.maximum(count, 0), 0)))


def _solidity(scan, n, which):
    """Solidity of the compact labels ``which``: voxels over lattice points in the hull of the
    core voxels (NaN where the core is flat or empty). A loop over cells: one Qhull call each."""
    pts = np.concatenate(scan.hull) if scan.hull else np.zeros((0, 4), np.int32)
    pts = pts[np.isin(pts[:, 0], which)]
    order = np.argsort(pts[:, 0], kind="stable")
    pts = pts[order]
    starts = np.searchsorted(pts[:, 0], which, side="left")
    ends = np.searchsorted(pts[:, 0], which, side="right")
    out = np.full(len(which), np.nan)
    for k, (b0, b1) in enumerate(zip(starts, ends)):
        p = pts[b0:b1, 1:].astype(np.int64)
        if len(p) < 4:
            continue
        try:
            inside = _lattice_points_in_hull(p)
        except QhullError:  # flat: all core voxels in one plane
            continue
        out[k] = n[which[k]] / max(inside, 1)
    return out


def _split_facets(lo, hi, area, volume, ratio):
    """Per compact label: the largest contact with another small cell, relative to the pair's
    joint volume^(2/3), and that partner."""
    K = len(volume)
    best = np.zeros(K)
    partner = np.zeros(K, np.int64)
    cells = (lo > 0) & (hi > 0)
    small = cells & (ratio[lo] < SPLIT_VOLUME) & (ratio[hi] < SPLIT_VOLUME)
    lo, hi, area = lo[small], hi[small], area[small]
    r = area / (volume[lo] + volume[hi]) ** (2.0 / 3.0)
    for a, b in ((lo, hi), (hi, lo)):
        order = np.lexsort((r, a))  # the largest ratio of each label last
        a_s, b_s, r_s = a[order], b[order], r[order]
        last = np.r_[a_s[1:] != a_s[:-1], True] if len(a_s) else np.zeros(0, bool)
        take = last & (r_s > best[a_s])
        best[a_s[take]] = r_s[take]
        partner[a_s[take]] = b_s[take]
    return best, partner


def _cell_roughness(lo, hi, au, as_, K):
    cells = (lo > 0) & (hi > 0)
    u = np.linalg.norm(au[cells], axis=1)
    s = np.linalg.norm(as_[cells], axis=1)
    su = np.bincount(lo[cells], weights=u, minlength=K) + np.bincount(hi[cells], weights=u, minlength=K)
    ss = np.bincount(lo[cells], weights=s, minlength=K) + np.bincount(hi[cells], weights=s, minlength=K)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ss > 0, su / ss - 1.0, np.nan), float(u.sum()), float(s.sum())


def _reasons(t: pd.DataFrame) -> list[str]:
    """One string per cell: why it is flagged ("" when clean). A loop over cells."""
    out = []
    for r in t.itertuples(index=False):
        why = []
        if r.flag_pieces:
            why.append(f"{r.pieces} pieces (second {r.second_piece_ratio:.2f}x median volume)")
        if r.flag_background_like:
            where = " at the image border" if r.cut else ""
            why.append(f"background-like: volume {r.volume_ratio:.1f}x median{where}")
        if r.flag_merged:
            why.append(f"merged: volume {r.volume_ratio:.2f}x median, solidity {r.solidity:.2f}")
        if r.flag_split:
            if r.volume_ratio < SLIVER_VOLUME:
                why.append(f"sliver: volume {r.volume_ratio:.2f}x median")
            else:
                why.append(f"split: volume {r.volume_ratio:.2f}x median, contact {r.split_facet_ratio:.2f} "
                           f"(V+V')^(2/3) with label {r.split_partner}")
        out.append("; ".join(why))
    return out


def thresholds() -> dict[str, float]:
    """The thresholds in use, by name (the module constants)."""
    return {
        "PIECE_MIN": PIECE_MIN, "MERGED_VOLUME": MERGED_VOLUME, "MERGED_SOLIDITY": MERGED_SOLIDITY,
        "MERGED_VOLUME_ALONE": MERGED_VOLUME_ALONE, "SLIVER_VOLUME": SLIVER_VOLUME,
        "SPLIT_VOLUME": SPLIT_VOLUME, "SPLIT_FACET": SPLIT_FACET,
        "BACKGROUND_VOLUME_CUT": BACKGROUND_VOLUME_CUT, "BACKGROUND_VOLUME": BACKGROUND_VOLUME,
        "ROUGH": ROUGH, "CORE_NEIGHBOURS": CORE_NEIGHBOURS,
        "MIN_REFERENCE_CELLS": MIN_REFERENCE_CELLS, "VOLUME_SPREAD": VOLUME_SPREAD,
    }


def segmentation_quality(labels, spacing, *, background: int = 0, slab: int = SLAB,
                         progress: bool = False):
    """Flag the labels of a segmentation that are not single, whole cells, and measure how
    rough its boundaries are.

    Cells touching the image border are partial: they are judged by their piece count and
    (being larger than any whole cell) as background-like only, never as merged or split; their
    ``solidity`` is NaN. (They are left out of every signature anyway.)

    Parameters
    ----------
    labels : (Z, Y, X) integer array-like
        Segmentation; ``background`` marks no cell and gets no row. numpy, zarr and h5py arrays
        are read slab by slab (twice: once for the labels present, once to measure).
    spacing : (3,) float
        Voxel size (dz, dy, dx), e.g. in micrometres; volumes are in its unit cubed.
    background : int
        Label of the background.
    slab : int
        Z slices read at a time.
    progress : bool
        Show a progress bar.

    Returns
    -------
    cells : pandas.DataFrame
        One row per label present, sorted by label:

        - ``label``, ``n_voxels``, ``volume`` (spacing unit^3)
        - ``cut`` (touches the image border, as in :func:`hitgeom.measure.from_labels`),
          ``background`` (touches the background label)
        - ``pieces`` (6-connected pieces, stray voxels included) and ``second_piece_ratio`` (the
          second largest piece over the median volume; 0 for one piece)
        - ``volume_ratio``: volume over the median volume of the cells clear of the border
          (NaN when fewer than ``MIN_REFERENCE_CELLS`` are)
        - ``solidity``: voxels over lattice points in the hull (module notes); NaN for cut
          cells and above ``BACKGROUND_VOLUME``
        - ``split_facet_ratio`` and ``split_partner``: the largest contact with another cell
          when both are below ``SPLIT_VOLUME``, over (V + V')^(2/3), and that label (0, 0 when
          none)
        - ``roughness``: sum |A_u| / sum |A_s| - 1 over the cell's contacts with cells
        - booleans ``flag_pieces``, ``flag_merged``, ``flag_split``, ``flag_background_like``,
          and ``flagged`` (any of them); ``flag_reason``, "" when clean, else e.g.
          "merged: volume 1.93x median, solidity 0.86"
    report : dict
        ``n_labels``, ``n_cut``, ``n_flagged``; ``counts`` per flag (``pieces``, ``merged``,
        ``split``, ``background_like``); ``median_volume`` and ``volume_spread`` (1.4826 MAD /
        median) of the whole cells; ``thresholds`` (:func:`thresholds`); ``roughness`` (the
        stack's area excess of the label boundaries over flat contacts: 0 for a rasterised
        Voronoi tissue, 0.09-0.18 with 10 % boundary noise) and ``rough`` (above ``ROUGH``);
        ``warnings``, one line each.

    Examples
    --------
    A jittered BCC tissue, cropped to a finite field of view, then with cells merged:

    >>> import numpy as np
    >>> from hitgeom import data
    >>> points, box = data.bcc(5)
    >>> points = points + np.random.default_rng(0).normal(scale=0.05, size=points.shape)
    >>> labels, spacing = data.rasterize(points, box, voxels_per_l0=8)
    >>> labels, _ = data.crop(labels, (0.75, 0.75, 0.75))
    >>> cells, report = segmentation_quality(labels, spacing)
    >>> report["n_flagged"], report["rough"], round(report["roughness"], 6)
    (0, False, 0.0)
    >>> merged, record = data.merge_cells(labels, 0.02, seed=1)
    >>> cells, report = segmentation_quality(merged, spacing)
    >>> cells.loc[cells["flagged"], "flag_reason"].tolist()
    ['merged: volume 1.95x median, solidity 0.90', 'merged: volume 1.91x median, solidity 0.79']
    """
    sp = _check(labels, spacing)
    present = _present(labels, slab, background)
    scan = _Scan(present, background, tuple(labels.shape))
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=labels.shape[0], unit="slice", desc="quality", dynamic_ncols=True)
    for z0, z1, block in _slabs(labels, slab):
        scan.add(z0, z1, block)
        if bar is not None:
            bar.update(z1 - z0)
    if bar is not None:
        bar.close()
    return _evaluate(scan, sp)


def _median_volume(volume, cut):
    """Median and robust relative spread of the whole cells' volumes (NaN when too few)."""
    inner = volume[~cut]
    if len(inner) < MIN_REFERENCE_CELLS:
        return np.nan, np.nan
    med = float(np.median(inner))
    return med, float(1.4826 * np.median(np.abs(inner - med)) / med)


def _measure(scan, sp):
    """The per-label table without flags, the median volume, its spread and the roughness."""
    K, n = scan.K, scan.n
    voxel = float(np.prod(sp))
    volume = n * voxel
    rows = np.arange(1, K)
    cut = scan.cut
    med, spread = _median_volume(volume[rows], cut[rows])
    ratio = volume / med  # NaN without whole cells: every volume test then reads False
    pieces, second = _pieces_table(scan)
    lo, hi, au, as_ = _contacts(scan, sp)
    touches_bg = np.zeros(K, bool)
    touches_bg[hi[lo == 0]] = True
    rough_cell, su, ss = _cell_roughness(lo, hi, au, as_, K)
    inner = rows[~cut[rows]]
    hull = inner[ratio[inner] < BACKGROUND_VOLUME]
    solidity = np.full(K, np.nan)
    solidity[hull] = _solidity(scan, n, hull)
    best, partner = _split_facets(lo, hi, np.linalg.norm(au, axis=1), volume, ratio)
    # without a reference volume, pieces are measured against the median of all labels
    ref = med if np.isfinite(med) else float(np.median(volume[rows]))
    t = pd.DataFrame({
        "label": scan.present, "n_voxels": n[rows], "volume": volume[rows], "cut": cut[rows],
        "background": touches_bg[rows], "pieces": pieces[rows],
        "second_piece_ratio": second[rows] * voxel / ref,
        "volume_ratio": ratio[rows], "solidity": solidity[rows], "split_facet_ratio": best[rows],
        "split_partner": np.r_[0, scan.present][partner[rows]], "roughness": rough_cell[rows],
    })
    return t, med, spread, (su / ss - 1.0 if ss > 0 else 0.0)


def _flag(t: pd.DataFrame) -> pd.DataFrame:
    """Add the flag columns and ``flag_reason`` to the table of :func:`_measure`."""
    whole = ~t["cut"].to_numpy()
    vr = t["volume_ratio"].to_numpy()
    sol = t["solidity"].fillna(1.0).to_numpy()
    enlarged = (vr >= MERGED_VOLUME) & (sol < MERGED_SOLIDITY)
    t["flag_pieces"] = t["second_piece_ratio"].to_numpy() >= PIECE_MIN
    t["flag_merged"] = whole & (enlarged | (vr >= MERGED_VOLUME_ALONE))
    cut_in_two = (vr < SPLIT_VOLUME) & (t["split_facet_ratio"].to_numpy() >= SPLIT_FACET)
    t["flag_split"] = whole & ((vr < SLIVER_VOLUME) | cut_in_two)
    t["flag_background_like"] = (~whole & (vr >= BACKGROUND_VOLUME_CUT)) | (vr >= BACKGROUND_VOLUME)
    t["flagged"] = t[list(FLAGS)].any(axis=1)
    t["flag_reason"] = _reasons(t)
    return t


def _evaluate(scan, sp):
    t, med, spread, roughness = _measure(scan, sp)
    t = _flag(t)
    return t, _report(t, med, spread, roughness)


def _report(t, med, spread, roughness):
    counts = {f.removeprefix("flag_"): int(t[f].sum()) for f in FLAGS}
    rough = bool(roughness > ROUGH)
    warnings = []
    if rough:
        warnings.append(
            f"label boundaries are rough: {roughness:.1%} area excess over flat contacts "
            f"(a clean segmentation gives < {ROUGH:.0%}); contact areas and shape indices read high"
        )
    n_flag = int(t["flagged"].sum())
    if n_flag:
        what = ", ".join(f"{v} {k.replace('_', '-')}" for k, v in counts.items() if v)
        warnings.append(f"{n_flag} of {len(t)} labels flagged as segmentation errors ({what}); "
                        "they are left out of the statistics")
    if not np.isfinite(med):
        warnings.append(f"fewer than {MIN_REFERENCE_CELLS} cells clear of the image border: volumes "
                        "cannot be judged (no merged, split or background-like flags); pieces are checked")
    elif spread > VOLUME_SPREAD:
        warnings.append(f"cell volumes spread widely ({spread:.2f} MAD / median, relaxed tissues "
                        f"< {VOLUME_SPREAD}): merged and split flags that rest on volume are unreliable")
    return {
        "n_labels": int(len(t)), "n_cut": int(t["cut"].sum()), "n_flagged": n_flag, "counts": counts,
        "median_volume": med, "volume_spread": spread, "thresholds": thresholds(),
        "roughness": float(roughness), "rough": rough, "warnings": warnings,
    }
