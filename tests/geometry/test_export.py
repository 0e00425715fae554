"""VTK export: each cell's polygons close around it in its own frame and carry its data."""

import meshio
import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate
from hitgeom.geometry.export import cell_polygons, to_vtk


def _poly_area(P):
    k = P.shape[1]
    cr = sum(np.cross(P[:, a], P[:, (a + 1) % k]) for a in range(k))
    return 0.5 * np.linalg.norm(cr, axis=1)


@pytest.mark.parametrize("n", [8, 64, 200])  # 200: the periodic triangulation's rings
def test_polygons_rebuild_each_cells_surface_and_volume_in_its_frame(n):
    """Each polygon turns counterclockwise seen from outside its cell: the signed pyramids from
    the cell's point sum to its volume."""
    p, box = data.random_points(n, seed=2)
    t = tessellate(p, box)
    pts, blocks, cell_of, _ = cell_polygons(t)
    area = np.zeros(n)
    vol = np.zeros(n)
    for k, conn in blocks.items():
        P = pts[conn]
        a = _poly_area(P)
        np.add.at(area, cell_of[k], a)
        # pyramid from the cell's own point: needs the polygons in the cell's frame (shifts right)
        c = P.mean(axis=1)
        nrm = sum(np.cross(P[:, j], P[:, (j + 1) % k]) for j in range(k))
        nrm /= np.linalg.norm(nrm, axis=1)[:, None]
        h = np.einsum("ij,ij->i", c - t.points[cell_of[k]], nrm)  # > 0: the normal points out
        np.add.at(vol, cell_of[k], a * h / 3.0)
    np.testing.assert_allclose(area, t.areas, rtol=1e-10)
    np.testing.assert_allclose(vol, t.volumes, rtol=1e-10)


def test_vtu_file_carries_cell_data(tmp_path):
    p, box = data.random_points(27, seed=4)
    t = tessellate(p, box)
    out = to_vtk(t, tmp_path / "cells.vtu", cell_data={"type": np.arange(27) % 2})
    m = meshio.read(out)
    cell = np.concatenate(m.cell_data["cell"])
    typ = np.concatenate(m.cell_data["type"])
    np.testing.assert_array_equal(typ, cell % 2)
    assert set(cell) == set(range(27))
    with pytest.raises(ValueError, match="one value per cell"):
        to_vtk(t, tmp_path / "x.vtu", cell_data={"type": [0, 1]})
