"""Tessellations as VTK files for ParaView (and anything that reads VTU)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def cell_polygons(tess):
    """Every cell's surface as polygons in the cell's own (unwrapped) frame.

    Each facet appears twice, once per cell, so a cell's polygons close around it even across
    the periodic boundary; every polygon turns counterclockwise seen from outside its cell (its
    normal points out), as mesh tools expect of a closed surface. Returns ``points`` (P, 3), a dict ``{k: (n_k, k) connectivity}`` of
    polygons by vertex count, and for each block the owning ``cell`` and the ``facet`` index.
    """
    verts, off, ids = tess._vertex_csr()
    sizes = np.diff(off)
    pairs, shifts = tess.facet_pairs, tess.facet_shifts
    keep = (~tess.facet_zero_area) & (sizes >= 3)
    f_idx = np.flatnonzero(keep)
    lengths = sizes[f_idx]
    start = np.zeros(len(f_idx), dtype=np.int64)  # where each kept ring starts in the output
    np.cumsum(lengths[:-1], out=start[1:])
    ring = np.repeat(off[f_idx] - start, lengths) + np.arange(int(lengths.sum()))
    coords_i = verts[ids[ring]]
    owner_f = np.repeat(f_idx, lengths)
    coords_j = coords_i - shifts[owner_f] * tess.box  # the same facet in the frame of cell j
    points = np.concatenate([coords_i, coords_j])
    n = len(coords_i)
    blocks, cell_of, facet_of = {}, {}, {}
    for k in np.unique(sizes[f_idx]):
        sel = sizes[f_idx] == k
        base = start[sel][:, None] + np.arange(k)[None, :]
        blocks[int(k)] = np.concatenate([base, n + base[:, ::-1]])
        cell_of[int(k)] = np.concatenate([pairs[f_idx[sel], 0], pairs[f_idx[sel], 1]])
        facet_of[int(k)] = np.concatenate([f_idx[sel], f_idx[sel]])
    return points, blocks, cell_of, facet_of


def to_vtk(tess, path, *, cell_data: dict | None = None) -> Path:
    """Write a tessellation as a VTU file of polygons (each cell's facets), for ParaView.

    Parameters
    ----------
    tess : Tessellation
    path : path
        Output file (``.vtu``; any extension meshio knows for unstructured grids works).
    cell_data : dict, optional
        Extra per-cell arrays (N,), e.g. ``{"type": types}``; every polygon carries its cell's
        value. Always written: ``cell``, ``volume``, ``shape_index``, ``facet_area``.

    Returns
    -------
    Path
    """
    import meshio

    from .._atomic import atomic_path

    points, blocks, cell_of, facet_of = cell_polygons(tess)
    per_cell = {"volume": tess.volumes, "shape_index": tess.shape_indices}
    for name, values in (cell_data or {}).items():
        values = np.asarray(values)
        if values.shape[:1] != (tess.n_cells,):
            raise ValueError(f"cell_data {name!r} must have one value per cell ({tess.n_cells}); got {values.shape}")
        per_cell[name] = values
    cells = [("polygon", conn) for conn in blocks.values()]
    data = {"cell": [cell_of[k] for k in blocks], "facet_area": [tess.facet_areas[facet_of[k]] for k in blocks]}
    for name, values in per_cell.items():
        data[name] = [values[cell_of[k]] for k in blocks]
    path = Path(path)
    mesh = meshio.Mesh(points, cells, cell_data=data)
    with atomic_path(path) as tmp:
        mesh.write(tmp, file_format="vtu")
    return path
