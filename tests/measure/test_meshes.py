"""Mesh sources against exact Voronoi polyhedra."""

import numpy as np
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate
from hitgeom.measure.meshes import from_cell_meshes, from_surface_mesh


@pytest.fixture(scope="module")
def voronoi():
    points, box = data.random_points(300, seed=8)
    t = tessellate(points, box)
    keep = ~t.facet_zero_area
    shifted = np.any(t.facet_shifts != 0, axis=1) & keep
    bad = set(t.facet_pairs[shifted].ravel().tolist())
    inner = np.array([i for i in range(t.n_cells) if i not in bad])  # cells whose facets all lie in the box frame
    return t, inner


def _fans(t, f, centre):
    """Fan triangles of facet f oriented away from ``centre``."""
    poly = t.facet_polygon(f)
    m = poly.mean(axis=0)
    tris = []
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        if np.dot(np.cross(a - m, b - m), m - centre) < 0:
            a, b = b, a
        tris.append((m, a, b))
    return tris


def test_multimaterial_surface_is_exact(voronoi, tmp_path):
    import meshio

    t, inner = voronoi
    inset = set(inner.tolist())
    pts, faces, labs = [], [], []
    for f in np.flatnonzero(~t.facet_zero_area):
        i, j = t.facet_pairs[f]
        if i not in inset and j not in inset:
            continue
        for tri in _fans(t, f, t.points[i]):  # oriented from i to j
            faces.append([len(pts), len(pts) + 1, len(pts) + 2])
            pts.extend(tri)
            labs.append([i + 1 if i in inset else 0, j + 1 if j in inset else 0])
    mesh = meshio.Mesh(np.array(pts), [("triangle", np.array(faces))], cell_data={"BoundaryLabels": [np.array(labs)]})
    path = tmp_path / "tissue.vtu"
    mesh.write(path)
    types = {i + 1: "AB"[i % 2] for i in inner}
    tis = from_surface_mesh(path, types=types)
    got = tis.cells.set_index("label")
    np.testing.assert_allclose(got.loc[inner + 1, "volume"], t.volumes[inner], rtol=1e-9)
    np.testing.assert_allclose(got.loc[inner + 1, "area"], t.areas[inner], rtol=1e-9)
    np.testing.assert_allclose(got.loc[inner + 1, "x"], t.centroids[inner, 0], atol=1e-9)
    np.testing.assert_allclose(got.loc[inner + 1, "gzz"], t.gyration_tensors[inner, 2, 2], rtol=1e-8)
    # contacts between two kept cells: exact areas and normals
    ref = {(int(i) + 1, int(j) + 1): (a, n) for (i, j), a, n in zip(t.facet_pairs, t.facet_areas, t.facet_normals)}
    for row in tis.facets.itertuples():
        a, n = ref[(row.i, row.j)]
        assert row.area == pytest.approx(a, rel=1e-9)
        np.testing.assert_allclose([row.nx, row.ny, row.nz], n, atol=1e-9)
    # reversed orientation convention reads the same
    mesh.cell_data["BoundaryLabels"] = [np.array(labs)[:, ::-1]]
    mesh.write(path)
    tis2 = from_surface_mesh(path, types=types)
    np.testing.assert_allclose(tis2.cells["volume"], tis.cells["volume"], rtol=1e-12)


def test_cell_meshes(voronoi):
    import trimesh

    t, inner = voronoi
    sel = inner[:40]
    meshes = {}
    for i in sel:
        tris = [tri for f in np.flatnonzero(~t.facet_zero_area & ((t.facet_pairs[:, 0] == i) | (t.facet_pairs[:, 1] == i)))
                for tri in _fans(t, f, t.points[i])]
        v = np.array(tris).reshape(-1, 3)
        meshes[i + 1] = trimesh.Trimesh(v, np.arange(len(v)).reshape(-1, 3), process=True)
    tis = from_cell_meshes(meshes, types={i + 1: "AB"[i % 2] for i in sel})
    got = tis.cells.set_index("label")
    np.testing.assert_allclose(got.loc[sel + 1, "volume"], t.volumes[sel], rtol=1e-9)
    np.testing.assert_allclose(got.loc[sel + 1, "area"], t.areas[sel], rtol=1e-9)
    ref = {(int(i) + 1, int(j) + 1): a for (i, j), a in zip(t.facet_pairs, t.facet_areas)}
    rel = [row.area / ref[(row.i, row.j)] - 1 for row in tis.facets.itertuples()]
    assert len(rel) > 10
    np.testing.assert_allclose(rel, 0.0, atol=1e-9)


def test_mesh_errors(tmp_path):
    import meshio

    with pytest.raises(FileNotFoundError):
        from_surface_mesh(tmp_path / "none.vtu", types={})
    mesh = meshio.Mesh(np.eye(3), [("triangle", np.array([[0, 1, 2]]))])
    mesh.write(tmp_path / "plain.vtu")
    with pytest.raises(ValueError, match="carry no pair of labels"):
        from_surface_mesh(tmp_path / "plain.vtu", types={})
    import trimesh

    open_box = trimesh.creation.box()
    open_box.faces = open_box.faces[:-1]
    with pytest.raises(ValueError, match="not closed"):
        from_cell_meshes({1: open_box}, types={1: "A"})


@pytest.mark.parametrize("suffix", [".vtp", ".vtk"])
def test_pyvista_surface_nets_as_vtp_and_legacy_vtk(tmp_path, suffix, capsys):
    """What pyvista's SurfaceNets writes (quads, cell data ``boundary_labels``), saved as XML
    .vtp or legacy POLYDATA .vtk (which meshio cannot read, and exits on): volumes are the
    voxel volumes, and meshio's complaints do not reach the screen."""
    pv = pytest.importorskip("pyvista")
    from hitgeom import data

    pts, box = data.random_points(27, seed=2)
    lab, sp = data.rasterize(pts, box, voxels_per_l0=8)
    lab = np.pad(lab, 1)
    img = pv.ImageData(dimensions=lab.shape[::-1], spacing=sp[::-1])
    img.point_data["labels"] = lab.ravel(order="C")
    path = tmp_path / f"cells{suffix}"
    img.contour_labels(boundary_style="all", smoothing=False).save(path)
    types = {int(v): "AB"[int(v) % 2] for v in np.unique(lab) if v}
    t = from_surface_mesh(path, types=types)
    assert len(t.cells) == 27
    np.testing.assert_allclose(t.cells["volume"], np.bincount(lab.ravel())[t.cells["label"]] * np.prod(sp),
                               rtol=1e-9)
    out = capsys.readouterr()
    assert "Error" not in out.out + out.err


def test_touching_cubes_of_two_triangles_a_face():
    """Six unit cubes of 12 triangles each, in a 3 x 2 block: coarse meshes whose facing
    triangles need not share centroids. Every shared face is one contact of area 1 with its
    axis normal; every cube is exposed (touches background)."""
    trimesh = pytest.importorskip("trimesh")
    meshes, k = {}, 1
    for i in range(3):
        for j in range(2):
            m = trimesh.creation.box(extents=(1, 1, 1))
            m.apply_translation((i, j, 0))
            meshes[k], k = m, k + 1
    t = from_cell_meshes(meshes, types={k: "AB"[k % 2] for k in meshes})
    np.testing.assert_allclose(t.cells["volume"], 1.0)
    np.testing.assert_allclose(t.cells["area"], 6.0)
    pairs = {(int(i), int(j)) for i, j in zip(t.facets["i"], t.facets["j"])}
    assert pairs == {(1, 2), (1, 3), (2, 4), (3, 4), (3, 5), (4, 6), (5, 6)}
    np.testing.assert_allclose(t.facets["area"], 1.0)
    np.testing.assert_allclose(np.abs(t.facets[["nx", "ny", "nz"]]).max(axis=1), 1.0)
    assert t.cells["background"].all()
