"""``hitgeom export TISSUE -o cells.vtu``: a simulated tissue's tessellation for ParaView."""

from __future__ import annotations

import json

from ._inputs import add_simulated_arguments

NAME = "export"
HELP = ("Write the Voronoi tessellation of a simulated tissue (run directory, .npz or .gsd) as a VTU "
        "file of cell polygons with type, volume and shape index, for ParaView.")


def add_arguments(parser) -> None:
    add_simulated_arguments(parser, "VTU file to write")


def run(args) -> int:
    from ..geometry import tessellate
    from ..geometry.export import to_vtk
    from ._inputs import load_simulated

    points, types, box = load_simulated(args.tissue)
    tess = tessellate(points, box)
    out = to_vtk(tess, args.output, cell_data={"type": types})
    print(json.dumps({"vtu": str(out), "cells": tess.n_cells, "facets": int((~tess.facet_zero_area).sum())}, indent=2))
    return 0
