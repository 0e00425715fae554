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
