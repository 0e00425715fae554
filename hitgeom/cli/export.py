"""``hitgeom export TISSUE -o cells.vtu``: a simulated tissue's tessellation for ParaView."""

from __future__ import annotations

import json

from ._console import kernels_ready
from ._inputs import add_simulated_arguments
from ._outputs import prepare_file

NAME = "export"
HELP = ("Write the Voronoi tessellation of a simulated tissue (run directory, .npz or .gsd) as a VTU "
        "file of cell polygons with type, volume and shape index, for ParaView.")


def add_arguments(parser) -> None:
    add_simulated_arguments(parser, "VTU file to write")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing OUTPUT")


def run(args) -> int:
    from ..geometry import tessellate
    from ..geometry.export import to_vtk
    from ._inputs import load_simulated

    out = prepare_file(args.output, overwrite=args.overwrite, what="VTU file")
    points, types, box = load_simulated(args.tissue)
    kernels_ready(args)
    tess = tessellate(points, box)
    out = to_vtk(tess, out, cell_data={"type": types})
    print(json.dumps({"vtu": str(out), "cells": tess.n_cells, "facets": int((~tess.facet_zero_area).sum())}, indent=2))
    return 0
