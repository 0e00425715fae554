"""Test systems and bundled data: lattices and random points at unit mean cell volume, and the
data files shipped with hitgeom (:func:`bundled`, :func:`path`)."""

from __future__ import annotations

from pathlib import Path

from .defects import boundary_noise, crop, merge_cells, reuse_labels, split_cells, touching_pairs
from .lattices import bcc, fcc, hcp, hexagonal_prisms, random_points, simple_cubic
from .raster import rasterize, rasterize_view, rotation_to

_FILES = Path(__file__).parent / "files"

#: name -> one-line description of every bundled data file
BUNDLED = {
    "plantseg_sample_ovule.h5": "segmented Arabidopsis ovule, 32x128x128 labels, 50 cells, "
    "spacing (0.235, 0.15, 0.15) um (PlantSeg, MIT)",
    "example_stack.ome.tif": "simulated bilayer (N = 512, sigma = 0.8, s0 = 5.55) seen as a finite field of view at "
    "12 voxels per l0, z spacing 2x, l0 = 7.3 um: 48x96x96 uint16 labels, spacing in um (hitgeom; recipe in "
    "sim/example/)",
    "example_types.csv": "label,type of example_stack.ome.tif (A below, B above the interfaces), and the simulated "
    "cell each label shows",
    "label_systematics.json": "voxelisation error of each signature on the label path "
    "(benchmarks/label_systematics.py)",
    "activity_systematics.json": "covariance of what an activity other than the calibration's does to the "
    "signatures, at the tensions measured (benchmarks/activity_systematics.py)",
}


def path(name: str) -> Path:
    """Path of a bundled data file (see :data:`BUNDLED`)."""
    if name not in BUNDLED:
        raise ValueError(f"no bundled data file {name!r}; available: {', '.join(sorted(BUNDLED))}")
    return _FILES / name


def bundled() -> dict[str, Path]:
    """All bundled data files, name -> path."""
    return {name: _FILES / name for name in BUNDLED}


__all__ = [
    "BUNDLED", "bcc", "boundary_noise", "bundled", "crop", "fcc", "hcp", "hexagonal_prisms", "merge_cells",
    "path", "random_points", "rasterize", "rasterize_view", "reuse_labels", "rotation_to", "simple_cubic", "split_cells", "touching_pairs",
]
