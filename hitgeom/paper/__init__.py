"""The paper's results, reproduced: each function returns tidy tables, :mod:`.figures` draws them.

- :mod:`.bilayer` — bilayer steady states versus sigma (figures 2, 3, 6 and SM S2) from the
  calibration sweep: :func:`steady_state_curves`, :func:`registry_map`, :func:`registry_onset`,
  :func:`bilayer_geometry` (per-cell angles, heights, registry; per-facet areas).
- The toy models live in :mod:`hitgeom.sim.toy`.
"""

from .bilayer import (CURVES, BilayerGeometry, bilayer_geometry, nearest, registry_map, registry_onset,
                      sin_theta_reference, snapshot_files, steady_state_curves)

__all__ = ["CURVES", "BilayerGeometry", "bilayer_geometry", "nearest", "registry_map", "registry_onset",
           "sin_theta_reference", "snapshot_files", "steady_state_curves"]
