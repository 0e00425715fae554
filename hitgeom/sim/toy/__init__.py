"""The paper's toy models ("Mechanisms" and supplement): small, exactly constructed tissues whose
geometry and energetics explain the signatures.

- :func:`prism_perturbation` — a stacked-hexagonal-prism tissue with one cell pushed
  perpendicular or parallel to an interface plane: the new facets across the interface.
- :func:`bcc_string_scan` — the BCC toy: a string of truncated octahedra slid past the string
  below; shared area and energy versus registry, with :func:`classify_minima` (parabolic or
  cusp) and :func:`ground_state_registry` (ground-state registry versus sigma).
- :func:`hcp_layer_scan` — the HCP toy: two hexagonal interfacial layers slid from HCP to
  stacked registry over a relaxed disordered buffer, with :func:`hcp_ground_state_registry`.
- :func:`nine_cell_energy` — the supplement's 2D nine-cell calculation of a cell pushed along a
  tension cable, with :func:`paper_expansion`, the paper's leading-order expression.
"""

from .bcc import bcc_string_scan, classify_minima, ground_state_registry
from .hcp import hcp_ground_state_registry, hcp_layer_scan
from .nine_cell import nine_cell_energy, paper_expansion
from .prisms import prism_perturbation

__all__ = ["bcc_string_scan", "classify_minima", "ground_state_registry",
           "hcp_ground_state_registry", "hcp_layer_scan", "nine_cell_energy", "paper_expansion",
           "prism_perturbation"]
