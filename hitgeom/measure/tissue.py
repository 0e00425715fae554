"""One representation of a tissue, whatever its source: a table of cells and a table of facets."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

CELL_COLUMNS = ["label", "type", "x", "y", "z", "volume", "area",
                "gxx", "gyy", "gzz", "gxy", "gxz", "gyz", "cut", "background"]
FACET_COLUMNS = ["i", "j", "area", "x", "y", "z", "nx", "ny", "nz"]
#: fewest whole cells (not cut, not touching background) whose mean volume defines l0
MIN_L0_CELLS = 10


@dataclass(frozen=True)
class Tissue:
    """Cells and the facets between them, in physical units.

    Attributes
    ----------
    cells : pandas.DataFrame
        One row per cell: ``label``; ``type`` (any string, exactly two types take part in an
        interface); centroid ``x, y, z``; ``volume``; surface ``area``; the second-moment
        (gyration) tensor per unit volume ``gxx .. gyz`` (length^2); flags ``cut`` (touches the
        image border) and ``background`` (touches label 0). Flagged cells are measured but left
        out of interface and bulk statistics.
    facets : pandas.DataFrame
        One row per contact between two cells: labels ``i < j``; ``area``; centroid ``x, y, z``;
        unit normal ``nx, ny, nz`` pointing from i to j.
    box : (3,) ndarray or None
        Periodic box (x, y, z) for a simulated tissue; None for an image.
    types : tuple of two str
        The two interface types, in the order that orients normals (from ``types[0]`` to
        ``types[1]``).
    unit : str
        Length unit of every length in the tables ("l0" for simulations, "um" for microscopy).
    spacing : (3,) ndarray or None
        Voxel size (dz, dy, dx) in ``unit`` for a tissue measured on a label volume; None
        otherwise. An estimate uses it to compare the tissue with calibration signatures
        measured at the same resolution.
    source : str
        What the tissue was measured on: "tessellation" (exact), "labels" or "mesh".
    measurement : dict
        How it was measured (for a label volume: ``smoothing`` passes, ``background``,
        ``shape_zyx``), so that a calibration can be measured the same way.

    Notes
    -----
    Every signature is dimensionless or in units of the tissue's own cell length :attr:`l0`,
    so a tissue measured in nanometres, micrometres or l0 gives the same signatures.
    """

    cells: pd.DataFrame
    facets: pd.DataFrame
    box: np.ndarray | None
    types: tuple[str, str]
    unit: str = "l0"
    spacing: np.ndarray | None = None
    source: str = "tessellation"
    measurement: dict = field(default_factory=dict)

    def __post_init__(self):
        missing = [c for c in CELL_COLUMNS if c not in self.cells.columns]
        if missing:
            raise ValueError(f"the cell table lacks column(s) {', '.join(missing)}")
        missing = [c for c in FACET_COLUMNS if c not in self.facets.columns]
        if missing:
            raise ValueError(f"the facet table lacks column(s) {', '.join(missing)}")
        present = sorted(set(self.cells["type"].astype(str)))
        if len(present) < 2:
            only = present[0] if present else "none"
            raise ValueError(
                f"the tissue has one cell type only ({only}): signatures of an interface need two; "
                "check the type map"
            )
        if len(self.types) != 2 or set(self.types) - set(present):
            raise ValueError(f"types must name two of the tissue's types {present}; got {self.types}")

    # ------------------------------------------------------------------ helpers
    @property
    def l0(self) -> float:
        """Characteristic cell length (mean cell volume)^(1/3), in ``unit``.

        The mean is over the cells that are whole: cells cut by the image border (whose
        measured volume is a part of the cell's) and cells flagged by quality control are left
        out, unless fewer than :data:`MIN_L0_CELLS` cells remain, when every cell counts.
        (Large cells are cut more often than small ones, but on 75 % and 50 % crops of twelve
        Poisson-Voronoi tissues, whose cell volumes vary most, the whole cells' l0 is off by
        -0.06 % and -0.5 % on average, standard errors 0.55 % and 1.0 %: docs/measure.md.)
        """
        c = self.cells
        v = c["volume"].to_numpy(float)
        whole = ~c["cut"].to_numpy(bool)
        if "flagged" in c.columns:
            whole &= ~c["flagged"].to_numpy(bool)
        if whole.sum() >= MIN_L0_CELLS:
            v = v[whole]
        return float(np.mean(v)) ** (1.0 / 3.0)

    def delta(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """b - a, with the minimum image in a periodic box."""
        d = np.asarray(b, float) - np.asarray(a, float)
        if self.box is not None:
            d = d - self.box * np.round(d / self.box)
        return d

    @property
    def positions(self) -> np.ndarray:
        """(n_cells, 3) cell centroids ``x, y, z`` in ``unit``."""
        return self.cells[["x", "y", "z"]].to_numpy(float)

    @property
    def gyration_tensors(self) -> np.ndarray:
        """(n_cells, 3, 3) second-moment tensors per unit volume about the centroids (``unit``^2),
        from ``gxx .. gyz``."""
        c = self.cells
        g = np.empty((len(c), 3, 3))
        for (a, b), name in {(0, 0): "gxx", (1, 1): "gyy", (2, 2): "gzz", (0, 1): "gxy",
                             (0, 2): "gxz", (1, 2): "gyz"}.items():
            g[:, a, b] = g[:, b, a] = c[name].to_numpy(float)
        return g

    @property
    def type_codes(self) -> np.ndarray:
        """Per cell: 0 for types[0], 1 for types[1], -1 for any other type."""
        t = self.cells["type"].astype(str).to_numpy()
        return np.where(t == self.types[0], 0, np.where(t == self.types[1], 1, -1))

    @property
    def facet_index(self) -> tuple[np.ndarray, np.ndarray]:
        """Row positions (in ``cells``) of every facet's two cells."""
        pos = pd.Series(np.arange(len(self.cells)), index=self.cells["label"].to_numpy())
        return pos.loc[self.facets["i"].to_numpy()].to_numpy(), pos.loc[self.facets["j"].to_numpy()].to_numpy()

    # ------------------------------------------------------------------ sources
    @classmethod
    def from_tessellation(cls, tess, types, type_names=("A", "B")) -> "Tissue":
        """An exact tissue from a periodic :class:`~hitgeom.geometry.Tessellation`.

        ``types`` are the cell types (N,) as 0/1 codes or as names; lengths are in the points'
        units (l0 for hitgeom's simulations).
        """
        t = np.asarray(types)
        if t.shape != (tess.n_cells,):
            raise ValueError(f"types must have one entry per cell ({tess.n_cells}); got shape {t.shape}")
        if np.issubdtype(t.dtype, np.integer):
            names = np.asarray(type_names, dtype=object)[t]
        else:
            names = t.astype(str)
        c, g = tess.centroids, tess.gyration_tensors
        cells = pd.DataFrame({
            "label": np.arange(tess.n_cells), "type": names,
            "x": c[:, 0], "y": c[:, 1], "z": c[:, 2], "volume": tess.volumes, "area": tess.areas,
            "gxx": g[:, 0, 0], "gyy": g[:, 1, 1], "gzz": g[:, 2, 2],
            "gxy": g[:, 0, 1], "gxz": g[:, 0, 2], "gyz": g[:, 1, 2],
            "cut": False, "background": False,
        })
        keep = ~tess.facet_zero_area & (tess.facet_pairs[:, 0] != tess.facet_pairs[:, 1])
        fc, fn = tess.facet_centroids[keep], tess.facet_normals[keep]
        facets = pd.DataFrame({
            "i": tess.facet_pairs[keep, 0], "j": tess.facet_pairs[keep, 1],
            "area": tess.facet_areas[keep],
            "x": fc[:, 0], "y": fc[:, 1], "z": fc[:, 2], "nx": fn[:, 0], "ny": fn[:, 1], "nz": fn[:, 2],
        })
        present = [n for n in type_names if n in set(names)] if np.issubdtype(t.dtype, np.integer) \
            else sorted(set(names))
        return cls(cells=cells, facets=facets, box=np.asarray(tess.box, float).copy(),
                   types=tuple(present[:2]) if len(present) >= 2 else tuple(present), unit="l0")
