"""The paper's BCC toy model: a string of cells slides past the string below (fig. "bcc_panel").

Geometry
--------
A periodic BCC crystal at unit cell volume (cubic lattice constant a = 2^(1/3), every Voronoi
cell a truncated octahedron, s = 5.314740) is split into two types by the (001) plane, z being
the interface normal: a bilayer whose (001) layers are square lattices of spacing a, consecutive
layers a/2 apart and offset by (a/2, a/2). The frame is rotated by 45 degrees about z so that
x runs along [110]: the orthorhombic cell (a sqrt2, a sqrt2, a) holds 4 cells, and
``n = (nx, ny, nz)`` repetitions give N = 4 nx ny nz cells.

The *sliding string* is one row of upper-type cells along x (the [110] direction) in the layer
just above the interface (z = a/2, y = 0); the *string below* is the row of lower-type cells
right under it (z = 0, y = 0). In BCC stacking each sliding cell sits half way between two cells
of the string below, at in-plane distance a / sqrt2 from both (they share a hexagonal facet with
it, its two other hexagons across the interface belonging to the neighbouring rows). Sliding the
string along its axis by a / sqrt2 puts every cell straight on top of a cell below (and the
crystal's mirror planes make the energy even about both positions, with period a sqrt2).

Registry
--------
R = 1 - d / l0 (paper eq. R) with d the in-plane (xy) distance between a sliding cell and its
partner (the cell of the string below sharing its largest facet) and l0 = a / sqrt2 = 0.8909,
the in-plane offset of the unperturbed crystal: "we now use the lattice spacing as the
lengthscale l0" -- a / sqrt2 is the nearest-neighbour spacing projected on the interface plane
(the spacing of the strings' projections), and with it the BCC stacking is R = 0 and the
straight-across position R = 1, the two symmetry points of the slide. (The paper's l0 = 1 of
the disordered tissues would put the BCC stacking at R = 0.11.)

Energy
------
``E = sum_i [(v_i - 1)^2 + (s_i - s0)^2] + sigma * A`` over all N cells, A the shared
interfacial strip: the area of the facets between the sliding string and the string below (the
only facets with tension). The defaults are the paper's s0 = 5.31.

Two variants:

- rigid (``relax=False``): only the string moves, all other centres stay on the lattice;
  the geometry (A and the shape energy) does not depend on sigma, so E(R) for any sigma is one
  scan (:func:`ground_state_registry` uses this).
- relaxed (``relax=True``): at each imposed offset of the string along its axis (its cells' x
  coordinates fixed), the string below is held fixed and every other coordinate (the sliding
  cells' y and z, all other cells' x, y, z) is relaxed by L-BFGS from the rigid configuration.
  Holding the string below is what makes the offset a constraint at all: with it free, the rest
  of the crystal would simply translate along with the string.

Notes
-----
- The strip area (facets with the string below only) *grows* with R in the rigid slide
  (2.06 -> 2.38 for a string of 2 at R = 0 -> 1): straight across, the partner is only a/2
  away. The sliding string's whole heterotypic area ("interface") *shrinks* (4.52 -> 3.71):
  the hexagons with the neighbouring rows close. The paper reports a shared area decreasing
  with R, so ``tension="interface"`` (or "all") is the variant comparable to it.
- ``relax="full"`` with strip-only tension is ill-posed: the relaxation lowers sigma * A by
  moving neighbours (or, with ``free_string``, the string itself) between the two strings,
  down to A ~ 0, and with tension on all facets (``tension="all"``) the whole interface
  restructures at sigma ~ 3. ``relax="shape"`` (environment relaxed at zero tension) is the
  well-posed relaxed variant; its relaxed environment jumps to a different structure close to
  R = 1 (between R = 0.96 and 0.98 with the defaults), which appears as a cusp at R = 1.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ._registry_scan import classify_minima as _classify
from ._registry_scan import (
    first_jump,
    ground_states,
    partner_registry,
    relax_variant,
    strip_energy,
)

S0 = 5.31
#: shape index of the truncated octahedron (BCC Voronoi cell): (6 + 12 sqrt3) / (8 sqrt2)^(2/3)
BCC_SHAPE_INDEX = (6.0 + 12.0 * np.sqrt(3.0)) / (8.0 * np.sqrt(2.0)) ** (2.0 / 3.0)
#: cubic lattice constant at unit cell volume
A_CUBIC = 2.0 ** (1.0 / 3.0)
#: in-plane offset of a sliding cell from its partner in BCC stacking (the registry's l0)
L0 = A_CUBIC / np.sqrt(2.0)
#: truncated-octahedron edge length
EDGE = A_CUBIC / (2.0 * np.sqrt(2.0))
HEXAGON_AREA = 1.5 * np.sqrt(3.0) * EDGE ** 2
SQUARE_AREA = EDGE ** 2


def bcc_bilayer(n=(2, 2, 3)):
    """The periodic BCC bilayer of the BCC toys, (001) layers stacked along z, x along [110].

    Parameters
    ----------
    n : tuple of int
        Repetitions (nx, ny, nz) of the (a sqrt2, a sqrt2, a) cell of 4 cells: N = 4 nx ny nz
        cells in 2 nz (001) layers of 2 nx ny cells, a/2 apart; ny >= 2 and nz >= 3.

    Returns
    -------
    points : (N, 3) ndarray
        Cell centres, units of the mean cell volume^(1/3) (l0 of the model); layer k at
        z = k a / 2, k = 0 ... 2 nz - 1.
    box : (3,) ndarray
        (nx a sqrt2, ny a sqrt2, nz a), volume N.
    types : (N,) int64 ndarray
        1 for the layers z = a/2 ... up to half the box (the upper half), 0 below: the
        interface planes are z = a/4 and its periodic partner half a box above.
    """
    nx, ny, nz = (int(v) for v in np.broadcast_to(np.asarray(n), (3,)))
    if min(nx, ny, nz) < 1 or ny < 2 or nz < 3:
        raise ValueError(f"n must be positive with ny >= 2 and nz >= 3 (a sliding row must not "
                         f"touch its own images, nor the lower type across the box); got {n}")
    a = A_CUBIC
    cell = np.array([a * np.sqrt(2.0), a * np.sqrt(2.0), a])
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"),
                    axis=-1).reshape(-1, 3)
    pts = ((grid[:, None, :] + basis[None]) * cell).reshape(-1, 3)
    box = cell * np.array([nx, ny, nz], float)
    z = pts[:, 2]
    # interface between layers z = 0 (type 0) and z = a/2 (type 1); the upper half of the box
    # is type 1, so the types split by z into a bilayer (a second interface at the box edge)
    types = ((z > 0.25 * a) & (z < 0.5 * box[2] + 0.25 * a)).astype(np.int64)
    return pts, box, types


@dataclass(frozen=True, eq=False)
class SlideSetup:
    """A set-up of the BCC toys: the periodic BCC bilayer with the cells that slide rigidly and
    the cells they slide over marked (the string of :func:`bcc_string_setup`, the layer and
    block slides of :func:`.bcc_slides.bcc_slide_setup`).

    Lengths are in units of the mean cell volume^(1/3) (the model's unit: every cell has volume
    1; the cubic lattice constant is a = 2^(1/3), :data:`A_CUBIC`); a slide by R moves the
    sliders by R ``l0`` along ``axis``. The instance is frozen (its fields cannot be reassigned)
    but the arrays are shared, not copied: copy ``points`` before moving cells.

    Attributes
    ----------
    points : (N, 3) ndarray of float
        Cell centres on the lattice (the unslid BCC crystal, R = 0), model length units.
    box : (3,) ndarray of float
        Periodic box (nx a sqrt2, ny a sqrt2, nz a), model length units; volume N.
    types : (N,) ndarray of int64
        1 for the upper half of the bilayer, 0 for the lower half (:func:`bcc_bilayer`).
    sliders : ndarray of int
        Indices of the cells that slide: the string (sorted by x) for ``"string"``, the first
        upper layer (z = a/2) for ``"layer"``, every type-1 cell for ``"block"``.
    face : ndarray of int
        Indices of the sliding cells next to the interface z = a/4 whose registry is measured
        (``registry_measured``): the string itself, or the layer z = a/2.
    across : ndarray of int
        Indices of the lower-type cells the sliders slip over, the other side of the tensed
        "strip": the string below (z = 0, y = 0, sorted by x) for ``"string"``, the layer z = 0
        for ``"layer"``, and for ``"block"`` also the lower layer just above the block (the
        second interface of the periodic bilayer).
    l0 : float
        Registry length a / sqrt2 = 0.8909 (:data:`L0`, model length units): the in-plane
        offset of a sliding cell from its partner in BCC stacking; R = 1 - d / l0.
    axis : (3,) ndarray of float
        Unit slide direction, x (the [110] direction of the crystal).
    n_slip : int
        Slip planes between sliders and the other type: 1 for the string and the layer, 2 for
        the block (divide areas and energies by it for one interface).
    construction : {"string", "layer", "block"}
        Which construction this is.
    """

    points: np.ndarray
    box: np.ndarray
    types: np.ndarray
    sliders: np.ndarray
    face: np.ndarray
    across: np.ndarray
    l0: float
    axis: np.ndarray
    n_slip: int
    construction: str


def bcc_string_setup(n=(2, 2, 3)) -> SlideSetup:
    """The BCC bilayer with its sliding string and the string below.

    Parameters
    ----------
    n : tuple of int
        Repetitions (nx, ny, nz) of the (a sqrt2, a sqrt2, a) cell; the string has nx cells.

    Returns
    -------
    SlideSetup
        ``points``, ``box``, ``types`` of :func:`bcc_bilayer`; ``sliders`` and ``face`` the
        sliding string (z = a/2, y = 0), ``across`` the string below (z = 0, y = 0), both
        sorted by x; ``l0`` = a / sqrt2; ``axis`` x; ``n_slip`` 1; ``construction`` "string".
    """
    pts, box, types = bcc_bilayer(n)
    z, a = pts[:, 2], A_CUBIC
    tol = 1e-9
    string = np.flatnonzero((np.abs(z - 0.5 * a) < tol) & (np.abs(pts[:, 1]) < tol))
    below = np.flatnonzero((np.abs(z) < tol) & (np.abs(pts[:, 1]) < tol))
    string = string[np.argsort(pts[string, 0])]
    below = below[np.argsort(pts[below, 0])]
    return SlideSetup(points=pts, box=box, types=types, sliders=string, face=string, across=below,
                      l0=L0, axis=np.array([1.0, 0.0, 0.0]), n_slip=1, construction="string")


TENSIONS = ("strip", "interface", "all")


def _tension_masks(setup: SlideSetup, tension: str):
    """The two sides (a_mask, b_mask) of the facets that carry sigma in a :class:`SlideSetup`:
    "strip" (sliders with ``across``), "interface" (sliders with every lower-type cell) or
    "all" (every heterotypic facet)."""
    n = len(setup.points)
    a_mask = np.zeros(n, bool)
    a_mask[setup.sliders] = True
    if tension == "strip":
        b_mask = np.zeros(n, bool)
        b_mask[setup.across] = True
    elif tension == "interface":
        b_mask = setup.types == 0
    elif tension == "all":
        a_mask, b_mask = setup.types == 1, setup.types == 0
    else:
        raise ValueError(f"tension must be one of {', '.join(TENSIONS)}; got {tension!r}")
    return a_mask, b_mask


def _row(setup: SlideSetup, points, sigma, s0, kv, nominal, slide, tension):
    a_mask, b_mask = _tension_masks(setup, tension)
    string = np.zeros(len(points), bool)
    string[setup.sliders] = True
    r = strip_energy(points, setup.box, a_mask, b_mask, s0=s0, sigma=sigma, kv=kv,
                     group=string)
    R, _ = partner_registry(r.tess, setup.face, setup.types == 0, setup.l0)
    return {"registry": nominal, "slide": slide, "registry_measured": float(np.nanmean(R)),
            "shared_area": r.shared_area, "shape_energy": r.shape_energy,
            "string_shape_energy": r.group_shape_energy,
            "interfacial_energy": sigma * r.shared_area, "energy": r.energy, "sigma": sigma,
            "n_string": len(setup.sliders), "tension": tension}


RELAX = (False, "shape", "full")


def scan_options(registry, relax):
    """The registries (default 41 from 0 to 1) and the relaxation ('rigid' for False, 'full' for
    True, or 'shape' / 'full') of a slide scan; ValueError for another relaxation."""
    registry = np.linspace(0.0, 1.0, 41) if registry is None else registry
    registry = np.atleast_1d(np.asarray(registry, float))
    relax = "full" if relax is True else relax
    if relax not in RELAX:
        raise ValueError(f"relax must be False, 'shape' or 'full'; got {relax!r}")
    return registry, relax


def bcc_string_scan(sigma: float = 1.0, registry=None, *, relax=False, s0: float = S0,
                    tension: str = "strip", free_string: bool = False, kv: float = 1.0,
                    n=(2, 2, 3), ftol: float = 1e-6, max_eval: int = 3000) -> pd.DataFrame:
    """Shared heterotypic area and energy of the BCC toy versus registry.

    Parameters
    ----------
    sigma : float
        Tension on the shared interfacial strip (energy per l0^2).
    registry : array_like, optional
        Imposed registries (default ``np.linspace(0, 1, 41)``). Each value r slides the string
        by r * l0 along its axis from the BCC position towards its partner; values outside
        [0, 1] are allowed (slides past the straight-across position or backwards; the energy
        is even about r = 0 and r = 1 and has period 2).
    relax : {False, "shape", "full"}
        False: rigid slide, every other cell on the lattice. "shape": at every offset the
        environment (all cells but the two strings) is relaxed at zero tension (shape and
        volume energy only), then the strip area is measured; the geometry does not depend on
        sigma. "full" (or True): the environment is relaxed at this sigma, the tension
        included (see the module notes: the tension then drives neighbours between the
        strings, which is why the strings themselves are held by default).
    tension : {"strip", "interface", "all"}
        Which facets carry sigma (and make ``shared_area``): "strip", those between the
        sliding string and the string below (the paper's "shared interfacial strip between
        both the sets of polyhedra"); "interface", all facets between the sliding string and
        lower-type cells (the string below, the neighbouring rows of the layer below, and the
        square facet to the layer two below); "all", every heterotypic facet of the bilayer
        (the model's eq. 1; both interfaces of the periodic box). The strip area grows with R,
        the other two shrink (see the module notes).
    free_string : bool
        When relaxing, let the sliding cells move across their axis (y, z) too; their
        along-axis coordinate stays imposed. Default False: both strings held.
    s0, kv : float
        Preferred shape index (paper: 5.31) and volume stiffness.
    n : tuple of int
        Lattice repetitions (see :func:`bcc_string_setup`); default 48 cells, a string of 2.
    ftol, max_eval : float, int
        Relaxation force tolerance and evaluation cap (relaxed variants only).

    Returns
    -------
    DataFrame
        One row per offset: ``registry`` (imposed, folded into [0, 1]: 1 - d_x / l0 with d_x
        the along-axis distance to the nearest cell of the string below), ``slide`` (the
        imposed offset / l0, unfolded), ``registry_measured`` (mean over the string of
        1 - d / l0 with d the in-plane distance to the partner, from the tessellation),
        ``shared_area`` (strip area, l0^2, whole string), ``shape_energy`` (all cells),
        ``string_shape_energy`` (the sliding cells' own), ``interfacial_energy``
        (sigma * shared_area), ``energy`` (their sum), ``sigma``, ``n_string`` (cells in the
        string; divide by it for per-cell values), ``tension``, ``relax`` ('rigid', 'shape'
        or 'full') and, when relaxed, ``max_force``, ``converged``, ``n_evaluations``.
        Energies are totals over the box.
    """
    registry, relax = scan_options(registry, relax)
    setup = bcc_string_setup(n)
    p_lat, box, l0 = setup.points, setup.box, setup.l0
    n_cells = len(p_lat)
    a_mask, b_mask = _tension_masks(setup, tension)
    free = np.ones((n_cells, 3), bool)
    free[setup.across] = False
    free[setup.sliders, 0] = False
    if not free_string:
        free[setup.sliders] = False
    rows = []
    for r in registry:
        # sliding by -r l0 along x moves the cell at x = l0 towards the partner at x = 0
        p = p_lat.copy()
        p[setup.sliders, 0] -= r * l0
        folded = float(np.abs(((r + 1.0) % 2.0) - 1.0))  # even about 0 and 1, period 2
        p, extra = relax_variant(p, box, free, a_mask, b_mask, relax, s0=s0, sigma=sigma, kv=kv, ftol=ftol,
                                 max_eval=max_eval)
        row = _row(setup, p, sigma, s0, kv, folded, float(r), tension)
        row.update(extra if relax else {}, relax=relax or "rigid")
        rows.append(row)
    return pd.DataFrame(rows)


def classify_minima(scan: pd.DataFrame, **kwargs) -> pd.DataFrame:
    """Local minima of E(R) per sigma in a :func:`bcc_string_scan` table, parabolic or cusp.

    The scan's ends R = 0 and R = 1 are symmetry points (E is even about both), so minima there
    are analysed on the reflected curve. Slopes are dE/dR and stiffness d2E/dR2 (divide by l0
    or l0^2 for per-length values). See :func:`hitgeom.paper.toy._registry_scan.classify_minima`
    for the criterion and the columns; ``kwargs`` go there (e.g. ``n_fit``, ``cusp_ratio``).
    """
    kwargs.setdefault("mirror", (0.0, 1.0))
    s = scan.sort_values(["sigma", "registry"]).drop_duplicates(["sigma", "registry"])
    return _classify(s, x="registry", energy="energy", by="sigma", **kwargs)


def energy_at_sigmas(rigid_scan: pd.DataFrame, sigmas) -> pd.DataFrame:
    """E(R) at every sigma from one rigid scan: the geometry does not depend on sigma, so
    ``energy = shape_energy + sigma * shared_area`` (columns as :func:`bcc_string_scan`)."""
    out = []
    for s in np.atleast_1d(np.asarray(sigmas, float)):
        t = rigid_scan.copy()
        t["sigma"] = s
        t["interfacial_energy"] = s * t["shared_area"]
        t["energy"] = t["shape_energy"] + t["interfacial_energy"]
        out.append(t)
    return pd.concat(out, ignore_index=True)


def ground_state_registry(sigmas=None, *, relax=False, registry=None, s0: float = S0,
                          n=(2, 2, 3), scan: pd.DataFrame | None = None, **scan_kwargs):
    """Registry of the global minimum of E(R) and the parabolic / cusp branches versus sigma.

    Parameters
    ----------
    sigmas : array_like, optional
        Default the paper's 1 ... 4 in steps of 0.25, plus 0.001 and 0.5.
    relax : {False, "shape", "full"}
        Rigid or "shape"-relaxed: one scan, E linear in sigma. "full": one relaxed scan per
        sigma (slow: about a minute per sigma on 21 offsets).
    registry : array_like, optional
        Offsets of each scan (default ``np.linspace(0, 1, 41)``; 21 points when relaxed).
    scan : DataFrame, optional
        A precomputed :func:`bcc_string_scan` table: rigid / "shape" (any sigma) or "full"
        (one per sigma, all the sigmas wanted); skips the scans.
    scan_kwargs
        Passed to :func:`bcc_string_scan` (e.g. ``tension``).

    Returns
    -------
    ground : DataFrame
        Per sigma: ``registry`` of the global minimum on the grid, its ``energy`` and ``kind``,
        and the lowest ``registry_parabolic`` / ``registry_cusp`` minima (NaN if absent).
        ``ground.attrs`` holds ``sigma_c`` (first sigma at which the ground-state R jumps by
        more than 0.25; NaN if it never does), ``cusp_onset`` (the smallest sigma with a cusp
        minimum), the ``minima`` table of :func:`classify_minima`, the ``scan`` used and
        ``seconds``.
    """
    t0 = time.perf_counter()
    if sigmas is None:
        sigmas = np.concatenate([[0.001, 0.5], np.arange(1.0, 4.0001, 0.25)])
    sigmas = np.atleast_1d(np.asarray(sigmas, float))
    if relax is True:
        relax = "full"
    if scan is None:
        if relax == "full":
            reg = np.linspace(0.0, 1.0, 21) if registry is None else registry
            scan = pd.concat([bcc_string_scan(s, reg, relax="full", s0=s0, n=n, **scan_kwargs)
                              for s in sigmas], ignore_index=True)
        else:
            reg = registry
            if reg is None:
                reg = np.linspace(0.0, 1.0, 21 if relax else 41)
            scan = bcc_string_scan(0.0, reg, relax=relax, s0=s0, n=n, **scan_kwargs)
    if relax != "full":
        scan = energy_at_sigmas(scan.drop_duplicates("slide"), sigmas)
    scan = scan[np.isin(scan["sigma"].to_numpy(), sigmas)]
    minima = classify_minima(scan)
    gs = ground_states(minima)
    cusp = minima.loc[minima["kind"] == "cusp", "sigma"]
    gs.attrs.update(sigma_c=first_jump(gs), cusp_onset=float(cusp.min()) if len(cusp) else np.nan,
                    minima=minima, scan=scan, seconds=time.perf_counter() - t0)
    return gs
