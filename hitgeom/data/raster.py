"""Rasterise a periodic Voronoi tessellation into a label volume (a synthetic segmentation)."""

from __future__ import annotations

import numpy as np


def rasterize(points, box, *, voxels_per_l0: float = 12.0, z_factor: float = 1.0):
    """Label volume (z, y, x) of the periodic Voronoi cells of ``points``: every voxel takes the
    label (index + 1) of its nearest point (periodic), the way a perfect segmentation would.

    Parameters
    ----------
    points : (N, 3) array_like
        Cell centres (x, y, z) in [0, L).
    box : float or (3,) array_like
    voxels_per_l0 : float
        In-plane (x, y) voxels per mean cell length l0 = (V / N)^(1/3).
    z_factor : float
        z spacing over the in-plane spacing (3 gives a typical confocal anisotropy).

    Returns
    -------
    labels : (Z, Y, X) int32 ndarray
    spacing : (3,) ndarray
        (dz, dy, dx); voxel (k, j, i) is centred at (z, y, x) = (k dz, j dy, i dx).
    """
    from scipy.spatial import cKDTree

    pts = np.asarray(points, float)
    b = np.broadcast_to(np.asarray(box, float), (3,))
    l0 = (np.prod(b) / len(pts)) ** (1.0 / 3.0)
    dxy = l0 / voxels_per_l0
    sp = np.array([dxy * z_factor, dxy, dxy])
    nx, ny, nz = (int(round(b[0] / sp[2])), int(round(b[1] / sp[1])), int(round(b[2] / sp[0])))
    tree = cKDTree(np.mod(pts, b), boxsize=b)
    out = np.empty((nz, ny, nx), dtype=np.int32)
    yy, xx = np.meshgrid(np.arange(ny) * sp[1], np.arange(nx) * sp[2], indexing="ij")
    for k in range(nz):
        q = np.stack([xx.ravel(), yy.ravel(), np.full(xx.size, k * sp[0])], axis=1)
        _, idx = tree.query(np.mod(q, b))
        out[k] = (idx + 1).reshape(ny, nx)
    return out, sp


def rotation_to(normal) -> np.ndarray:
    """The rotation matrix that takes the z axis to the unit vector ``normal`` (about the axis
    z x normal; the identity for normal = z)."""
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, n)
    s, c = np.linalg.norm(v), float(n @ z)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = v / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def rasterize_view(points, box, *, normal=(0.0, 0.0, 1.0), voxels_per_l0: float = 12.0, z_factor: float = 1.0,
                   shape=None, centre=None):
    """A finite label stack cut at any angle from the infinite periodic tissue of ``points``.

    The tissue's z axis (a bilayer's interface normal) appears along ``normal`` in the stack's
    frame: the voxel at stack position q (x, y, z) samples the tissue at ``centre + R^T (q - q_c)``,
    R = :func:`rotation_to` (normal), q_c the stack's centre. Every voxel takes the label of its
    nearest point's nearest periodic image: a perfect segmentation of a field of view of the
    infinite tissue, with the cells on the stack's faces cut as in any image. A tilted view
    spans more than one period, so one point can appear as several cells (its images): each
    gets its own label, and ``cells`` maps labels to points.

    Parameters
    ----------
    points : (N, 3) array_like
        Cell centres (x, y, z).
    box : float or (3,) array_like
        The periodic box.
    normal : (3,) array_like
        Where the tissue's z axis points in the stack's (x, y, z) frame.
    voxels_per_l0, z_factor : float
        As for :func:`rasterize`.
    shape : (3,) int, optional
        Stack shape (Z, Y, X); default the box's extent in voxels.
    centre : (3,) array_like, optional
        The tissue point (x, y, z) at the stack's centre; default the box centre.

    Returns
    -------
    labels : (Z, Y, X) int32 ndarray
        1 .. M.
    spacing : (3,) ndarray
        (dz, dy, dx).
    cells : (M,) int ndarray
        The point of every label: label k is an image of point ``cells[k - 1]``.
    """
    from scipy.spatial import cKDTree

    pts = np.asarray(points, float)
    b = np.broadcast_to(np.asarray(box, float), (3,))
    l0 = (np.prod(b) / len(pts)) ** (1.0 / 3.0)
    dxy = l0 / voxels_per_l0
    sp = np.array([dxy * z_factor, dxy, dxy])
    if shape is None:
        shape = (int(round(b[2] / sp[0])), int(round(b[1] / sp[1])), int(round(b[0] / sp[2])))
    nz, ny, nx = (int(v) for v in shape)
    c = b / 2 if centre is None else np.asarray(centre, float)
    R = rotation_to(normal)
    wrapped = np.mod(pts, b)
    tree = cKDTree(wrapped, boxsize=b)
    keys = np.empty((nz, ny * nx), dtype=np.int64)
    yy, xx = np.meshgrid((np.arange(ny) - (ny - 1) / 2) * sp[1], (np.arange(nx) - (nx - 1) / 2) * sp[2],
                         indexing="ij")
    n = len(pts)
    for k in range(nz):
        q = np.stack([xx.ravel(), yy.ravel(), np.full(xx.size, (k - (nz - 1) / 2) * sp[0])], axis=1)
        world = q @ R + c  # R^T q for each row
        w = np.mod(world, b)
        w[w >= b] = 0.0
        _, idx = tree.query(w)
        image = np.round((world - wrapped[idx]) / b).astype(np.int64) + 512  # which image of the point
        keys[k] = ((image[:, 0] * 1024 + image[:, 1]) * 1024 + image[:, 2]) * n + idx
    uniq, inv = np.unique(keys, return_inverse=True)
    return (inv.reshape(nz, ny, nx) + 1).astype(np.int32), sp, (uniq % n).astype(np.int64)
