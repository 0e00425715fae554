"""Plant realistic segmentation errors in a label volume, to test quality control.

Every function takes a (z, y, x) integer label volume, returns a new one (the input is never
changed) and a record of exactly what was planted, so that a test can score what a detector
finds. Randomness comes from ``seed`` only: the same call gives the same result.

| function | error | record |
| --- | --- | --- |
| :func:`boundary_noise` | ragged boundaries (voxels change to a neighbouring cell) | voxels lost and gained per label |
| :func:`split_cells` | over-segmentation: a cell cut in two by a plane | label, new label |
| :func:`merge_cells` | under-segmentation: two touching cells as one label | surviving, removed label |
| :func:`reuse_labels` | one label on two separate cells (label collision) | kept, removed label |
| :func:`crop` | a finite field of view | offset and shape of the block |

Lengths are in voxels throughout: the functions do not need the voxel spacing.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: the six face neighbours (dz, dy, dx)
_FACE_STEPS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))


def _as_labels(labels) -> np.ndarray:
    a = np.asarray(labels)
    if a.ndim != 3:
        raise ValueError(f"labels must be a 3D volume (z, y, x); got shape {a.shape}")
    if not np.issubdtype(a.dtype, np.integer):
        raise ValueError(
            f"labels are {a.dtype}; segmentations are integer images — convert with "
            "labels.astype(np.uint32) if the values are whole numbers"
        )
    return a


def _check_fraction(fraction) -> float:
    f = float(fraction)
    if not 0.0 <= f <= 1.0:
        raise ValueError(f"fraction must lie in [0, 1]; got {fraction}")
    return f


def _room_for(a: np.ndarray, top: int) -> np.ndarray:
    """``a`` as a copy in a dtype that holds labels up to ``top``."""
    if top <= np.iinfo(a.dtype).max:
        return a.copy()
    return a.astype(np.int64)


def _neighbours(a: np.ndarray) -> list[np.ndarray]:
    """The label of each voxel's six face neighbours; outside the volume a voxel is its own
    neighbour."""
    p = np.pad(a, 1, mode="edge")
    nz, ny, nx = a.shape
    return [p[1 + dz : 1 + dz + nz, 1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx] for dz, dy, dx in _FACE_STEPS]


def _cell_labels(a: np.ndarray, background: int) -> np.ndarray:
    u = np.unique(a)
    return u[u != background]


def touching_pairs(labels, *, background: int = 0) -> np.ndarray:
    """The pairs of cell labels that share at least one voxel face.

    Parameters
    ----------
    labels : (Z, Y, X) integer array_like
    background : int
        Label of no cell; its contacts are left out.

    Returns
    -------
    (P, 2) int64 ndarray
        Each pair once, ``lo < hi``, sorted.

    Examples
    --------
    >>> import numpy as np
    >>> touching_pairs(np.array([[[1, 1, 2, 3]]])).tolist()
    [[1, 2], [2, 3]]
    """
    a = _as_labels(labels)
    keys = []
    for axis in range(3):
        lo = np.take(a, np.arange(a.shape[axis] - 1), axis=axis).astype(np.int64).ravel()
        hi = np.take(a, np.arange(1, a.shape[axis]), axis=axis).astype(np.int64).ravel()
        m = (lo != hi) & (lo != background) & (hi != background)
        keys.append(np.stack([np.minimum(lo[m], hi[m]), np.maximum(lo[m], hi[m])], axis=1))
    pairs = np.concatenate(keys) if keys else np.zeros((0, 2), np.int64)
    return np.unique(pairs, axis=0) if len(pairs) else pairs.reshape(0, 2)


def boundary_noise(labels, fraction: float, *, background: int = 0, seed: int = 0):
    """Ragged cell boundaries: each voxel on a boundary between two cells (6-neighbourhood),
    with probability ``fraction``, takes the label of one of its face neighbours of another cell,
    chosen at random.

    All voxels are decided from the input labels at once, so a changed voxel can end up apart
    from the cell whose label it took (a one-voxel island), as in a noisy watershed.

    Parameters
    ----------
    labels : (Z, Y, X) integer array_like
    fraction : float
        Probability, in [0, 1], that a boundary voxel changes.
    background : int
        Label of no cell: background voxels never change and no voxel takes this label.
    seed : int

    Returns
    -------
    new_labels : (Z, Y, X) ndarray, the dtype of ``labels``
    record : pandas.DataFrame
        One row per cell label that lost or gained voxels: ``label``, ``lost``, ``gained``
        (voxels); ``attrs["voxels_changed"]`` the total.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.repeat(np.array([1, 1, 1, 2, 2, 2]), 4).reshape(1, 6, 4)
    >>> b, rec = boundary_noise(a, 1.0, seed=0)
    >>> int((b != a).sum()), rec.attrs["voxels_changed"]
    (8, 8)
    """
    a = _as_labels(labels)
    f = _check_fraction(fraction)
    rng = np.random.default_rng(seed)
    nbs = _neighbours(a)
    cell = a != background
    diff = np.stack([(n != a) & (n != background) & cell for n in nbs])  # (6, Z, Y, X)
    count = diff.sum(axis=0)
    pick = (count > 0) & (rng.random(a.shape) < f)
    idx = np.nonzero(pick)
    d_sel = diff[(slice(None),) + idx]  # (6, M)
    r = np.floor(rng.random(d_sel.shape[1]) * count[idx]).astype(np.int64)
    which = np.argmax(np.cumsum(d_sel, axis=0) > r, axis=0)  # the (r+1)-th differing neighbour
    new = np.stack([n[idx] for n in nbs])[which, np.arange(d_sel.shape[1])]
    out = a.copy()
    old = out[idx]
    out[idx] = new
    lost = pd.Series(old.astype(np.int64)).value_counts()
    gained = pd.Series(new.astype(np.int64)).value_counts()
    rec = pd.DataFrame({"lost": lost, "gained": gained}).fillna(0).astype(np.int64)
    rec = rec.rename_axis("label").reset_index().sort_values("label", ignore_index=True)
    rec.attrs["voxels_changed"] = int(len(old))
    return out, rec


def _centroids(a: np.ndarray, chosen: np.ndarray):
    """Voxel indices of the chosen labels, their label index into ``chosen`` and the centroids."""
    mask = np.isin(a, chosen)
    zyx = np.stack(np.nonzero(mask), axis=1).astype(float)
    which = np.searchsorted(chosen, a[mask])
    n = np.bincount(which, minlength=len(chosen)).astype(float)
    c = np.stack([np.bincount(which, weights=zyx[:, d], minlength=len(chosen)) for d in range(3)], axis=1)
    return mask, zyx, which, c / np.maximum(n, 1)[:, None]


def split_cells(labels, fraction: float, *, background: int = 0, seed: int = 0):
    """Over-segmentation: a random ``fraction`` of the cells are cut in two by a plane through
    their centroid, with a random (isotropic, in voxel index space) normal; the voxels on the
    positive side get a new label (the largest label + 1, + 2, ...).

    A plane through the centroid leaves at least (3/4)^3 = 42 % of a convex cell on either side
    (Grünbaum), so both halves are roughly half a cell.

    Parameters
    ----------
    labels : (Z, Y, X) integer array_like
    fraction : float
        Fraction, in [0, 1], of the cell labels (not ``background``) to split.
    background : int
    seed : int

    Returns
    -------
    new_labels : (Z, Y, X) ndarray
        The dtype of ``labels``, or int64 where the new labels do not fit.
    record : pandas.DataFrame
        One row per split cell: ``label`` (the part that keeps it), ``new_label``, the plane's
        unit normal ``normal_z, normal_y, normal_x`` (voxel index space) and the voxels of each
        part ``voxels_kept, voxels_new``. Cells too small for a cut to leave voxels on both
        sides are left whole and not recorded.

    Examples
    --------
    >>> import numpy as np
    >>> b, rec = split_cells(np.ones((8, 8, 8), np.int32), 1.0, seed=1)
    >>> sorted(np.unique(b).tolist()), rec[["label", "new_label"]].values.tolist()
    ([1, 2], [[1, 2]])
    """
    a = _as_labels(labels)
    f = _check_fraction(fraction)
    rng = np.random.default_rng(seed)
    cells = _cell_labels(a, background)
    n_split = int(round(f * len(cells)))
    chosen = np.sort(rng.choice(cells, size=n_split, replace=False)) if n_split else cells[:0]
    normal = rng.normal(size=(len(chosen), 3))
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    top = int(a.max()) if a.size else 0
    new_label = top + 1 + np.arange(len(chosen))
    out = _room_for(a, top + len(chosen))
    if not len(chosen):
        return out, _split_record(chosen, chosen, normal, chosen, chosen)
    mask, zyx, which, c = _centroids(a, chosen)
    side = np.einsum("ij,ij->i", zyx - c[which], normal[which]) > 0
    moved = np.bincount(which[side], minlength=len(chosen))
    total = np.bincount(which, minlength=len(chosen))
    ok = (moved > 0) & (moved < total)
    # renumber the cells that really split so the new labels stay consecutive
    new_label = np.where(ok, top + np.cumsum(ok), 0)
    take = side & ok[which]
    vals = out[mask]
    vals[take] = new_label[which[take]]
    out[mask] = vals
    return out, _split_record(chosen[ok], new_label[ok], normal[ok], (total - moved)[ok], moved[ok])


def _split_record(label, new_label, normal, kept, moved) -> pd.DataFrame:
    normal = np.asarray(normal, float).reshape(-1, 3)
    return pd.DataFrame({
        "label": np.asarray(label, np.int64), "new_label": np.asarray(new_label, np.int64),
        "normal_z": normal[:, 0], "normal_y": normal[:, 1], "normal_x": normal[:, 2],
        "voxels_kept": np.asarray(kept, np.int64), "voxels_new": np.asarray(moved, np.int64),
    })


def _pick_disjoint(pairs: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` pairs, in order, of which no label was taken by an earlier one (a loop
    over pairs, not voxels)."""
    used: set[int] = set()
    keep = []
    for k, (i, j) in enumerate(pairs.tolist()):
        if len(keep) == n:
            break
        if i in used or j in used:
            continue
        used.update((i, j))
        keep.append(k)
    return pairs[np.asarray(keep, dtype=np.int64)] if keep else pairs[:0]


def _relabel(a: np.ndarray, old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Copy of ``a`` with every voxel of label ``old[k]`` set to ``new[k]``."""
    out = a.copy()
    if not len(old):
        return out
    order = np.argsort(old)
    old, new = old[order], new[order]
    mask = np.isin(out, old)
    out[mask] = new[np.searchsorted(old, out[mask])]
    return out


def _pair_record(pairs: np.ndarray, first: str, second: str) -> pd.DataFrame:
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    return pd.DataFrame({first: pairs[:, 0], second: pairs[:, 1]})


def merge_cells(labels, fraction: float, *, types=None, background: int = 0, seed: int = 0):
    """Under-segmentation: a random ``fraction`` of the pairs of touching cells are merged into
    one label, the smaller one surviving; each label is merged at most once.

    Parameters
    ----------
    labels : (Z, Y, X) integer array_like
    fraction : float
        Fraction, in [0, 1], of the touching pairs (:func:`touching_pairs`) to merge; fewer are
        merged when too many pairs share labels.
    types : mapping label -> type, optional
        When given, only pairs of the same type are merged (a segmentation error does not
        cross a tissue boundary that a type image draws); labels without a type are never merged.
    background : int
    seed : int

    Returns
    -------
    new_labels : (Z, Y, X) ndarray, the dtype of ``labels``
    record : pandas.DataFrame
        One row per merge: ``label`` (surviving, the smaller) and ``removed``.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[[1, 1, 2, 2, 3, 3]]])
    >>> b, rec = merge_cells(a, 0.5, seed=0)
    >>> len(rec), len(np.unique(b))
    (1, 2)
    """
    a = _as_labels(labels)
    f = _check_fraction(fraction)
    rng = np.random.default_rng(seed)
    pairs = touching_pairs(a, background=background)
    if types is not None:
        t = pd.Series(dict(types))
        ti = t.reindex(pairs[:, 0]).to_numpy()
        tj = t.reindex(pairs[:, 1]).to_numpy()
        same = pd.notna(ti) & pd.notna(tj)
        same[same] = ti[same] == tj[same]
        pairs = pairs[same]
    n_merge = int(round(f * len(pairs)))
    merged = _pick_disjoint(pairs[rng.permutation(len(pairs))], n_merge)
    merged = merged[np.argsort(merged[:, 0])] if len(merged) else merged
    return _relabel(a, merged[:, 1], merged[:, 0]), _pair_record(merged, "label", "removed")


def reuse_labels(labels, fraction: float, *, background: int = 0, seed: int = 0):
    """Label collisions: a random ``fraction`` of the cells take the label of another cell that
    they do not touch, so one label covers two separate cells (as when tiles segmented
    apart are stitched with overlapping label ranges). The smaller label is kept.

    Parameters
    ----------
    labels : (Z, Y, X) integer array_like
    fraction : float
        Fraction, in [0, 1], of the cell labels to give up their own label; each label takes
        part in at most one collision.
    background : int
    seed : int

    Returns
    -------
    new_labels : (Z, Y, X) ndarray, the dtype of ``labels``
    record : pandas.DataFrame
        One row per collision: ``label`` (kept, now in two pieces), ``removed``, and the voxels
        of each cell, ``voxels_label`` and ``voxels_removed`` (a cell cut by the image border
        can show only a sliver, too small to tell from a stray fragment).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[[1, 1, 2, 2, 3, 3]]])
    >>> b, rec = reuse_labels(a, 0.34, seed=0)
    >>> rec[["label", "removed"]].values.tolist(), b.ravel().tolist()
    ([[1, 3]], [1, 1, 2, 2, 1, 1])
    """
    a = _as_labels(labels)
    f = _check_fraction(fraction)
    rng = np.random.default_rng(seed)
    cells = _cell_labels(a, background)
    n_reuse = int(round(f * len(cells)))
    if n_reuse == 0 or len(cells) < 3:
        rec = _pair_record(np.zeros((0, 2)), "label", "removed")
        return a.copy(), rec.assign(voxels_label=rec["label"], voxels_removed=rec["label"])
    touching = set(map(tuple, touching_pairs(a, background=background).tolist()))
    # candidate partners: a random shuffle of all cells, paired off in order, touching pairs skipped
    order = rng.permutation(cells)
    cand = np.stack([order, np.roll(order, -1 - int(rng.integers(len(cells) - 1)))], axis=1)
    cand = np.sort(cand, axis=1)
    apart = np.array([(int(i), int(j)) not in touching and i != j for i, j in cand], dtype=bool)
    chosen = _pick_disjoint(cand[apart], n_reuse)
    chosen = chosen[np.argsort(chosen[:, 0])] if len(chosen) else chosen
    rec = _pair_record(chosen, "label", "removed")
    u, n = np.unique(a, return_counts=True)
    rec["voxels_label"] = n[np.searchsorted(u, rec["label"])] if len(rec) else 0
    rec["voxels_removed"] = n[np.searchsorted(u, rec["removed"])] if len(rec) else 0
    return _relabel(a, chosen[:, 1], chosen[:, 0]), rec


def crop(labels, keep=(1.0, 0.75, 0.75), *, offset=None):
    """A finite field of view: the sub-block that keeps a fraction of the volume along z, y, x.

    A rasterised periodic tessellation (:func:`hitgeom.data.rasterize`) wraps around: a cell
    at one face continues at the opposite one, and appears in two pieces. A block that keeps
    less than the whole along an axis, away from both faces, has no such cells; keep 1.0 only
    along an axis that is not periodic.

    Parameters
    ----------
    labels : (Z, Y, X) array_like
        Any array that supports slicing (numpy, zarr, h5py); only the block is read.
    keep : (3,) float
        Fraction of the voxels kept along z, y, x, each in (0, 1].
    offset : (3,) int, optional
        First voxel (z, y, x) of the block; default centred.

    Returns
    -------
    block : ndarray
        A copy, the dtype of ``labels``.
    record : dict
        ``offset`` and ``shape`` of the block, in voxels.

    Examples
    --------
    >>> import numpy as np
    >>> b, rec = crop(np.zeros((4, 8, 8), np.int32))
    >>> b.shape, rec["offset"]
    ((4, 6, 6), (0, 1, 1))
    """
    shape = tuple(int(s) for s in labels.shape)
    if len(shape) != 3:
        raise ValueError(f"labels must be a 3D volume (z, y, x); got shape {shape}")
    k = np.broadcast_to(np.asarray(keep, float), (3,))
    if np.any(k <= 0) or np.any(k > 1):
        raise ValueError(f"keep must be three fractions in (0, 1]; got {np.asarray(keep).tolist()}")
    size = [max(1, int(round(kd * n))) for kd, n in zip(k, shape)]
    if offset is None:
        start = [(n - s) // 2 for n, s in zip(shape, size)]
    else:
        start = [int(o) for o in np.broadcast_to(np.asarray(offset), (3,))]
        bad = [d for d in range(3) if start[d] < 0 or start[d] + size[d] > shape[d]]
        if bad:
            raise ValueError(f"offset {start} with block {size} does not fit in shape {shape}")
    sl = tuple(slice(s0, s0 + s) for s0, s in zip(start, size))
    return np.array(labels[sl]), {"offset": tuple(start), "shape": tuple(size)}
