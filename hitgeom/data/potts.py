"""Bilayer tissues of another mechanics: a cellular Potts model with differential adhesion.

The tissues hitgeom is calibrated on are Voronoi tessellations of self-propelled points. A
cellular Potts model (CPM) is the most used alternative: cells are domains of lattice sites,
the energy is a contact energy per bond between unlike sites plus a volume constraint, and the
lattice evolves by Metropolis copy attempts. A heterotypic contact energy ``J_AB = J + delta``
above the homotypic ``J_AA = J_BB = J`` is a heterotypic interfacial tension (per bond
``delta``, in the temperature's units), made by a different mechanics than the Voronoi model's.

The engine is `glazier <https://pypi.org/project/glazier/>`_ (a Rust CPM engine; MIT or
Apache-2.0), an optional extra: ``pip install 'hitgeom[potts]'``.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
from skimage.measure import label as measure_label

from ..measure.smoothing import majority_filter

#: the default physical size of one lattice site (um); a cell of 1000 sites is then 7 um across
UM_PER_SITE = 0.7
#: majority-filter passes that stand for imaging and segmentation: a CPM's boundaries fluctuate at
#: the lattice scale (isolated sites of one cell inside another), finer than a microscope resolves
#: and than a segmentation draws
IMAGING_PASSES = 3
#: pieces of a cell smaller than this fraction of the target volume are fragments, drawn as part of
#: the cell around them (:func:`absorb_fragments`)
FRAGMENT = 0.1


def absorb_fragments(labels, min_voxels: int) -> np.ndarray:
    """Labels whose connected pieces are all at least ``min_voxels``: smaller pieces (the
    fragments a Potts cell leaves behind, which a segmentation draws as part of the cell around
    them) are given the label of the nearest voxel outside them; labels renumbered 1 ... n.

    Parameters
    ----------
    labels : (Z, Y, X) integer ndarray
        One label per connected piece (as :func:`skimage.measure.label` gives).
    min_voxels : int
        The smallest piece kept as a cell of its own.
    """
    from scipy import ndimage as ndi
    from skimage.segmentation import relabel_sequential

    labels = np.asarray(labels)
    vol = np.bincount(labels.ravel())
    small = (vol < min_voxels)[labels]
    if small.any():
        _, idx = ndi.distance_transform_edt(small, return_indices=True)
        labels = labels[tuple(idx)]
    return relabel_sequential(labels)[0]


def _engine():
    try:
        from glazier import _native
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the cellular Potts tissues need the glazier engine: pip install 'hitgeom[potts]'") from exc
    return _native


def potts_description(delta: float, *, J: float = 4.0, temperature: float = 10.0, cells=(8, 8, 8),
                      side: int = 10, lambda_volume: float = 1.0, target_surface: float = 0.0, lambda_surface: float = 0.0,
                      max_activity: float = 0.0,
                      lambda_activity: float = 0.0, steps: int = 2000, seed: int = 0) -> dict:
    """The glazier description of a periodic CPM bilayer.

    Parameters
    ----------
    delta : float
        Heterotypic excess contact energy per bond, ``J_AB - J`` (temperature units).
    J : float
        Homotypic contact energy per bond, ``J_AA = J_BB``.
    temperature : float
        Metropolis fluctuation amplitude.
    cells : (3,) int
        Cells along x, y and z of the periodic box at the start (the lower half of the z layers
        are type A).
    side : int
        Side of each initial cubic cell in lattice sites (its target volume is ``side**3``).
    lambda_volume : float
        Strength of the volume constraint.
    target_surface, lambda_surface : float
        Surface constraint: target number of boundary bonds (a cube of 10 sites has 2880 with
        the 18-site neighbourhood) and its strength; zero leaves it out.
    max_activity, lambda_activity : float
        The Act-CPM's site memory (steps) and the strength of the persistence it gives
        (Niculescu, Textor & de Boer 2015): cells that protrude where they protruded before
        migrate, which keeps the tissue fluid. Zero leaves cells passive.
    steps : int
        Monte Carlo steps (one step is one copy attempt per site).
    seed : int
        Random seed of the engine.

    Returns
    -------
    dict
        A glazier Blueprint as a dict (JSON-serialisable). The medium (index 0) is absent from the
        confluent lattice; cells are kept connected.
    """
    if delta < -J:
        raise ValueError(f"delta = {delta} makes the heterotypic contact energy negative (J = {J})")
    nx, ny, nz = (int(c) for c in cells)
    if nz % 2:
        raise ValueError(f"cells = {tuple(cells)}: an even number of z layers makes two flat interfaces")
    medium = 4.0 * (J + max(delta, 0.0)) + 16.0  # unused by a confluent tissue; kept above every cell bond
    contact = [0.0, medium, medium,
               medium, J, J + delta,
               medium, J + delta, J]
    cell = dict(target_volume=float(side) ** 3, lambda_volume=float(lambda_volume), connected=True,
                target_surface=float(target_surface), lambda_surface=float(lambda_surface),
                max_activity=float(max_activity), lambda_activity=float(lambda_activity))
    return dict(name=f"potts bilayer delta={delta:g}", width=nx * side, height=ny * side, depth=nz * side,
                types=[dict(name="A", **cell), dict(name="B", **cell)], contact=contact,
                temperature=float(temperature), neighbour_order=2, seed=int(seed), steps=int(steps), dump_every=0,
                initial=dict(side=int(side), nx=nx, ny=ny, nz=nz,
                             fractions={"A": 0.5, "B": 0.5}),
                units=dict(micron_per_site=UM_PER_SITE, minute_per_step=1.0))


def potts_bilayer(delta: float, *, um_per_site: float = UM_PER_SITE, imaging_passes: int = IMAGING_PASSES, **options):
    """A CPM bilayer run by glazier, as a label stack in micrometres with its cell types.

    The lattice is seen as an image would show it: :data:`IMAGING_PASSES` passes of the 3x3x3
    majority filter remove the sub-resolution fluctuations of the cells' boundaries. The box is
    periodic with two flat A|B interfaces at the start (cells are laid down as cubes,
    ``x`` fastest, the lower half A); the stack returned is the whole box rolled by a quarter
    of its height, so that both interfaces lie inside it, seen as a field of view: cells at the
    stack's faces are cut, and the pieces of a cell that crosses a face of the periodic box are
    labelled as the different cells they would be in an image, and pieces below :data:`FRAGMENT`
    of a cell's volume (which the model's local connectivity test lets cells leave behind) are
    absorbed into the cell around them.

    Parameters
    ----------
    delta : float
        Heterotypic excess contact energy per bond (see :func:`potts_description`).
    um_per_site : float
        Physical size of one lattice site (um).
    imaging_passes : int
        Passes of the 3x3x3 majority filter applied to the lattice before it is labelled
        (:data:`IMAGING_PASSES`; 0 returns the lattice as the engine left it).
    **options
        Passed to :func:`potts_description` (J, temperature, cells, side, steps, seed ...).

    Returns
    -------
    labels : ndarray of uint32, shape (z, y, x)
        Cell labels (1 ... n), no background.
    types : pandas.Series
        Type name ("A" or "B") of each label, indexed by label.
    spacing : tuple of float
        Voxel spacing (um), isotropic.
    """
    native = _engine()
    desc = potts_description(delta, **options)
    flat, width, height, depth = native.run(json.dumps(desc))
    lattice = np.asarray(flat, dtype=np.int64).reshape(depth, height, width)
    lattice = np.roll(lattice, depth // 4, axis=0)
    if imaging_passes:
        lattice = majority_filter(lattice, imaging_passes)
    init = desc["initial"]
    n = init["nx"] * init["ny"] * init["nz"]
    is_b = np.arange(n + 1) > n // 2  # cells are laid down x fastest, z slowest: the lower half is A
    # the periodic box seen as a finite stack: a cell that crosses a face of the box shows as pieces on
    # opposite faces, which in a field of view are different cells; every connected piece gets a label
    pieces = measure_label(lattice, background=-1, connectivity=1)
    labels = absorb_fragments(pieces, max(1, int(FRAGMENT * desc["types"][0]["target_volume"]))).astype(np.uint32)
    # a label's type is its voxels' majority type (an absorbed fragment may be of the other type)
    size = np.bincount(labels.ravel())
    b_share = np.bincount(labels.ravel(), weights=is_b[lattice.ravel()].astype(float)) / np.maximum(size, 1)
    ids = np.arange(1, labels.max() + 1)
    types = pd.Series(np.where(b_share[ids] > 0.5, "B", "A"), index=pd.Index(ids, name="label"), name="type")
    return labels, types, (float(um_per_site),) * 3


__all__ = ["FRAGMENT", "IMAGING_PASSES", "UM_PER_SITE", "absorb_fragments", "potts_bilayer", "potts_description"]
