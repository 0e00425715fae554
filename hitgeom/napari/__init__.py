"""hitgeom in napari (``pip install 'hitgeom[napari]'``): readers for label stacks and for
``hitgeom measure`` output directories, the bundled example as sample data, and a dock widget
(Plugins > hitgeom) that measures a Labels layer, estimates its interfacial tension in a
thread worker and colours the cells by any per-cell signature.

The plugin is declared to napari by ``napari.yaml`` (npe2). Importing this package imports
neither napari nor Qt: they are imported by the reader and widget modules, when napari calls
them. :func:`cell_table` and :func:`lookup_image` need neither.
"""

from ._table import cell_table, colour_columns, lookup_image

__all__ = ["cell_table", "colour_columns", "lookup_image"]
