"""A tissue from cell meshes: one multi-material surface, or one closed surface per cell.

Volumes, centroids and second moments are exact for the polyhedra the meshes describe (signed
tetrahedra from a per-cell reference point, by the divergence theorem).

- A *multi-material surface* (meshio: VTK/VTU/PLY/...; pyvista's ``contour_labels`` output, or
  delaunay-watershed-3d's) has triangles that carry the two labels they separate, as cell data
  ``BoundaryLabels`` (n, 2) or ``label1`` / ``label2``. Contact areas are exact sums of the
  triangles between two labels. The file may orient triangles from the first label to the
  second or the reverse; the orientation is read off the signed volumes.
- *One closed surface per cell* (trimesh: PLY, OBJ, STL, ...): contacts are the triangles of one
  cell whose centroids lie within ``contact_distance`` of a facing triangle (opposed normals) of
  another cell; a contact's area is the mean of both sides; a cell with
  more than 5 % of its surface facing no other cell touches background.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from .tissue import Tissue
from .types import resolve_types

_LABEL_KEYS = (("BoundaryLabels",), ("boundary_labels",), ("label1", "label2"))


def _triangle_moments(owner, n_owner, v0, v1, v2, sign):
    """Per-owner volume, first and second moments of the signed tetrahedra (ref, v0, v1, v2),
    with ``ref`` the owner's mean triangle vertex. Returns vol (n,), centroid (n, 3),
    gyration about the centroid per unit volume (n, 3, 3)."""
    cnt = np.bincount(owner, minlength=n_owner).astype(float)
    ref = np.stack([np.bincount(owner, weights=(v0[:, d] + v1[:, d] + v2[:, d]) / 3, minlength=n_owner)
                    for d in range(3)], axis=1) / np.maximum(cnt, 1)[:, None]
    a, b, c = v0 - ref[owner], v1 - ref[owner], v2 - ref[owner]
    vt = sign * np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    vol = np.bincount(owner, weights=vt, minlength=n_owner)
    s = a + b + c
    m1 = np.stack([np.bincount(owner, weights=vt * s[:, d] / 4.0, minlength=n_owner) for d in range(3)], axis=1)
    m2 = np.zeros((n_owner, 3, 3))
    for p in range(3):
        for q in range(p, 3):
            w = vt / 20.0 * (a[:, p] * a[:, q] + b[:, p] * b[:, q] + c[:, p] * c[:, q] + s[:, p] * s[:, q])
            m2[:, p, q] = m2[:, q, p] = np.bincount(owner, weights=w, minlength=n_owner)
    cen_rel = m1 / np.where(vol != 0, vol, 1)[:, None]
    gyr = m2 / np.where(vol != 0, vol, 1)[:, None, None] - cen_rel[:, :, None] * cen_rel[:, None, :]
    return vol, ref + cen_rel, gyr


def _cells_frame(labels, types, vol, cen, gyr, area, background_flag, shape=None):
    type_names = resolve_types(types, labels, shape=shape)
    return pd.DataFrame({
        "label": labels, "type": type_names, "x": cen[:, 0], "y": cen[:, 1], "z": cen[:, 2],
        "volume": vol, "area": area,
        "gxx": gyr[:, 0, 0], "gyy": gyr[:, 1, 1], "gzz": gyr[:, 2, 2],
        "gxy": gyr[:, 0, 1], "gxz": gyr[:, 0, 2], "gyz": gyr[:, 1, 2],
        "cut": False, "background": background_flag,
    })


def _pick_types(type_names, interface_types):
    present = sorted(set(type_names))
    if interface_types is None:
        if len(present) > 2:
            raise ValueError(f"the tissue has {len(present)} cell types ({', '.join(present)}): name the interface pair")
        return tuple(present)
    return tuple(str(t) for t in interface_types)


def _read_mesh_file(path: Path):
    """A meshio mesh from a file: meshio first, then pyvista (VTK's own reader: .vtp and legacy
    POLYDATA .vtk, which meshio does not read), with a one-line error when neither can."""
    import contextlib
    import io

    import meshio

    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            return meshio.read(path)
    except (Exception, SystemExit) as exc:  # meshio raises many kinds, and exits on some files
        first = exc
    try:
        import pyvista as pv
    except ImportError:
        raise ValueError(f"cannot read {path} as a mesh ({first}); pyvista reads more VTK files: "
                         "pip install pyvista") from None
    try:
        grid = pv.read(path)
        if hasattr(grid, "cast_to_unstructured_grid"):
            grid = grid.cast_to_unstructured_grid()
        return pv.to_meshio(grid)
    except (Exception, SystemExit) as exc:
        raise ValueError(f"cannot read {path} as a mesh: {exc}") from None


def _read_surface(mesh, labels_key):
    if isinstance(mesh, (str, Path)):
        path = Path(mesh)
        if not path.exists():
            raise FileNotFoundError(f"no such mesh file: {path}")
        mesh = _read_mesh_file(path)
    # triangles, and quads (SurfaceNets writes quads) split in two along a diagonal
    tri_blocks = [i for i, blk in enumerate(mesh.cells) if blk.type in ("triangle", "quad")]
    if not tri_blocks:
        raise ValueError("the mesh has no triangles or quads")

    def split(i, a):
        a = np.asarray(a)
        if mesh.cells[i].type == "triangle":
            return a
        return np.concatenate([a, a])  # the second triangles of the quads follow the first ones

    def triangles(i):
        c = np.asarray(mesh.cells[i].data)
        return c if mesh.cells[i].type == "triangle" else np.concatenate([c[:, [0, 1, 2]], c[:, [0, 2, 3]]])

    faces = np.concatenate([triangles(i) for i in tri_blocks])
    keys = [labels_key] if labels_key else None
    data = mesh.cell_data
    lab = None
    for ks in ([keys] if keys else _LABEL_KEYS):
        ks = tuple(ks) if not isinstance(ks, str) else (ks,)
        if all(k in data for k in ks):
            parts = [np.concatenate([split(i, data[k][i]) for i in tri_blocks]) for k in ks]
            lab = parts[0].reshape(len(faces), -1) if len(ks) == 1 else np.stack([p.ravel() for p in parts], axis=1)
            break
    if lab is None or lab.shape[1] != 2:
        raise ValueError(
            "the mesh's triangles carry no pair of labels: expected cell data 'BoundaryLabels' or "
            "'boundary_labels' (n, 2) "
            f"or 'label1' and 'label2'; it has {', '.join(data) or 'none'}"
        )
    return np.asarray(mesh.points, float), faces.astype(np.int64), lab.astype(np.int64)


def from_surface_mesh(mesh, *, types, background: int = 0, labels_key=None, interface_types=None,
                      unit: str = "um") -> Tissue:
    """A tissue from one multi-material triangle surface (see the module notes).

    Parameters
    ----------
    mesh : path or meshio.Mesh
    types : mapping, Series or CSV path (label,type)
    background : int
        Label of the outside; negative labels count as background too.
    labels_key : str, optional
        Name of the (n, 2) cell-data array with the label pairs.
    """
    pts, faces, lab = _read_surface(mesh, labels_key)
    v0, v1, v2 = pts[faces[:, 0]], pts[faces[:, 1]], pts[faces[:, 2]]
    cross = np.cross(v1 - v0, v2 - v0)
    tri_area = 0.5 * np.linalg.norm(cross, axis=1)
    ok = tri_area > 0
    v0, v1, v2, cross, tri_area, lab = v0[ok], v1[ok], v2[ok], cross[ok], tri_area[ok], lab[ok]
    is_bg = (lab == background) | (lab < 0)
    labels = np.unique(lab[~is_bg])
    pos = pd.Series(np.arange(len(labels)), index=labels)
    n = len(labels)
    # every triangle bounds each of its (non-background) labels, with opposite orientations
    side_owner, side_sign, side_idx = [], [], []
    for col, sgn in ((0, 1.0), (1, -1.0)):
        m = ~is_bg[:, col]
        side_owner.append(pos.loc[lab[m, col]].to_numpy())
        side_sign.append(np.full(m.sum(), sgn))
        side_idx.append(np.flatnonzero(m))
    owner = np.concatenate(side_owner)
    sign = np.concatenate(side_sign)
    idx = np.concatenate(side_idx)
    vol, cen, gyr = _triangle_moments(owner, n, v0[idx], v1[idx], v2[idx], sign)
    convention = 1.0 if vol.sum() >= 0 else -1.0  # triangles oriented label1 -> label2, or back
    flip = np.sign(vol)
    if np.any(flip != convention):
        bad = labels[flip != convention][:5]
        raise ValueError(f"the surfaces of labels {bad.tolist()} are not consistently oriented or not closed")
    vol = np.abs(vol)
    area = np.bincount(owner, weights=tri_area[idx], minlength=n)
    touches_bg = np.zeros(n, dtype=bool)
    for col in (0, 1):
        m = is_bg[:, 1 - col] & ~is_bg[:, col]
        touches_bg[pos.loc[lab[m, col]].to_numpy()] = True
    # contacts between two cells
    cp = ~is_bg.any(axis=1)
    lo, hi = np.minimum(lab[cp, 0], lab[cp, 1]), np.maximum(lab[cp, 0], lab[cp, 1])
    unit_n = cross[cp] / (2 * tri_area[cp, None]) * convention
    unit_n = np.where((lab[cp, 0] == lo)[:, None], unit_n, -unit_n)  # from lo to hi
    key = lo * (labels.max() + 1) + hi
    uk, inv = np.unique(key, return_inverse=True)
    a = tri_area[cp]
    farea = np.bincount(inv, weights=a)
    tc = (v0[cp] + v1[cp] + v2[cp]) / 3
    fc = np.stack([np.bincount(inv, weights=a * tc[:, d]) for d in range(3)], axis=1) / farea[:, None]
    fn = np.stack([np.bincount(inv, weights=a * unit_n[:, d]) for d in range(3)], axis=1)
    fn /= np.maximum(np.linalg.norm(fn, axis=1), 1e-300)[:, None]
    fi, fj = np.divmod(uk, labels.max() + 1)
    cells = _cells_frame(labels, types, vol, cen, gyr, area, touches_bg)
    facets = pd.DataFrame({"i": fi, "j": fj, "area": farea, "x": fc[:, 0], "y": fc[:, 1], "z": fc[:, 2],
                           "nx": fn[:, 0], "ny": fn[:, 1], "nz": fn[:, 2]})
    return Tissue(cells=cells, facets=facets, box=None,
                  types=_pick_types(cells["type"].astype(str), interface_types), unit=unit,
                  source="mesh")


def _facing_triangles(tc, outward, owner, v0, v1, v2, distance):
    """For every triangle, the cell of a triangle of another cell that faces it (normals within
    ~25 degrees of opposite) with this triangle's centroid within ``distance`` of its plane and
    inside it; -1 where none does. Exact for meshes of any fineness (two touching cubes of
    two triangles a face), unlike a match of centroids."""
    from scipy.spatial import cKDTree

    other = np.full(len(tc), -1)
    reach = float(np.max(np.linalg.norm(np.stack([v0, v1, v2]) - tc, axis=2))) + distance
    pairs = cKDTree(tc).query_pairs(reach, output_type="ndarray")
    if len(pairs) == 0:
        return other
    a = np.concatenate([pairs[:, 0], pairs[:, 1]])
    b = np.concatenate([pairs[:, 1], pairs[:, 0]])
    keep = (owner[a] != owner[b]) & (np.einsum("ij,ij->i", outward[a], outward[b]) < -0.9)
    a, b = a[keep], b[keep]
    height = np.einsum("ij,ij->i", tc[a] - v0[b], outward[b])
    p = tc[a] - height[:, None] * outward[b]  # the centroid projected onto b's plane
    e0, e1, e2 = v1[b] - v0[b], v2[b] - v0[b], p - v0[b]
    d00, d01, d11 = (np.einsum("ij,ij->i", x, y) for x, y in ((e0, e0), (e0, e1), (e1, e1)))
    d20, d21 = np.einsum("ij,ij->i", e2, e0), np.einsum("ij,ij->i", e2, e1)
    den = np.where(np.abs(d00 * d11 - d01 * d01) > 0, d00 * d11 - d01 * d01, np.inf)
    s, t = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    tol = 1e-9
    hit = (np.abs(height) < distance) & (s >= -tol) & (t >= -tol) & (s + t <= 1 + tol)
    a, b = a[hit], b[hit]
    first = np.unique(a, return_index=True)[1]
    other[a[first]] = owner[b[first]]
    return other


def from_cell_meshes(meshes: Mapping, *, types, contact_distance: float | None = None,
                     interface_types=None, unit: str = "um") -> Tissue:
    """A tissue from one closed triangle surface per cell.

    Parameters
    ----------
    meshes : mapping label -> trimesh.Trimesh or mesh file path
    types : mapping, Series or CSV path (label,type)
    contact_distance : float, optional
        A triangle is in contact with another cell when its centroid lies within this distance
        of a facing triangle of that cell (projected inside it); default 0.05 l0.
    """
    import trimesh

    labels, verts, owners = [], [], []
    for k, (label, m) in enumerate(sorted(meshes.items())):
        if isinstance(m, (str, Path)):
            if not Path(m).exists():
                raise FileNotFoundError(f"no such mesh file: {m}")
            m = trimesh.load(m, force="mesh")
        if not m.is_watertight:
            raise ValueError(f"the mesh of cell {label} is not closed (watertight): its volume is undefined")
        tri = np.asarray(m.triangles, float)
        labels.append(int(label))
        verts.append(tri)
        owners.append(np.full(len(tri), k))
    labels = np.array(labels)
    tri = np.concatenate(verts)
    owner = np.concatenate(owners)
    n = len(labels)
    v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
    vol, cen, gyr = _triangle_moments(owner, n, v0, v1, v2, np.ones(len(tri)))
    if np.any(vol <= 0):
        vol, cen, gyr = _triangle_moments(owner, n, v0, v1, v2, np.where(vol[owner] < 0, -1.0, 1.0))
    cross = np.cross(v1 - v0, v2 - v0)
    ta = 0.5 * np.linalg.norm(cross, axis=1)
    area = np.bincount(owner, weights=ta, minlength=n)
    tc = (v0 + v1 + v2) / 3
    outward = cross / np.maximum(2 * ta, 1e-300)[:, None] * np.where(vol[owner] >= 0, 1.0, -1.0)[:, None]
    if contact_distance is None:
        contact_distance = 0.05 * float(np.mean(vol)) ** (1 / 3)
    other = _facing_triangles(tc, outward, owner, v0, v1, v2, contact_distance)
    matched = other >= 0
    unmatched_area = np.bincount(owner[~matched], weights=ta[~matched], minlength=n)
    touches_bg = unmatched_area > 0.05 * area
    a_own, b_own = owner[matched], other[matched]
    lo, hi = np.minimum(a_own, b_own), np.maximum(a_own, b_own)
    unit_n = np.where((a_own == lo)[:, None], outward[matched], -outward[matched])
    key = lo * n + hi
    uk, inv = np.unique(key, return_inverse=True)
    w = ta[matched]
    farea = np.bincount(inv, weights=w) / 2.0  # both cells' triangles were counted
    fc = np.stack([np.bincount(inv, weights=w * tc[matched, d]) for d in range(3)], axis=1) / (2 * farea[:, None])
    fn = np.stack([np.bincount(inv, weights=w * unit_n[:, d], minlength=len(uk)) for d in range(3)],
                  axis=1).astype(float).reshape(-1, 3)
    fn /= np.maximum(np.linalg.norm(fn, axis=1), 1e-300)[:, None]
    fi, fj = np.divmod(uk, n)
    cells = _cells_frame(labels, types, np.abs(vol), cen, gyr, area, touches_bg)
    facets = pd.DataFrame({"i": labels[fi], "j": labels[fj], "area": farea,
                           "x": fc[:, 0], "y": fc[:, 1], "z": fc[:, 2],
                           "nx": fn[:, 0], "ny": fn[:, 1], "nz": fn[:, 2]})
    return Tissue(cells=cells, facets=facets, box=None,
                  types=_pick_types(cells["type"].astype(str), interface_types), unit=unit,
                  source="mesh")
