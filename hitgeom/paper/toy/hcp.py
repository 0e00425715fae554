"""The paper's HCP toy model: two hexagonal interfacial layers slid past each other, with a
relaxed disordered buffer (figs. "hcp_trial", "hcp_extra").

Geometry
--------
Two flat triangular-lattice layers of cells face each other across the interface plane, one of
each type: the lower layer (type 0) at height z_lo, the upper layer (type 1) at z_lo + h. The
lattice spacing a = (2 / sqrt3)^(1/2) = 1.0746 makes each in-plane Voronoi hexagon of unit area,
so with the default h = 1 two registered layers would be unit-volume hexagonal prisms
(s = 5.7224). The rest of the periodic box is filled with ``n_buffer`` *buffer* cells, uniform
random (seeded) outside a slab of half-width ``h / 2`` about each layer, and typed by z (the
half of the box above the interface type 1). The box is (nx a, ny a sqrt3, Lz) with Lz chosen for
unit mean cell volume; N = 4 nx ny + n_buffer.

Registry
--------
The upper layer is slid rigidly in the plane along the straight path from the HCP position
(each upper cell above the centre of a triangle of the lower layer, the "hollow" site; R = 0) to
the stacked position (straight above a lower cell, the "atop" site; R = 1). R = 1 - d / l0 with
d the in-plane distance between an upper cell and its partner (the lower-layer cell sharing its
largest facet) and l0 = a / sqrt3 = 0.6204, the in-plane offset in HCP stacking (as for the
BCC toy, the lattice lengthscale that makes the two lattice positions R = 0 and R = 1). Any other in-plane offsets (a 2D scan, see :func:`wedge_offsets`) can be given.

Energy
------
``E = sum_i [(v_i - 1)^2 + (s_i - s0)^2] + sigma * A`` over all cells, A the area shared by the
two interfacial layers (only those facets carry the tension). Both layers are held rigid (the
imposed registry); the buffer is relaxed. By default (``relax="shape"``) it is relaxed at zero
tension at each offset, so the geometry does not depend on sigma and ``E(R; sigma)`` for all
sigma comes from one scan; ``relax="full"`` relaxes it with the tension on (one scan per sigma).
The buffer is first relaxed from its random start with the layers in HCP registry, and every
offset's relaxation starts from that state.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ._registry_scan import classify_minima as _classify
from ._registry_scan import (
    ground_states,
    partner_registry,
    relax_constrained,
    relax_variant,
    strip_energy,
)

#: triangular lattice spacing giving unit-area hexagons
A_TRI = float(np.sqrt(2.0 / np.sqrt(3.0)))
#: in-plane offset of HCP stacking (hollow site), the registry's l0
L0 = A_TRI / np.sqrt(3.0)
HOLLOW = np.array([0.5 * A_TRI, 0.5 * A_TRI / np.sqrt(3.0)])
BRIDGE = np.array([0.5 * A_TRI, 0.0])


def wedge_offsets(m: int = 5) -> np.ndarray:
    """In-plane offsets (M, 2) on a triangular grid over the irreducible wedge atop (0, 0) --
    bridge (a/2, 0) -- hollow (a/2, a / (2 sqrt3)) of the triangular lattice, m points a side:
    every registry an in-plane slide can reach, up to symmetry."""
    pts = []
    for i in range(m):
        for j in range(i + 1):
            u, v = i / max(m - 1, 1), j / max(m - 1, 1)
            pts.append(u * BRIDGE + v * (HOLLOW - BRIDGE))
    return np.array(pts)


@dataclass(frozen=True, eq=False)
class HCPSetup:
    """The set-up of the HCP toy: two flat triangular-lattice layers in HCP registry across the
    interface plane, and the random buffer filling the rest of the periodic box.

    Lengths are in units of the mean cell volume^(1/3) (the model's unit: the box volume is N;
    the triangular lattice spacing is a = (2 / sqrt3)^(1/2), :data:`A_TRI`). The instance is
    frozen (its fields cannot be reassigned) but the arrays are shared, not copied: copy
    ``points`` before moving cells.

    Attributes
    ----------
    points : (N, 3) ndarray of float
        Cell centres, model length units: the lower layer, then the upper layer (in HCP
        registry, R = 0), then the unrelaxed buffer; x and y wrapped into the box.
    box : (3,) ndarray of float
        Periodic box (nx a, ny a sqrt3, Lz), model length units, Lz giving volume N.
    types : (N,) ndarray of int64
        0 for the lower layer, 1 for the upper layer; the buffer typed by z (type 1 from the
        interface plane up to half a box above it).
    lower : ndarray of int
        Indices of the lower interfacial layer (type 0, at height z_lo).
    upper : ndarray of int
        Indices of the upper interfacial layer (type 1, at z_lo + h), the one that slides.
    buffer : ndarray of int
        Indices of the buffer cells (relaxed; the layers are held).
    l0 : float
        Registry length a / sqrt3 = 0.6204 (:data:`L0`, model length units): the in-plane
        offset of HCP stacking; R = 1 - d / l0.
    h : float
        Distance between the two layers along z (model length units).
    """

    points: np.ndarray
    box: np.ndarray
    types: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    buffer: np.ndarray
    l0: float
    h: float


def hcp_setup(n=(3, 2), *, n_buffer: int = 48, h: float = 1.0, seed: int = 0) -> HCPSetup:
    """The two interfacial layers in HCP registry plus the random buffer.

    Parameters
    ----------
    n : tuple of int
        (nx, ny) rectangular cells (a, a sqrt3) of 2 cells per layer: 2 nx ny cells per layer.
    n_buffer : int
        Buffer cells.
    h : float
        Distance between the two layers (model length units, mean cell volume^(1/3)).
    seed : int
        Buffer positions.

    Returns
    -------
    HCPSetup
        ``points``, ``box``, ``types``, ``lower`` and ``upper`` (index arrays of the layers),
        ``buffer`` (indices), ``l0``, ``h``.
    """
    nx, ny = (int(v) for v in np.broadcast_to(np.asarray(n), (2,)))
    if nx < 2 or ny < 1:
        raise ValueError(f"n must be (nx >= 2, ny >= 1); got {n}")
    a = A_TRI
    g = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"), -1).reshape(-1, 2)
    cell = np.array([a, a * np.sqrt(3.0)])
    layer = ((g[:, None, :] + np.array([[0.0, 0.0], [0.5, 0.5]])[None]) * cell).reshape(-1, 2)
    m = len(layer)
    area = nx * ny * cell.prod()  # = 2 nx ny, one unit per cell
    n_total = 2 * m + int(n_buffer)
    lz = n_total / area
    if lz < 2 * h + 0.5:
        raise ValueError(f"box too thin for the layers and the buffer (Lz = {lz:.2f}); add buffer cells")
    z_lo = 0.5 * (lz - h)
    z_hi = z_lo + h
    rng = np.random.default_rng(seed)
    buf = []
    while len(buf) < n_buffer:  # uniform outside |z - layer| < h/2
        p = rng.uniform(0.0, 1.0, 3) * np.array([nx * a, ny * a * np.sqrt(3.0), lz])
        if min(abs(p[2] - z_lo), abs(p[2] - z_hi)) >= 0.5 * h and not (z_lo < p[2] < z_hi):
            buf.append(p)
    buf = np.array(buf).reshape(-1, 3)
    lower = np.column_stack([layer, np.full(m, z_lo)])
    upper = np.column_stack([layer + HOLLOW, np.full(m, z_hi)])
    pts = np.concatenate([lower, upper, buf])
    box = np.array([nx * a, ny * a * np.sqrt(3.0), lz])
    pts[:, :2] %= box[:2]
    zmid = 0.5 * (z_lo + z_hi)
    # type 1 from the interface plane up to half a box above it (periodic bilayer)
    types = (((pts[:, 2] - zmid) % lz) < 0.5 * lz).astype(np.int64)
    types[:m], types[m:2 * m] = 0, 1
    return HCPSetup(points=pts, box=box, types=types, lower=np.arange(m), upper=np.arange(m, 2 * m),
                    buffer=np.arange(2 * m, n_total), l0=L0, h=h)


_RELAXED_BUFFER: dict = {}


def _relaxed_start(setup: HCPSetup, key, s0, kv, ftol, max_eval):
    """The buffer relaxed at zero tension with the layers in HCP registry (cached per key)."""
    if key not in _RELAXED_BUFFER:
        n = len(setup.points)
        free = np.zeros((n, 3), bool)
        free[setup.buffer] = True
        a_mask, b_mask = _masks(setup)
        res = relax_constrained(setup.points, setup.box, free, a_mask, b_mask, s0=s0,
                                sigma=0.0, kv=kv, ftol=ftol, max_eval=max_eval)
        _RELAXED_BUFFER[key] = res.points
    return _RELAXED_BUFFER[key].copy()


def _masks(setup: HCPSetup):
    n = len(setup.points)
    a_mask = np.zeros(n, bool)
    a_mask[setup.upper] = True
    b_mask = np.zeros(n, bool)
    b_mask[setup.lower] = True
    return a_mask, b_mask


def hcp_layer_scan(sigma: float = 0.1, registry=None, *, s0: float = 5.5, offsets=None,
                   relax: str = "shape", n=(3, 2), n_buffer: int = 48, h: float = 1.0,
                   seed: int = 0, kv: float = 1.0, ftol: float = 1e-4,
                   max_eval: int = 400) -> pd.DataFrame:
    """Shared area of the two interfacial layers and the energy versus registry.

    Parameters
    ----------
    sigma : float
        Tension on the facets between the two interfacial layers.
    registry : array_like, optional
        Registries along the hollow -> atop path (default ``np.linspace(0, 1, 6)``); the
        upper layer is offset by (1 - R) times the hollow vector from the stacked position.
    s0 : float
        Preferred shape index.
    offsets : (M, 2) array_like, optional
        In-plane offsets of the upper layer from the stacked position (l0 units), instead of
        ``registry`` (e.g. :func:`wedge_offsets` for a 2D scan).
    relax : {"shape", "full", False}
        Buffer relaxed at zero tension (default), with the tension, or not at all (the random
        start relaxed once with the layers in HCP registry, kept for every offset).
    n, n_buffer, h, seed : see :func:`hcp_setup`
        Default 24 layer cells and 48 buffer cells (N = 72).
    kv, ftol, max_eval : float, float, int
        Volume stiffness, relaxation force tolerance and evaluation cap per offset (the first
        relaxation of the random buffer gets 5 max_eval). The defaults are loose: the buffer
        at s0 >= 5.5 is floppy and converges slowly; energy differences between offsets are
        ~1e-3 and more.

    Returns
    -------
    DataFrame
        One row per offset: ``registry`` (nominal, 1 - |offset| / l0; exact on the path),
        ``registry_measured`` (mean over the upper layer of 1 - d / l0 with its partner),
        ``offset_x``, ``offset_y``, ``shared_area`` (l0^2, all layer-layer facets),
        ``shape_energy`` (all cells), ``layer_shape_energy`` (the two layers' cells),
        ``interfacial_energy``, ``energy``, ``sigma``, ``s0``, ``n_layer`` (cells per layer),
        ``max_force``, ``converged``, ``n_evaluations``.
    """
    if relax is True:
        relax = "full"
    if relax not in ("shape", "full", False):
        raise ValueError(f"relax must be 'shape', 'full' or False; got {relax!r}")
    if offsets is None:
        registry = np.linspace(0.0, 1.0, 6) if registry is None else np.atleast_1d(registry)
        offsets = (1.0 - np.asarray(registry, float))[:, None] * HOLLOW[None, :]
    offsets = np.atleast_2d(np.asarray(offsets, float))
    setup = hcp_setup(n, n_buffer=n_buffer, h=h, seed=seed)
    box = setup.box
    key = (tuple(int(v) for v in np.broadcast_to(n, 2)), n_buffer, h, seed, s0, kv, ftol, max_eval)
    start = _relaxed_start(setup, key, s0, kv, ftol, 5 * max_eval)
    n_cells = len(start)
    a_mask, b_mask = _masks(setup)
    free = np.zeros((n_cells, 3), bool)
    free[setup.buffer] = True
    layers = np.zeros(n_cells, bool)
    layers[setup.lower] = layers[setup.upper] = True
    lattice_upper = setup.points[setup.upper, :2] - HOLLOW
    rows = []
    for off in offsets:
        p = start.copy()
        p[setup.upper, :2] = (lattice_upper + off) % box[:2]
        p, extra = relax_variant(p, box, free, a_mask, b_mask, relax, s0=s0, sigma=sigma, kv=kv, ftol=ftol,
                                 max_eval=max_eval)
        r = strip_energy(p, box, a_mask, b_mask, s0=s0, sigma=sigma, kv=kv, group=layers)
        R, _ = partner_registry(r.tess, setup.upper, b_mask, L0)
        row = {"registry": float(1.0 - np.linalg.norm(off) / L0),
               "registry_measured": float(np.nanmean(R)), "offset_x": off[0], "offset_y": off[1],
               "shared_area": r.shared_area, "shape_energy": r.shape_energy,
               "layer_shape_energy": r.group_shape_energy,
               "interfacial_energy": sigma * r.shared_area, "energy": r.energy,
               "sigma": sigma, "s0": s0, "n_layer": len(setup.upper)}
        row.update(extra)
        rows.append(row)
    return pd.DataFrame(rows)


def hcp_ground_state_registry(sigmas=None, s0s=(5.4, 5.5, 5.6, 5.7), *, registry=None,
                              relax: str = "shape", scans: pd.DataFrame | None = None,
                              **scan_kwargs) -> pd.DataFrame:
    """Registry of the global minimum of E(R) versus sigma, for each s0.

    Parameters
    ----------
    sigmas : array_like, optional
        Default the paper's 0.001 ... 0.31 (half decades) extended to 1, 3 and 10.
    s0s : sequence of float
        Preferred shape indices (paper: 5.4, 5.5, 5.6, 5.7).
    registry : array_like, optional
        Scan grid (see :func:`hcp_layer_scan`).
    relax : {"shape", "full", False}
        With "shape" (or False) one scan per s0 serves every sigma (E linear in sigma).
    scans : DataFrame, optional
        Precomputed :func:`hcp_layer_scan` tables (concatenated over s0; for "full", over
        sigma too).
    scan_kwargs
        Passed to :func:`hcp_layer_scan`.

    Returns
    -------
    DataFrame
        Per (s0, sigma): ``registry`` of the global minimum on the grid, ``energy``, ``kind``,
        and the branches (as :func:`hitgeom.paper.toy.bcc.ground_state_registry`).
        ``attrs``: ``scans``, ``minima``, ``seconds``.
    """
    t0 = time.perf_counter()
    if sigmas is None:
        sigmas = [0.001, 0.003, 0.01, 0.031, 0.1, 0.31, 1.0, 3.0, 10.0]
    sigmas = np.atleast_1d(np.asarray(sigmas, float))
    if scans is None:
        parts = []
        for s0 in s0s:
            if relax == "full":
                parts += [hcp_layer_scan(s, registry, s0=s0, relax="full", **scan_kwargs)
                          for s in sigmas]
            else:
                parts.append(hcp_layer_scan(0.0, registry, s0=s0, relax=relax, **scan_kwargs))
        scans = pd.concat(parts, ignore_index=True)
    out, minima_all = [], []
    for s0, g in scans.groupby("s0", sort=True):
        if relax != "full":
            g = pd.concat([g.assign(sigma=s, interfacial_energy=s * g["shared_area"],
                                    energy=g["shape_energy"] + s * g["shared_area"])
                           for s in sigmas], ignore_index=True)
        g = g[np.isin(g["sigma"].to_numpy(), sigmas)]
        m = _classify(g.sort_values(["sigma", "registry"]), x="registry", energy="energy",
                      by="sigma", mirror=(0.0, 1.0))
        gs = ground_states(m)
        gs.insert(0, "s0", s0)
        m.insert(0, "s0", s0)
        out.append(gs)
        minima_all.append(m)
    res = pd.concat(out, ignore_index=True)
    res.attrs.update(scans=scans, minima=pd.concat(minima_all, ignore_index=True),
                     seconds=time.perf_counter() - t0)
    return res
