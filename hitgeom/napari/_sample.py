"""napari sample data: the bundled example stack (a simulated bilayer at sigma = 0.8)."""

from __future__ import annotations


def example_stack():
    """The bundled example stack as a Labels layer (its spacing as scale, the cell types as
    features) and its type image (1 = A, 2 = B) as a second Labels layer: run the hitgeom widget
    with ``types from: type image``."""
    import numpy as np

    from .. import data
    from ..measure.io import read_labels
    from ..measure.types import read_type_csv
    from ._table import lookup_image

    labels, spacing = read_labels(data.path("example_stack.ome.tif"))
    labels = np.asarray(labels)
    types = read_type_csv(data.path("example_types.csv"))
    names = sorted(set(types))
    codes = types.map({n: i + 1 for i, n in enumerate(names)})
    type_image = np.nan_to_num(lookup_image(labels, types.index, codes.to_numpy(float))).astype(np.uint8)
    scale = tuple(float(v) for v in spacing)
    features = {"index": types.index.to_numpy(), "type": types.to_numpy()}
    return [(labels, {"name": "example_stack", "scale": scale, "features": features}, "labels"),
            (type_image, {"name": "example_types", "scale": scale, "visible": False,
                          "metadata": {"type_names": dict(enumerate(names, start=1))}}, "labels")]
