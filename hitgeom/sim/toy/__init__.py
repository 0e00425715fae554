"""The paper's toy models ("Mechanisms" and supplement): small, exactly constructed tissues whose
geometry and energetics explain the signatures.

- :func:`prism_perturbation` — a stacked-hexagonal-prism tissue with one cell pushed
  perpendicular or parallel to an interface plane: the new facets across the interface.
"""

from .prisms import prism_perturbation

__all__ = ["prism_perturbation"]
