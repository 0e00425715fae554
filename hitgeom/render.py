"""Pictures of tissues (pyvista, off screen): cells coloured by their long-axis length, with the
long axes drawn as rods, like the paper's figure 2a.

Needs the ``render`` extra (``pip install 'hitgeom[render]'``: pyvista and VTK; off-screen
rendering works with the PyPI VTK wheel, no X server).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyvista():
    try:
        import pyvista as pv
    except ImportError:
        raise ValueError("rendering needs pyvista: pip install 'hitgeom[render]'") from None
    pv.OFF_SCREEN = True
    return pv


def long_axes(tess):
    """Per cell: unit long axis (eigenvector of the largest gyration eigenvalue) and its length
    2 sqrt(5 lambda_max) (the full length of a uniform rod with that second moment), in l0."""
    w, v = np.linalg.eigh(tess.gyration_tensors)
    return v[:, :, 2], 2.0 * np.sqrt(5.0 * np.maximum(w[:, 2], 0.0))


def render_cells(tess, types, path, *, cell_type=1, interface_only: bool = True, window_size=(1200, 900),
                 rods: bool = True, cmap: str = "viridis") -> Path:
    """Render the cells of one type to a PNG.

    Parameters
    ----------
    tess : Tessellation
    types : (N,) array
        Cell types (0/1 codes or names).
    path : path
        PNG to write.
    cell_type : int or str
        The type shown.
    interface_only : bool
        Show only cells of that type with a heterotypic facet (the interface layer, as in the
        paper's figure); otherwise all cells of the type.
    rods : bool
        Draw each cell's long axis as a rod through its centroid.

    Returns
    -------
    Path
    """
    from .geometry.export import cell_polygons

    pv = _pyvista()
    types = np.asarray(types)
    show = types == cell_type
    if not show.any():
        raise ValueError(f"no cell of type {cell_type!r} (types present: {sorted(set(types.tolist()))})")
    if interface_only:
        i, j = tess.facet_pairs.T
        het = (types[i] != types[j]) & ~tess.facet_zero_area
        at = np.zeros(len(types), bool)
        at[i[het]] = True
        at[j[het]] = True
        show &= at
        if not show.any():
            raise ValueError(f"no cell of type {cell_type!r} touches the other type: nothing at an interface")
    axis, length = long_axes(tess)
    pts, blocks, cell_of, _ = cell_polygons(tess)
    faces, scal = [], []
    for k, conn in blocks.items():
        sel = show[cell_of[k]]
        if sel.any():
            c = conn[sel]
            faces.append(np.hstack([np.full((len(c), 1), k), c]).ravel())
            scal.append(length[cell_of[k][sel]])
    mesh = pv.PolyData(pts, np.concatenate(faces))
    mesh.cell_data["long axis (l0)"] = np.concatenate(scal)
    mesh = mesh.clean()
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.add_mesh(mesh, scalars="long axis (l0)", cmap=cmap, show_edges=True, edge_color="k",
                     line_width=0.5, opacity=0.55)
    if rods:
        idx = np.flatnonzero(show)
        # centroids in each cell's own frame (next to its point, where its polygons are)
        d = tess.centroids[idx] - tess.points[idx]
        cen = tess.points[idx] + d - tess.box * np.round(d / tess.box)
        cloud = pv.PolyData(cen)
        cloud["axis"] = axis[idx] * (0.8 * length[idx])[:, None]
        rod = pv.Cylinder(radius=0.04, height=1.0, resolution=12)
        plotter.add_mesh(cloud.glyph(orient="axis", scale="axis", factor=1.0, geom=rod), color="crimson")
    plotter.camera_position = "xz"
    plotter.camera.elevation = 20
    plotter.camera.azimuth = 30
    path = Path(path)
    plotter.screenshot(str(path))
    plotter.close()
    return path
