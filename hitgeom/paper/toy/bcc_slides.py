"""The BCC toy with a whole layer or a whole half of the crystal sliding: the layer and block
slides (the paper's "string of polyhedra" read as rows of a full interface).

Geometry
--------
The periodic BCC bilayer of :func:`.bcc.bcc_bilayer` (unit cell volume, (001) layers a/2
apart along z, x along [110], the upper half of the box type 1). Two constructions, both sliding
rigidly along x by R l0 (l0 = a / sqrt2, as the string):

- ``"layer"``: the *sliders* are the whole first upper layer (z = a/2, 2 nx ny cells: 8 in the
  default 48-cell box); they slip over the layer below (z = 0, the other type) and under the
  layer above (z = a, their own type).
- ``"block"``: the sliders are every upper-type cell (the upper half of the box); they slip over
  the lower half at both interfaces of the periodic bilayer (z = a/4 and half a box above), so
  the areas and energies count two identical slip planes.

R = 0 is the BCC stacking, R = 1 puts every cell of the sliding layer straight above a cell of
the layer below (the stacked position) and R = 2 is BCC again: the crystal's mirror planes make
E(R) even about R = 0 and R = 1, with period 2. At R = 1 each cell of the sliding layer of the
layer slide is exactly the square prism a x a x a/2 (volume 1, area 4 a^2, shape index
4 2^(2/3) = 6.3496), sharing its whole bottom face a^2 with the cell below; its corners are
degenerate vertices shared by 9 cells (:data:`PRISM_AREA`, :data:`PRISM_FACE`).

Registry
--------
``registry`` is the imposed slide folded into [0, 1]; ``registry_measured`` is the mean over
the sliding layer next to the interface (z = a/2) of 1 - d / l0, d the in-plane distance to
its partner (the lower-type cell sharing its largest facet), from the tessellation: it differs
from the imposed value when the cells across the slip plane relax.

Energy
------
``E = sum_i [(v_i - 1)^2 + (s_i - s0)^2] + sigma * A`` over all cells (:func:`hitgeom.sim.energy_of`
with the tension on the facets chosen by ``tension``); s0 = 5.31 by default (the paper's).

- rigid (``relax=False``): only the sliders move; E is linear in sigma, one scan serves every
  sigma.
- relaxed: the sliders are held at the imposed offset, every other cell is relaxed by scipy's
  L-BFGS-B (:func:`._registry_scan.relax_constrained`) from the rigid configuration, their mean
  x and y displacement held at zero (otherwise the rest of the crystal would simply translate
  back under the sliders, undoing the offset); at zero tension (``"shape"``: one scan for every
  sigma) or with the tension on (``"full"``: one scan per sigma).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ._registry_scan import partner_registry, relax_variant, strip_energy
from .bcc import A_CUBIC, L0, S0, SlideSetup, bcc_bilayer, scan_options
from .bcc import TENSIONS  # noqa: F401  (the slides take the string's tensions)
from .bcc import _tension_masks as _masks

CONSTRUCTIONS = ("layer", "block")
#: area of the square prism a x a x a/2, the sliding layer's cells at R = 1 (l0^2)
PRISM_AREA = 4.0 * A_CUBIC ** 2
#: its bottom face, shared with the cell below at R = 1 (l0^2)
PRISM_FACE = A_CUBIC ** 2


def bcc_slide_setup(construction: str = "layer", n=(2, 2, 3)) -> SlideSetup:
    """The BCC bilayer with the cells of a layer or a block slide marked.

    Parameters
    ----------
    construction : {"layer", "block"}
        What slides (see the module notes).
    n : tuple of int
        Repetitions (nx, ny, nz) of the (a sqrt2, a sqrt2, a) cell (:func:`.bcc.bcc_bilayer`);
        the default is 48 cells, 8 per layer.

    Returns
    -------
    SlideSetup
        ``points``, ``box``, ``types`` of :func:`.bcc.bcc_bilayer`; ``sliders`` (the sliding
        cells); ``face`` (the sliding layer next to the interface, z = a/2); ``across`` (the
        lower-type layers the sliders slip over: z = 0, and for the block also the layer just
        above it); ``l0`` (a / sqrt2, the registry length); ``axis`` x; ``n_slip`` (slip planes
        with the other type: 1 for the layer, 2 for the block); ``construction``.
    """
    if construction not in CONSTRUCTIONS:
        raise ValueError(f"construction must be one of {', '.join(CONSTRUCTIONS)}; got {construction!r}")
    pts, box, types = bcc_bilayer(n)
    a, z = A_CUBIC, pts[:, 2]
    layer = np.rint(z / (0.5 * a)).astype(np.int64)  # layer k at z = k a / 2
    top = int(layer[types == 1].max())
    face = np.flatnonzero(layer == 1)
    if construction == "layer":
        sliders, across = face, np.flatnonzero(layer == 0)
    else:
        sliders = np.flatnonzero(types == 1)
        across = np.flatnonzero((layer == 0) | (layer == top + 1))
    return SlideSetup(points=pts, box=box, types=types, sliders=sliders, face=face, across=across, l0=L0,
                      axis=np.array([1.0, 0.0, 0.0]), n_slip=1 if construction == "layer" else 2,
                      construction=construction)


def bcc_slide_scan(sigma: float = 0.0, registry=None, *, construction: str = "layer", tension: str = "strip",
                   relax=False, s0: float = S0, kv: float = 1.0, n=(2, 2, 3), ftol: float = 1e-6,
                   max_eval: int = 3000) -> pd.DataFrame:
    """Shared heterotypic area and energy of a layer or block slide versus registry.

    Parameters
    ----------
    sigma : float
        Tension on the chosen facets (energy per l0^2); with ``relax`` False or "shape" the
        geometry does not depend on it (use :func:`.bcc.energy_at_sigmas` for other sigmas).
    registry : array_like, optional
        Imposed slides, in units of l0 (default ``np.linspace(0, 1, 41)``); any real values
        (E is even about 0 and 1, period 2).
    construction : {"layer", "block"}
        What slides (see the module notes).
    tension : {"strip", "interface", "all"}
        Which facets carry sigma (and make ``shared_area``): "strip", those between the
        sliders and the lower-type layer(s) they slip over (the paper's "shared interfacial
        strip"); "interface", all facets between the sliders and lower-type cells (also the
        square facets to the layer two below, which close as the layer slides); "all", every
        heterotypic facet of the bilayer (the model's eq. 1; for the block the same as
        "interface").
    relax : {False, "shape", "full"}
        Rigid, or every cell but the sliders relaxed at each offset at zero tension ("shape")
        or at this sigma ("full"), their mean in-plane displacement held.
    s0, kv : float
        Preferred shape index and volume stiffness.
    n : tuple of int
        Lattice repetitions (:func:`bcc_slide_setup`).
    ftol, max_eval : float, int
        Relaxation force tolerance (energy per l0) and evaluation cap (relaxed only).

    Returns
    -------
    DataFrame
        One row per slide: ``registry`` (folded into [0, 1]), ``slide`` (imposed, unfolded),
        ``registry_measured``, ``shared_area`` (l0^2, all the box's tensed facets),
        ``shape_energy`` (all cells), ``slider_shape_energy`` (the sliders' own),
        ``interfacial_energy`` (sigma * shared_area), ``energy``, ``sigma``, ``n_sliders``,
        ``n_slip`` (slip planes with the other type; divide by it for one interface),
        ``construction``, ``tension``, ``relax`` ('rigid', 'shape' or 'full'), and, relaxed,
        ``max_force``, ``converged``, ``n_evaluations``.

    Examples
    --------
    >>> from hitgeom.paper.toy.bcc_slides import bcc_slide_scan, PRISM_FACE
    >>> t = bcc_slide_scan(0.0, [0.0, 1.0])
    >>> bool(abs(t["shared_area"].iloc[1] - 8 * PRISM_FACE) < 1e-9)
    True
    """
    registry, relax = scan_options(registry, relax)
    setup = bcc_slide_setup(construction, n)
    p_lat, box, l0 = setup.points, setup.box, setup.l0
    a_mask, b_mask = _masks(setup, tension)
    sliders = np.zeros(len(p_lat), bool)
    sliders[setup.sliders] = True
    free = np.repeat(~sliders[:, None], 3, axis=1)
    rows = []
    for r in registry:
        p = p_lat.copy()
        p[sliders, 0] -= r * l0
        p, extra = relax_variant(p, box, free, a_mask, b_mask, relax, s0=s0, sigma=sigma, kv=kv, ftol=ftol,
                                 max_eval=max_eval, hold_mean=(0, 1))
        e = strip_energy(p, box, a_mask, b_mask, s0=s0, sigma=sigma, kv=kv, group=sliders)
        R, _ = partner_registry(e.tess, setup.face, setup.types == 0, l0)
        row = {"registry": float(np.abs(((r + 1.0) % 2.0) - 1.0)), "slide": float(r),
               "registry_measured": float(np.nanmean(R)), "shared_area": e.shared_area,
               "shape_energy": e.shape_energy, "slider_shape_energy": e.group_shape_energy,
               "interfacial_energy": sigma * e.shared_area, "energy": e.energy, "sigma": sigma,
               "n_sliders": int(sliders.sum()), "n_slip": setup.n_slip, "construction": construction,
               "tension": tension, "relax": relax or "rigid"}
        rows.append({**row, **(extra if relax else {})})
    return pd.DataFrame(rows)
