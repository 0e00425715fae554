"""``hitgeom render TISSUE -o render.png``: cells of one type coloured by long-axis length (figure 2a)."""

from __future__ import annotations

import json

from .._atomic import atomic_path
from ._console import kernels_ready
from ._inputs import add_simulated_arguments
from ._outputs import prepare_file

NAME = "render"
HELP = ("Render a simulated tissue (run directory, .npz or .gsd) off screen: the interface cells of one "
        "type coloured by long-axis length, long axes as rods, like the paper's figure 2a (needs pyvista).")


def add_arguments(parser) -> None:
    add_simulated_arguments(parser, "PNG to write")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing OUTPUT")
    parser.add_argument("--type", type=int, default=1, help="cell type shown (0 or 1; default 1)")
    parser.add_argument("--all-cells", action="store_true", help="every cell of the type, not just the interface layer")
    parser.add_argument("--no-rods", action="store_true", help="do not draw the long axes")


def run(args) -> int:
    from ..geometry import tessellate
    from ..render import render_cells
    from ._inputs import load_simulated

    out = prepare_file(args.output, overwrite=args.overwrite, what="PNG")
    points, types, box = load_simulated(args.tissue)
    kernels_ready(args)
    with atomic_path(out) as tmp:  # the screenshot under a temporary name of the same suffix, then renamed
        png = tmp.with_name(tmp.name + (out.suffix or ".png"))
        try:
            render_cells(tessellate(points, box), types, png, cell_type=args.type,
                         interface_only=not args.all_cells, rods=not args.no_rods)
            png.replace(tmp)
        finally:
            png.unlink(missing_ok=True)
    print(json.dumps({"png": str(out)}))
    return 0
