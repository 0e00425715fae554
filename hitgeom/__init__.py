"""hitgeom: estimate heterotypic interfacial tension from the 3D geometry of cells.

Subpackages: :mod:`hitgeom.geometry` (periodic Voronoi geometry with exact gradients),
:mod:`hitgeom.data` (lattices, random configurations and bundled data sets) and
:mod:`hitgeom.cli` (the ``hitgeom`` command).
"""

from ._version import __version__

__all__ = ["__version__"]
