"""The paper's toy models ("Mechanisms" and supplement): small, exactly constructed tissues whose
geometry and energetics explain the signatures.

- :func:`prism_perturbation` — a stacked-hexagonal-prism tissue with one cell pushed
  perpendicular or parallel to an interface plane: the new facets across the interface.
- :func:`bcc_string_scan` — the BCC toy: a string of truncated octahedra slid past the string
  below; shared area and energy versus registry, with :func:`classify_minima` (parabolic or
  cusp) and :func:`ground_state_registry` (ground-state registry versus sigma).
- :func:`bcc_slide_scan` — the BCC toy with a whole (001) layer (``construction="layer"``) or
  the whole upper half (``"block"``) sliding rigidly, the rest rigid or relaxed; read its kinks
  with :func:`one_sided_slopes`; :mod:`.bcc_constructions` reads any construction (string, layer,
  block) into ground states, minima, kinks and one summary row.
- :func:`hcp_layer_scan` — the HCP toy: two hexagonal interfacial layers slid from HCP to
  stacked registry over a relaxed disordered buffer, with :func:`hcp_ground_state_registry`.
- :func:`nine_cell_energy` — the supplement's 2D nine-cell calculation of a cell pushed along a
  tension cable, with :func:`paper_expansion`, the paper's leading-order expression.
"""

from ._registry_scan import one_sided_slopes
from .bcc import bcc_string_scan, classify_minima, ground_state_registry
from .bcc_slides import bcc_slide_scan
from .hcp import hcp_ground_state_registry, hcp_layer_scan
from .nine_cell import nine_cell_energy, paper_expansion
from .prisms import prism_perturbation

__all__ = ["bcc_slide_scan", "bcc_string_scan", "classify_minima", "ground_state_registry",
           "hcp_ground_state_registry", "hcp_layer_scan", "nine_cell_energy", "one_sided_slopes",
           "paper_expansion", "prism_perturbation"]
