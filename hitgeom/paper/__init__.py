"""The paper's results, reproduced: each function returns tidy tables, :mod:`.figures` draws them.

- :mod:`.bilayer` — bilayer steady states versus sigma (figures 2, 3, 6 and SM S2) from the
  calibration sweep: :func:`steady_state_curves`, :func:`registry_map`, :func:`registry_onset`,
  :func:`bilayer_geometry` (per-cell angles, heights, registry; per-facet areas).
- :mod:`.restoring` — Hookean versus cusp-like restoring forces on interface cells of minimised
  bilayers (SM): :func:`restoring_forces`, :func:`epsilon_scaling`, :func:`bulk_restoring_study`,
  and versus sigma on several states each, resumable: :func:`restoring_sweep`,
  :func:`sweep_states` (calibration snapshots) or :func:`grown_states` (grown at each sigma),
  :func:`sweep_tables`, :func:`scaling_exponents`, :func:`residual_forces` (where a
  minimisation's leftover force sits), :func:`fire_trace` (energy and forces along one FIRE run).
- :mod:`.demixing` — sorting: :func:`dp_max` and :func:`dp_scaling` (DP_max versus N),
  :func:`sorting_run` (DP(t) from a mixed start), :func:`sorting_campaign` (the paper's four
  tensions at N = 512, resumable), :func:`sorting_table`, :func:`domain_structure` (same-type
  domains and interface area of a tissue), :func:`sorting_domains` (of a campaign's end states)
  and :func:`flat_bilayer` (the DP_max construction).
- :mod:`.definitions` — the paper's definitions beside ours (``python -m
  hitgeom.paper.definitions``): heights and registry against the planes z = const
  (:func:`~.definitions.heights_registry_table`), and three readings of a cell's long axis
  (:func:`~.definitions.orientation_table`, :func:`~.definitions.vertex_moments`: the paper's
  code's vertex tensor).
- :mod:`.toy` — the paper's toy models (prisms, the nine-cell calculation, the BCC and HCP
  registry slides), exactly constructed tissues built on the simulator's energy.
"""

from .bilayer import (CURVES, BilayerGeometry, bilayer_geometry, nearest, registry_map, registry_onset,
                      sin_theta_reference, snapshot_files, steady_state_curves)
from .demixing import (domain_structure, dp_max, dp_scaling, flat_bilayer, read_sorting_config, self_diffusion_time,
                       sorting_campaign, sorting_domains, sorting_run, sorting_table)
from .restoring import (bulk_restoring_study, epsilon_scaling, fire_trace, grown_states, residual_forces,
                        restoring_forces, restoring_sweep, scaling_exponents, sweep_states, sweep_tables)

__all__ = ["CURVES", "BilayerGeometry", "bilayer_geometry", "bulk_restoring_study", "domain_structure", "dp_max",
           "dp_scaling", "epsilon_scaling", "fire_trace", "flat_bilayer", "grown_states", "nearest",
           "read_sorting_config", "registry_map", "registry_onset", "residual_forces", "restoring_forces",
           "restoring_sweep", "scaling_exponents", "self_diffusion_time", "sin_theta_reference", "snapshot_files",
           "sorting_campaign", "sorting_domains", "sorting_run", "sorting_table", "steady_state_curves", "sweep_states",
           "sweep_tables"]
