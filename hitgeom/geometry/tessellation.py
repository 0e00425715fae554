"""The periodic 3D Voronoi tessellation of cell centres, with exact geometry and gradients."""

from __future__ import annotations

import numpy as np

from . import _gradients, _moments, _rings
from ._arrays import Facets, Mesh
from ._facet_order import facet_keys, matching_order, permute_csr
from ._triangulate import triangulate
from ._validate import GeometryError, as_weights, wrap
from .neighbours import neighbour_csr
from .sparse import SparseGradient

#: Facets with area at most this times (mean spacing)^2 count as zero-area (degenerate) facets.
ZERO_AREA_TOL = 1e-12
#: The cells must fill the box to this relative precision. Bowyer-Watson results are exact;
#: Qhull merges nearly cospherical facets, whose tetrahedra then have slightly different
#: circumcentres, so near-degenerate input (a lattice jittered by ~1e-9) fills it to ~1e-9.
VOLUME_RTOL = 1e-9
QHULL_VOLUME_RTOL = 1e-6


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def _counterclockwise(ptr: np.ndarray, coords: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The rings (CSR ``ptr`` into ``coords``) each turned counterclockwise about its facet's
    normal (its area vector, Newell's sum about the ring's first vertex, along the normal)."""
    lengths = np.diff(ptr)
    if coords.shape[0] == 0:
        return coords
    starts, ends = ptr[:-1], ptr[1:] - 1
    seg = np.repeat(np.arange(len(lengths)), lengths)
    pos = np.arange(coords.shape[0])
    nxt = pos + 1
    nxt[ends] = starts
    base = coords[starts][seg]
    area = np.add.reduceat(np.cross(coords - base, coords[nxt] - base), starts, axis=0)
    flip = np.einsum("ij,ij->i", area, normals) < 0.0
    return coords[np.where(flip[seg], starts[seg] + ends[seg] - pos, pos)]


class VoronoiCells:
    """What every periodic Voronoi tessellation derives from its volumes, areas, facets and
    moments: :class:`Tessellation` and :class:`~hitgeom.geometry.periodic.PeriodicVoronoi` share
    it. Subclasses provide ``volumes``, ``areas``, ``facet_pairs``, ``facet_zero_area``,
    ``n_cells``, ``_cell_moments()`` (centroids, gyration tensors) and ``_neighbors`` (None)."""

    @property
    def centroids(self) -> np.ndarray:
        """(N, 3) cell centroids, in the periodic image of ``points[i]``."""
        return self._cell_moments()[0]

    @property
    def gyration_tensors(self) -> np.ndarray:
        """(N, 3, 3) second moments about the centroid per unit volume (length^2)."""
        return self._cell_moments()[1]

    @property
    def shape_indices(self) -> np.ndarray:
        """(N,) shape index s = area / volume^(2/3)."""
        return self.areas / self.volumes ** (2.0 / 3.0)

    def _neighbor_csr(self):
        if self._neighbors is None:
            off, ind = neighbour_csr(self.facet_pairs, self.facet_zero_area, self.n_cells)
            self._neighbors = (_readonly(off), _readonly(ind))
        return self._neighbors

    @property
    def neighbor_offsets(self) -> np.ndarray:
        """(N + 1,) offsets into :attr:`neighbor_indices` (CSR)."""
        return self._neighbor_csr()[0]

    @property
    def neighbor_indices(self) -> np.ndarray:
        """Distinct neighbours of every cell through facets of non-zero area, sorted, in CSR
        form; a cell that touches its own periodic image lists itself."""
        return self._neighbor_csr()[1]

    def neighbors(self, i: int) -> np.ndarray:
        """Sorted distinct neighbours of cell ``i``."""
        off, ind = self._neighbor_csr()
        return ind[off[i] : off[i + 1]]


class Tessellation(VoronoiCells):
    """Periodic Voronoi tessellation of N points in a box (build it with :func:`tessellate`).

    Cell quantities are indexed like the points; facet quantities run over the F facets, each
    periodic facet listed once. Lengths are in the units of the points (hitgeom's simulations
    use the mean cell volume as unit volume, so lengths are in units of l0 = (V/N)^(1/3)).

    Attributes
    ----------
    points : (N, 3) float ndarray
        The points in the tessellation's frame, to which facet shifts, centroids, facet centroids
        and vertices refer. From :func:`tessellate` they are wrapped into [0, L). From a
        :class:`~hitgeom.geometry.kinetic.KineticTriangulation` they are the engine's
        continuously moved positions, periodic images of the points passed in that may lie up to
        ``kinetic.DRIFT_LIMIT`` mean spacings outside the box; ``wrap(points, box)`` wraps them.
    box : (3,) float ndarray
        Box side lengths (Lx, Ly, Lz).
    volumes : (N,) float ndarray
        Cell volumes; they sum to the box volume.
    areas : (N,) float ndarray
        Cell surface areas (sum of the cell's facet areas).
    n_faces : (N,) int ndarray
        Number of facets of non-zero area of each cell.
    centroids : (N, 3) float ndarray
        Cell centroids, in the periodic image of ``points[i]`` (not wrapped).
    gyration_tensors : (N, 3, 3) float ndarray
        Second moment of each polyhedron about its centroid per unit volume,
        ``G = (1/V) int (x - c)(x - c)^T dV`` (units length^2). Its largest eigenvector is the
        cell's long axis.
    shape_indices : (N,) float ndarray
        ``areas / volumes**(2/3)``.
    facet_pairs : (F, 2) int ndarray
        The two cells of each facet, ``i <= j`` (``i == j`` when a cell touches its own image,
        as in very small systems).
    facet_shifts : (F, 3) int ndarray
        The facet separates cell i from the image of cell j at ``points[j] + box * shift``.
    facet_areas : (F,) float ndarray
    facet_centroids : (F, 3) float ndarray
        In the frame of cell i (near ``points[i]``).
    facet_normals : (F, 3) float ndarray
        Unit normals pointing from cell i towards cell j.
    facet_zero_area : (F,) bool ndarray
        Facets whose area is at most ``ZERO_AREA_TOL`` l0^2: the degenerate facets of lattices
        with 5+ cospherical points. They carry no neighbour relation and no gradient.
    """

    def __init__(self, points: np.ndarray, box: np.ndarray, *, zero_area_tol: float = ZERO_AREA_TOL,
                 method: str = "auto", triangulation=None, periodic=None):
        self._box = box
        self._points = points
        n = points.shape[0]
        spacing = float(np.prod(box) / n) ** (1.0 / 3.0)
        self._spacing = spacing
        self._zero_tol = zero_area_tol * spacing**2
        self._periodic = periodic
        self._tri = self._mesh = self._facets = None
        self._moments = self._grad = self._neighbors = self._vertices = None
        if periodic is not None:
            # the periodic triangulation's cells (hitgeom.geometry.periodic.PeriodicVoronoi): the
            # extended set's rings are built only where the sparse gradients need them
            self._facet_pairs, self._facet_shifts = periodic.facet_pairs, periodic.facet_shifts
            self._facet_areas, self._facet_centroids = periodic.facet_areas, periodic.facet_centroids
            self._facet_normals = periodic.facet_normals
            self._volumes, self._areas, self._n_faces = periodic.volumes, periodic.areas, periodic.n_faces
            return
        self._adopt(*self._build(method, triangulation))

    def _build(self, method, triangulation):
        """The extended set's triangulation (``triangulation`` where given and its cells close)
        and its geometry (:meth:`_geometry`)."""
        points, box = self._points, self._box
        tri = triangulate(points, box, method) if triangulation is None else triangulation
        built = self._geometry(tri, VOLUME_RTOL if tri.method == "bowyer-watson" else QHULL_VOLUME_RTOL)
        if built is None and triangulation is not None:
            points = wrap(points, box)  # a kept triangulation that does not close: start afresh
            self._points = points
            tri = triangulate(points, box, method)
            built = self._geometry(tri, VOLUME_RTOL if tri.method == "bowyer-watson" else QHULL_VOLUME_RTOL)
        if built is None and tri.method == "bowyer-watson":
            # the fast path's triangulation did not close every cell: rebuild with Qhull
            tri = triangulate(points, box, "qhull")
            built = self._geometry(tri, QHULL_VOLUME_RTOL)
        if built is None:
            raise GeometryError(
                "the Voronoi cells of these points do not fill the box to within "
                f"{QHULL_VOLUME_RTOL:g}: the configuration is too close to degenerate for double "
                "precision (perturb it slightly)"
            )
        return tri, built

    def _adopt(self, tri, built) -> None:
        """Take every cell and facet array from the extended set's triangulation."""
        self._periodic = None
        self._tri = tri
        mesh, facets, nrm, vol, surf, nf = built
        self._mesh, self._facets = mesh, facets
        fa, fb, self._ptr, self._ring = facets.fa, facets.fb, facets.ptr, facets.ring
        self._fb = fb
        self._facet_areas = _readonly(facets.area)
        self._facet_centroids = _readonly(facets.cen)
        self._facet_normals = _readonly(nrm)
        pairs = np.empty((len(fa), 2), dtype=np.int64)
        pairs[:, 0] = fa
        np.take(tri.idx, fb, out=pairs[:, 1])
        self._facet_pairs = _readonly(pairs)
        self._facet_shifts = None  # gathered when first asked for (a dynamics step does not)
        self._volumes = _readonly(vol)
        self._areas = _readonly(surf)
        self._n_faces = _readonly(nf)
        self._moments = self._grad = self._neighbors = self._vertices = None

    def _geometry(self, tri, rtol):
        """Facets and cells from a triangulation; None if the cells do not fill the box to
        relative precision ``rtol``."""
        n = self._points.shape[0]
        fa, fb, ptr, ring, n_open = _rings.facet_rings(tri.S, tri.NB, n, tri.idx, tri.shifts)
        if n_open:
            return None
        avec, area, cen, nrm = _moments.facet_geometry(tri.P, tri.H, tri.src, fa, fb, ptr, ring)
        mesh = Mesh(tri.P, tri.idx, tri.S, tri.H, tri.U, tri.src)
        facets = Facets(fa, fb, ptr, ring, avec, area, cen)
        vol, surf, nf, _, _ = _moments.cell_moments(mesh, facets, n, self._zero_tol, False)
        box_volume = float(np.prod(self._box))
        if not (vol > 0).all() or abs(vol.sum() - box_volume) > rtol * box_volume:
            return None
        return mesh, facets, nrm, vol, surf, nf

    def _extended_rings(self):
        """The extended set's mesh and facet rings (:class:`._arrays.Mesh`, :class:`._arrays.Facets`),
        in this tessellation's facet order. A tessellation of the periodic triangulation builds
        them on first use; where a near-tie (a tiny facet of a sliver) came out the other way
        there, the extended set's tessellation replaces it whole (the two agree to the tiny
        facet's area)."""
        if self._mesh is None:
            tri, built = self._build("auto", None)
            mesh, facets = built[0], built[1]
            n = self.n_cells
            pairs = np.stack([facets.fa, tri.idx[facets.fb]], axis=1)
            perm = matching_order(facet_keys(pairs, tri.shifts[facets.fb], n),
                                  facet_keys(self._facet_pairs, self._facet_shifts, n))
            if perm is None:
                self._adopt(tri, built)
            else:
                ptr, ring = permute_csr(facets.ptr, facets.ring, perm)
                self._tri, self._mesh = tri, mesh
                self._facets = Facets(facets.fa[perm], facets.fb[perm], ptr, ring, facets.avec[perm],
                                      facets.area[perm], facets.cen[perm])
                self._fb, self._ptr, self._ring = self._facets.fb, ptr, ring
        return self._mesh, self._facets

    # ------------------------------------------------------------------ basic data
    @property
    def points(self) -> np.ndarray:
        """(N, 3) points in the tessellation's frame: wrapped into [0, L) by :func:`tessellate`,
        the drifted frame of a kinetic engine otherwise (see the class docstring)."""
        return self._points

    @property
    def box(self) -> np.ndarray:
        return self._box

    @property
    def n_cells(self) -> int:
        return int(self._points.shape[0])

    @property
    def n_facets(self) -> int:
        return int(self._facet_areas.shape[0])

    @property
    def spacing(self) -> float:
        """Mean point spacing l0 = (box volume / N)^(1/3)."""
        return self._spacing

    # ------------------------------------------------------------------ cells
    @property
    def volumes(self) -> np.ndarray:
        return self._volumes

    @property
    def areas(self) -> np.ndarray:
        return self._areas

    @property
    def n_faces(self) -> np.ndarray:
        return self._n_faces

    def _cell_moments(self):
        """Centroids and gyration tensors, computed on first use (forces do not need them)."""
        if self._moments is None:
            if self._periodic is not None:
                self._moments = (self._periodic.centroids, self._periodic.gyration_tensors)
            else:
                cen, gyr = _moments.centroids_and_gyration(self._points, self._mesh, self._facets, self.n_cells,
                                                           self._zero_tol)
                self._moments = (_readonly(cen), _readonly(gyr))
        return self._moments

    # ------------------------------------------------------------------ facets
    @property
    def facet_pairs(self) -> np.ndarray:
        return self._facet_pairs

    @property
    def facet_shifts(self) -> np.ndarray:
        if self._facet_shifts is None:
            self._facet_shifts = _readonly(self._tri.shifts[self._fb])
        return self._facet_shifts

    @property
    def facet_areas(self) -> np.ndarray:
        return self._facet_areas

    @property
    def facet_centroids(self) -> np.ndarray:
        return self._facet_centroids

    @property
    def facet_normals(self) -> np.ndarray:
        return self._facet_normals

    @property
    def facet_zero_area(self) -> np.ndarray:
        return self._facet_areas <= self._zero_tol

    def _vertex_csr(self):
        if self._vertices is None:
            if self._periodic is not None:
                ptr, coords = self._periodic.ring_vertices()
            else:
                ptr, coords = self._ptr, self._tri.H[self._tri.src[self._ring]]
            coords = _counterclockwise(ptr, coords, self._facet_normals)
            # merge circumcentres that coincide (cospherical clusters): one vertex each
            key = np.round(coords / (1e-9 * self._spacing)).astype(np.int64)
            _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
            ids = inv.ravel()
            verts = coords[first]
            # drop consecutive repeats in each ring (cyclically)
            fid = np.repeat(np.arange(self.n_facets), np.diff(ptr))
            prev = np.empty_like(ids)
            prev[1:] = ids[:-1]
            starts = ptr[:-1]
            ends = ptr[1:] - 1
            prev[starts] = ids[ends]
            keep = ids != prev
            # a ring whose vertices all coincide keeps one vertex
            lone = np.zeros(self.n_facets, dtype=bool)
            np.logical_or.at(lone, fid, keep)
            keep[starts[~lone]] = True
            offsets = np.zeros(self.n_facets + 1, dtype=np.int64)
            np.add.at(offsets, fid[keep] + 1, 1)
            self._vertices = (_readonly(verts), _readonly(np.cumsum(offsets)), _readonly(ids[keep]))
        return self._vertices

    @property
    def vertices(self) -> np.ndarray:
        """(V, 3) Voronoi vertices (coincident circumcentres merged), unwrapped near the box."""
        return self._vertex_csr()[0]

    @property
    def facet_vertex_offsets(self) -> np.ndarray:
        """(F + 1,) offsets into :attr:`facet_vertex_indices`."""
        return self._vertex_csr()[1]

    @property
    def facet_vertex_indices(self) -> np.ndarray:
        """Each facet's ring of vertex indices in cyclic order, counterclockwise about the facet's
        normal (from cell i towards cell j: the polygon's area vector points out of cell i), in
        CSR form with :attr:`facet_vertex_offsets`. Coordinates are in the frame of the facet's
        cell i."""
        return self._vertex_csr()[2]

    def facet_polygon(self, f: int) -> np.ndarray:
        """(k, 3) vertices of facet ``f`` in cyclic order (counterclockwise about its normal), in
        the frame of its cell i."""
        verts, off, ids = self._vertex_csr()
        return verts[ids[off[f] : off[f + 1]]]

    # ------------------------------------------------------------------ gradients
    def _gradients(self):
        if self._grad is None:
            n = self.n_cells
            mesh, facets = self._extended_rings()
            vr, vc, vv = _gradients.volume_gradient(mesh, facets)
            ar, ac, av = _gradients.facet_area_gradient(mesh, facets, self._zero_tol)
            self._grad = (
                SparseGradient(_readonly(vr), _readonly(vc), _readonly(vv), (n, n)),
                SparseGradient(_readonly(ar), _readonly(ac), _readonly(av), (self.n_facets, n)),
            )
        return self._grad

    def compute_gradients(self) -> "Tessellation":
        """Compute the sparse gradients now (otherwise on first use); returns ``self``."""
        self._gradients()
        return self

    @property
    def volume_gradient(self) -> SparseGradient:
        """d volume_i / d point_k, rows = cells (closed form, four entries per facet)."""
        return self._gradients()[0]

    @property
    def facet_area_gradient(self) -> SparseGradient:
        """d area_f / d point_k, rows = facets (chain rule through the Voronoi vertices)."""
        return self._gradients()[1]

    @property
    def area_gradient(self) -> SparseGradient:
        """d surface_i / d point_k, rows = cells (sum of the cell's facet-area gradients)."""
        g = self.facet_area_gradient
        pairs = self._facet_pairs
        rows = np.concatenate([pairs[g.rows, 0], pairs[g.rows, 1]])
        return SparseGradient(
            rows, np.concatenate([g.cols, g.cols]), np.concatenate([g.values, g.values]),
            (self.n_cells, self.n_cells),
        )

    def gradient(self, volume_weights=None, area_weights=None, facet_weights=None) -> np.ndarray:
        """Gradient (N, 3) of ``sum_i wv_i v_i + sum_i ws_i s_i + sum_f wf_f a_f``, in O(N).

        This is how an energy that depends on volumes, cell surfaces and facet areas gets its
        forces: for the Voronoi model, ``wv = 2 kv (v - 1)``, ``ws = 2 (s - s0)`` and
        ``wf = sigma`` on heterotypic facets; forces are minus the result.

        Parameters
        ----------
        volume_weights : (N,) array_like, optional
        area_weights : (N,) array_like, optional
        facet_weights : (F,) array_like, optional
        """
        n, f = self.n_cells, self.n_facets

        wv = as_weights(volume_weights, n, "volume_weights")
        ws = as_weights(area_weights, n, "area_weights")
        wf = as_weights(facet_weights, f, "facet_weights")
        if self._periodic is not None:
            return self._periodic.gradient(wv, ws, wf)
        return _gradients.weighted_gradient(self._mesh, self._facets, self._zero_tol, wv, ws, wf, n)

    # ------------------------------------------------------------------ tables
    def cell_table(self):
        """Per-cell table (pandas DataFrame): position, volume, area, faces, centroid, shape index."""
        import pandas as pd

        g = self.gyration_tensors
        c = self.centroids
        return pd.DataFrame(
            {
                "x": self._points[:, 0], "y": self._points[:, 1], "z": self._points[:, 2],
                "volume": self._volumes, "area": self._areas, "n_faces": self._n_faces,
                "shape_index": self.shape_indices,
                "centroid_x": c[:, 0], "centroid_y": c[:, 1], "centroid_z": c[:, 2],
                "gxx": g[:, 0, 0], "gyy": g[:, 1, 1], "gzz": g[:, 2, 2],
                "gxy": g[:, 0, 1], "gxz": g[:, 0, 2], "gyz": g[:, 1, 2],
            }
        )

    def facet_table(self):
        """Per-facet table (pandas DataFrame): cells, shift, area, centroid, normal, zero flag."""
        import pandas as pd

        p, s, c, n = self._facet_pairs, self.facet_shifts, self._facet_centroids, self._facet_normals
        return pd.DataFrame(
            {
                "i": p[:, 0], "j": p[:, 1], "shift_x": s[:, 0], "shift_y": s[:, 1], "shift_z": s[:, 2],
                "area": self._facet_areas,
                "centroid_x": c[:, 0], "centroid_y": c[:, 1], "centroid_z": c[:, 2],
                "normal_x": n[:, 0], "normal_y": n[:, 1], "normal_z": n[:, 2],
                "zero_area": self.facet_zero_area,
            }
        )

    @property
    def diagnostics(self) -> dict:
        """How the triangulation was built: method ("bowyer-watson" or Qhull and its options),
        image padding, extended point count, images added beyond the padding, flat tetrahedra.
        A tessellation of the periodic triangulation of the points (``method`` "periodic": no
        image padding) has the keys that apply: ``method``, ``n_tetrahedra`` and
        ``n_flat_tetrahedra``."""
        if self._periodic is not None:
            return self._periodic.diagnostics
        tri = self._tri
        return {
            "image_width": tri.width,
            "n_extended_points": int(tri.P.shape[0]),
            "n_tetrahedra": int(tri.S.shape[0]),
            "n_flat_tetrahedra": tri.n_flat,
            "n_added_images": tri.n_added_images,
            "method": tri.method,
        }

    def __repr__(self) -> str:
        L = ", ".join(f"{v:g}" for v in self._box)
        return f"<Tessellation of {self.n_cells} cells, {self.n_facets} facets, box ({L})>"
