"""The signatures of heterotypic interfacial tension, measured on any tissue.

Build a :class:`Tissue` from a source (:meth:`Tissue.from_tessellation` for simulations,
:func:`from_labels` for segmented label volumes, :func:`from_surface_mesh` and
:func:`from_cell_meshes` for meshes), then call the signature functions, each of
which returns a tidy table, or :func:`summary` for all scalar signatures with bootstrap CIs::

    from hitgeom import measure
    tissue = measure.from_labels(labels, spacing=(0.5, 0.2, 0.2), types="types.csv")
    measure.registry(tissue)
    measure.summary(tissue)

The paper's own heights and registry, against the planes z = const of a flat periodic bilayer
(:mod:`.flat_bilayer`): :func:`heights_paper`, :func:`delta_z_paper`, :func:`registry_paper`.
"""

from .cell_image import cell_values_image, write_cell_image
from .labels import from_labels
from .meshes import from_cell_meshes, from_surface_mesh
from .model_free import MODEL_FREE_READINGS, model_free_readings
from .per_cell import cell_table
from .flat_bilayer import (NotFlatBilayer, bilayer_normals, bilayer_planes, delta_z_paper, heights_paper,
                           registry_paper)
from .signatures import (A_MIN, NORMAL_RADIUS, ORIENTATION_AXES, bimodality, demixing, exclusions, height_spread,
                         heights, heterotypic_facets, interface_cells, interface_flatness, interface_normals,
                         local_normals, orientation, registry, shape_index)
from .summary import summary
from .tissue import Tissue

__all__ = [
    "A_MIN", "MODEL_FREE_READINGS", "NORMAL_RADIUS", "ORIENTATION_AXES", "NotFlatBilayer", "Tissue", "bilayer_normals",
    "bilayer_planes", "bimodality", "cell_table", "cell_values_image", "delta_z_paper", "demixing", "exclusions",
    "from_cell_meshes", "from_labels",
    "from_surface_mesh", "height_spread", "heights", "heights_paper",
    "heterotypic_facets", "interface_cells", "interface_flatness", "interface_normals", "local_normals",
    "model_free_readings", "orientation", "registry", "registry_paper",
    "shape_index", "summary", "write_cell_image",
]
