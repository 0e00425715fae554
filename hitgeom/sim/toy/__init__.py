"""The paper's toy models ("Mechanisms" and supplement): small, exactly constructed tissues whose
geometry and energetics explain the signatures.

- :func:`prism_perturbation` — a stacked-hexagonal-prism tissue with one cell pushed
  perpendicular or parallel to an interface plane: the new facets across the interface.
- :func:`nine_cell_energy` — the supplement's 2D nine-cell calculation of a cell pushed along a
  tension cable, with :func:`paper_expansion`, the paper's leading-order expression.
"""

from .nine_cell import nine_cell_energy, paper_expansion
from .prisms import prism_perturbation

__all__ = ["nine_cell_energy", "paper_expansion", "prism_perturbation"]
