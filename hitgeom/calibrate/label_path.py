"""The calibration seen through the label path: its snapshots rasterised at a stack's resolution.

A segmented stack is not an exact tessellation: facets smaller than a voxel face vanish,
surfaces are staircases, cells on the stack's faces are cut. Rather than compare a stack with
the calibration's exact signatures plus an error term, every calibration snapshot (the
``work/RUN_ID/snapshot_K.npz`` states a table keeps) is rasterised at the stack's own
resolution (in-plane voxels per l0 and z anisotropy), measured by the same code with the same
flagging rules (:func:`hitgeom.measure.from_labels`), and aggregated into a table of the same
form as the exact one: the voxelisation's bias and scatter are then part of the calibration
curves.

Voxelisation depends on how an interface lies in the voxel grid: facets on a staircase at 45
degrees look unlike facets in a grid plane (measured on one relaxed bilayer at 12 voxels per
l0, z 2x: the mean observable heterotypic facet area reads 0.93 l0^2 with the interface
normal along z and 0.35 l0^2 along (1, 1, 1)). So every snapshot is rasterised as a finite
field of view of its periodic tissue (:func:`hitgeom.data.rasterize_view`) with the interface
normal along each orientation of a small basis covering the grid's symmetry: z, (1, 0, 1),
(1, 1, 1) for isotropic voxels (cubic symmetry); z, (1, 0, 1), (1, 1, sqrt 2), x, (1, 1, 0) with
a distinct z spacing (tetragonal symmetry). A stack is compared, snapshot by snapshot, with the
mixture of the orientations weighted by the fraction of its interface cells whose local
interface normal lies nearest each of them (:func:`orientation_weights`): a flat interface in
the xy plane takes the z view alone, a sphere all of them.

Measured snapshots are cached per resolution in the user's cache directory
(``$HITGEOM_CACHE``, else ``$XDG_CACHE_HOME/hitgeom``, else ``~/.cache/hitgeom``), one file per
calibration run, so an interrupted computation resumes; tables shipped with hitgeom carry the
resolutions of the bundled example precomputed (``label_path/`` in the table directory).
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._atomic import write_text_atomic
from .runner import SIGNATURES, stored_states
from .table import CalibrationTable, aggregate

#: version of the label-path measurement: bump when what it measures changes, so caches of
#: another version are not read
LABEL_PATH_FORMAT = 3
#: resolutions are rounded to this ladder of in-plane voxels per l0: 12 * 2^(k / 8), steps of 9 %
LADDER_BASE, LADDER_STEPS = 12.0, 8
#: z anisotropy is rounded to multiples of this
Z_STEP = 0.25
#: below this many voxels per l0 along any axis a cell is not resolved: no estimate
MIN_VOXELS_PER_L0 = 2.0
#: above this many in-plane voxels per l0 a calibration not yet cached is not computed: the
#: cost grows as the cube of the resolution (~10 minutes on 2 cores at 12), and a cell is
#: measured as well after downsampling
MAX_VOXELS_PER_L0 = 17.0
#: below this many along any axis cell shapes are coarse: the estimate warns that it is
#: imprecise (6 voxels per l0 with z 3x, 2 in z: 95 % intervals ~18x wide, docs/validation.md)
COARSE_VOXELS_PER_L0 = 3.0
#: the field of view is centred this fraction of the box above the box centre along the
#: bilayer's normal, so that both interfaces lie inside the stack
SHIFT = 0.25
COUNTS = ("n_cells", "n_interface_cells", "n_bulk_cells", "n_heterotypic_facets")
#: interface normals (in the stack's x, y, z frame) at which every snapshot is measured
ORIENTATIONS_CUBIC = {"z": (0.0, 0.0, 1.0), "xz": (1.0, 0.0, 1.0), "xyz": (1.0, 1.0, 1.0)}
ORIENTATIONS_TETRAGONAL = {"z": (0.0, 0.0, 1.0), "xz": (1.0, 0.0, 1.0), "xyz": (1.0, 1.0, np.sqrt(2.0)),
                           "x": (1.0, 0.0, 0.0), "xy": (1.0, 1.0, 0.0)}


@dataclass(frozen=True)
class Resolution:
    """How finely a label volume resolves its cells.

    Attributes
    ----------
    voxels_per_l0 : float
        In-plane voxels per cell length l0 (l0 / sqrt(dy dx)).
    z_factor : float
        z spacing over the in-plane spacing (dz / sqrt(dy dx)).
    smoothing : int
        Passes of the majority filter applied to the labels before measuring.
    """

    voxels_per_l0: float
    z_factor: float = 1.0
    smoothing: int = 0

    @classmethod
    def of(cls, tissue) -> "Resolution":
        """The resolution of a tissue measured on a label volume (``tissue.spacing`` in its
        unit, ``tissue.l0``)."""
        if tissue.spacing is None:
            raise ValueError("the tissue was not measured on a label volume: it has no voxel spacing")
        dz, dy, dx = (float(v) for v in tissue.spacing)
        dxy = float(np.sqrt(dy * dx))
        return cls(tissue.l0 / dxy, dz / dxy, int(tissue.measurement.get("smoothing", 0)))

    @property
    def anisotropic(self) -> bool:
        return abs(self.z_factor - 1.0) > Z_STEP / 2

    @property
    def orientations(self) -> dict:
        """Name -> interface normal of the views measured at this resolution."""
        return ORIENTATIONS_TETRAGONAL if self.anisotropic else ORIENTATIONS_CUBIC

    @property
    def voxels_per_l0_z(self) -> float:
        return self.voxels_per_l0 / self.z_factor

    def rounded(self) -> "Resolution":
        """The resolution on the cache's ladder nearest this one."""
        k = np.round(LADDER_STEPS * np.log2(self.voxels_per_l0 / LADDER_BASE))
        v = float(np.round(LADDER_BASE * 2.0 ** (k / LADDER_STEPS), 3))
        z = float(max(Z_STEP, np.round(self.z_factor / Z_STEP) * Z_STEP))
        return Resolution(v, z, self.smoothing)

    def check(self) -> None:
        """Refuse a resolution at which cells are not resolved (one-line ValueError)."""
        if min(self.voxels_per_l0, self.voxels_per_l0_z) < MIN_VOXELS_PER_L0:
            raise ValueError(
                f"the stack resolves a cell with {self.voxels_per_l0:.1f} voxels in x/y and "
                f"{self.voxels_per_l0_z:.1f} in z per cell length l0: at least {MIN_VOXELS_PER_L0:g} "
                "along every axis are needed to measure cell shapes; image at a finer resolution")

    @property
    def coarse(self) -> bool:
        """Fewer than :data:`COARSE_VOXELS_PER_L0` voxels per l0 along some axis."""
        return min(self.voxels_per_l0, self.voxels_per_l0_z) < COARSE_VOXELS_PER_L0

    def key(self) -> str:
        return f"v{self.voxels_per_l0:.3f}_z{self.z_factor:.2f}_s{self.smoothing}"


def cache_dir() -> Path:
    """The user cache directory of hitgeom."""
    env = os.environ.get("HITGEOM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME")
    return (Path(base) if base else Path.home() / ".cache") / "hitgeom"


def table_fingerprint(table: CalibrationTable) -> str:
    """A short hash of the table's runs (ids and seeds), naming its caches."""
    ids = table.runs[["run_id", "seed"]].astype(str).agg(":".join, axis=1).sort_values()
    return hashlib.sha256("\n".join(ids).encode()).hexdigest()[:16]


def _reduced(n, anisotropic: bool) -> np.ndarray:
    """Normals mapped to the voxel grid's symmetry: absolute components, x and y sorted (and z
    with them for cubic voxels), unit length."""
    a = np.abs(np.atleast_2d(np.asarray(n, float)))
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    if anisotropic:
        xy = np.sort(a[:, :2], axis=1)
        return np.column_stack([xy, a[:, 2]])
    return np.sort(a, axis=1)


def orientation_weights(normals, resolution: "Resolution") -> dict:
    """Fraction of ``normals`` (M, 3) nearest each of ``resolution.orientations`` (up to the
    grid's symmetry); an empty set of normals counts as an interface in the xy plane."""
    names = list(resolution.orientations)
    n = np.asarray(normals, float).reshape(-1, 3)
    n = n[np.isfinite(n).all(axis=1) & (np.linalg.norm(n, axis=1) > 0)]
    if len(n) == 0:
        return {k: float(k == "z") for k in names}
    basis = _reduced([resolution.orientations[k] for k in names], resolution.anisotropic)
    nearest = np.argmax(_reduced(n, resolution.anisotropic) @ basis.T, axis=1)
    frac = np.bincount(nearest, minlength=len(names)) / len(n)
    return {k: float(f) for k, f in zip(names, frac)}


def measure_rasterised(positions, types, box, resolution: Resolution, orientation: str = "z") -> dict:
    """The scalar signatures of a periodic bilayer state seen as a label stack at
    ``resolution`` with its interface normal along ``orientation`` (a key of
    ``resolution.orientations``).

    The field of view is a finite stack of the box's size, centred :data:`SHIFT` of the box
    above its centre along the bilayer's normal (so both interfaces lie inside), cut from the
    periodic tissue at that angle: cells on the stack's faces are cut, as in any image.
    """
    from .. import data, measure

    if orientation not in resolution.orientations:
        raise ValueError(f"orientation must be one of {', '.join(resolution.orientations)}; got {orientation!r}")
    b = np.broadcast_to(np.asarray(box, float), (3,)).copy()
    labels, spacing, cells = data.rasterize_view(
        positions, b, normal=resolution.orientations[orientation], voxels_per_l0=resolution.voxels_per_l0,
        z_factor=resolution.z_factor, centre=b / 2 + np.array([0.0, 0.0, SHIFT]) * b)
    names = np.array(["A", "B"])[np.asarray(types, int)[cells]]
    tmap = pd.Series(names, index=np.arange(1, len(cells) + 1))
    # quality control flags no cell of a clean rasterised stack (0 of 3891 checks,
    # docs/measure.md) and costs as much as the measurement itself: left out here
    tissue = measure.from_labels(labels, spacing, types=tmap, unit="l0", smoothing=resolution.smoothing,
                                 quality=False)
    summ = measure.summary(tissue, n_boot=0)
    row = {k: summ[k]["value"] for k in SIGNATURES}
    meta = summ["_meta"]
    row.update({"n_cells": meta["n_cells"], "n_interface_cells": meta["n_interface_cells"],
                "n_bulk_cells": meta["n_bulk_cells"], "n_heterotypic_facets": summ["facet_fraction_below_min"]["n"]})
    return row


def _snapshot_files(table_dir: Path, run_id: str) -> list[Path]:
    return stored_states(table_dir / "work" / run_id)


def _measure_run(table_dir: str, run_id: str, resolution: Resolution, out: str) -> str:
    """Measure every snapshot of one run in every orientation; store them in ``out`` (one task)."""
    target = Path(out)
    if target.exists():
        return out
    rows = []
    for f in _snapshot_files(Path(table_dir), run_id):
        k = int(f.stem.split("_")[1])
        with np.load(f) as d:
            pos, types, box = d["positions"], d["types"], d["box"]
        for name in resolution.orientations:
            rows.append({"run_id": run_id, "snapshot": k, "orientation": name,
                         **measure_rasterised(pos, types, box, resolution, name)})
    target.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(target, json.dumps(rows, default=float))
    return out


def _cache_root(table, table_dir: Path, resolution: Resolution, cache) -> Path:
    sub = f"label_path/v{LABEL_PATH_FORMAT}/{table_fingerprint(table)}/{resolution.key()}"
    shipped = Path(table_dir) / sub
    return shipped if (shipped / "complete").exists() else Path(cache or cache_dir()) / sub


def is_cached(table: CalibrationTable, table_dir, resolution: Resolution, *, cache=None) -> bool:
    """Whether the label-path calibration at ``resolution`` is computed already (shipped or cached)."""
    return (_cache_root(table, table_dir, resolution, cache) / "complete").exists()


def label_path_snapshots(table: CalibrationTable, table_dir, resolution: Resolution, *, scheduler=None,
                         n_workers: int | None = None, progress: bool = True, cache=None) -> pd.DataFrame:
    """The calibration snapshots measured through the label path at ``resolution``.

    Parameters
    ----------
    table : CalibrationTable
    table_dir : path
        Its directory (holding ``work/RUN_ID/snapshot_K.npz``).
    resolution : Resolution
        Used as given (round it with :meth:`Resolution.rounded` to share caches).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address or client; default a local cluster (one worker per core).
    n_workers : int, optional
    progress : bool
        A progress bar of runs measured, with ETA.
    cache : path, optional
        Cache directory (default :func:`cache_dir`).

    Returns
    -------
    DataFrame
        One row per run, snapshot and orientation: the table's grid columns and the signatures.

    Raises
    ------
    ValueError
        When the table keeps no snapshot states to rasterise.
    """
    table_dir = Path(table_dir)
    root = _cache_root(table, table_dir, resolution, cache)
    run_ids = table.runs["run_id"].tolist()
    missing = [r for r in run_ids if not _snapshot_files(table_dir, r)]
    if missing:
        raise ValueError(f"{table_dir} keeps no snapshot states for {len(missing)} run(s) (e.g. {missing[0]}): "
                         "a label-path calibration needs them; regenerate the table with `hitgeom calibrate` "
                         "(it keeps them)")
    todo = [r for r in run_ids if not (root / f"{r}.json").exists()]
    if todo:
        _run_tasks(str(table_dir), todo, resolution, root, scheduler, n_workers, progress)
        (root / "complete").touch()
    rows = [row for r in run_ids for row in json.loads((root / f"{r}.json").read_text())]
    meas = pd.DataFrame(rows)
    cols = ["run_id", "s0", "sigma", "replicate", "seed", "n"] + (["settled"] if "settled" in table.runs else [])
    return table.runs[cols].merge(meas, on="run_id", how="right")


def _run_tasks(table_dir, todo, resolution, root, scheduler, n_workers, progress):
    from .tasks import run_tasks

    keys = [f"hitgeom-labelpath-{resolution.key()}-{r}" for r in todo]
    failed = run_tasks(_measure_one, [(r, str(root / f"{r}.json")) for r in todo], keys=keys,
                       kwargs={"table_dir": table_dir, "resolution": resolution}, scheduler=scheduler,
                       n_workers=n_workers, progress=progress, unit="run",
                       desc=f"calibration at {resolution.voxels_per_l0:g} vox/l0, z {resolution.z_factor:g}x",
                       inline=len(todo) <= 2 and scheduler is None)  # not worth a cluster
    if failed:
        key, why = next(iter(failed.items()))
        raise ValueError(f"{len(failed)} label-path measurement(s) failed, e.g. {key}: {why}")


def _measure_one(item, *, table_dir, resolution):
    run_id, out = item
    return _measure_run(table_dir, run_id, resolution, out)


def mix_orientations(snapshots: pd.DataFrame, weights: dict, signatures=SIGNATURES) -> pd.DataFrame:
    """Per run and snapshot, the signatures of each orientation weighted by ``weights``
    (orientation -> weight; normalised over the orientations present)."""
    keys = ["run_id", "snapshot"]
    present = [k for k in weights if weights[k] > 0 and (snapshots["orientation"] == k).any()]
    if not present:
        raise ValueError("no measured orientation has a weight")
    total = sum(weights[k] for k in present)
    parts = {k: snapshots[snapshots["orientation"] == k].set_index(keys).sort_index() for k in present}
    first = parts[present[0]]
    out = first.copy()
    cols = [c for c in (*signatures, *COUNTS) if c in first.columns]
    acc = np.zeros((len(first), len(cols)))
    for k in present:
        acc += weights[k] / total * parts[k].loc[first.index, cols].to_numpy(float)
    out[cols] = acc
    return out.reset_index().drop(columns="orientation")


def label_path_table(table: CalibrationTable, table_dir, resolution: Resolution, *, weights: dict | None = None,
                     **kwargs) -> CalibrationTable:
    """The calibration table as a label volume at ``resolution`` would show it.

    ``weights`` (orientation -> weight, :func:`orientation_weights` of the stack's interface
    normals) mixes the orientations; default the z view alone (a flat interface in the xy
    plane). Other keywords go to :func:`label_path_snapshots`.
    """
    weights = weights or {"z": 1.0}
    snaps = mix_orientations(label_path_snapshots(table, table_dir, resolution, **kwargs), weights)
    meta = {**table.meta, "label_path": {"voxels_per_l0": resolution.voxels_per_l0,
                                         "z_factor": resolution.z_factor, "smoothing": resolution.smoothing,
                                         "orientation_weights": {k: float(v) for k, v in weights.items()},
                                         "format": LABEL_PATH_FORMAT}}
    return CalibrationTable(snapshots=snaps, runs=table.runs, aggregate=aggregate(snaps), meta=meta,
                            path=table.path)
