"""A small sparse container for gradients of scalar quantities with respect to 3D points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SparseGradient:
    """Gradients of ``n_rows`` scalars with respect to ``n_points`` points, in COO form.

    Row ``rows[q]`` has the 3-vector ``values[q]`` as its derivative with respect to point
    ``cols[q]``. Repeated (row, col) pairs add up.

    Attributes
    ----------
    rows, cols : (nnz,) int64 ndarray
    values : (nnz, 3) float64 ndarray
    shape : tuple of int
        ``(n_rows, n_points)``.
    """

    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    shape: tuple[int, int]

    @property
    def nnz(self) -> int:
        """Number of stored (row, point) entries."""
        return int(self.rows.shape[0])

    def to_dense(self) -> np.ndarray:
        """Dense array (n_rows, n_points, 3); for tests and small systems only."""
        out = np.zeros(self.shape + (3,))
        np.add.at(out, (self.rows, self.cols), self.values)
        return out

    def to_scipy(self):
        """A ``scipy.sparse.csr_array`` of shape (n_rows, 3 * n_points); column ``3 k + d`` is
        the derivative with respect to coordinate ``d`` of point ``k``."""
        from scipy.sparse import coo_array

        r = np.repeat(self.rows, 3)
        c = (3 * self.cols[:, None] + np.arange(3)).ravel()
        m = coo_array((self.values.ravel(), (r, c)), shape=(self.shape[0], 3 * self.shape[1]))
        return m.tocsr()

    def weighted_sum(self, weights) -> np.ndarray:
        """Gradient (n_points, 3) of ``sum_r weights[r] * row_r``."""
        w = np.asarray(weights, dtype=float)
        if w.shape != (self.shape[0],):
            raise ValueError(f"weights must have shape ({self.shape[0]},); got {w.shape}")
        out = np.zeros((self.shape[1], 3))
        np.add.at(out, self.cols, w[self.rows, None] * self.values)
        return out
