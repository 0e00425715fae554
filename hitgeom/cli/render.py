"""``hitgeom render TISSUE -o render.png``: cells of one type coloured by long-axis length (figure 2a)."""

from __future__ import annotations

import json

from ._inputs import add_simulated_arguments

NAME = "render"
HELP = ("Render a simulated tissue (run directory, .npz or .gsd) off screen: the interface cells of one "
        "type coloured by long-axis length, long axes as rods, like the paper's figure 2a (needs pyvista).")


def add_arguments(parser) -> None:
    add_simulated_arguments(parser, "PNG to write")
    parser.add_argument("--type", type=int, default=1, help="cell type shown (0 or 1; default 1)")
    parser.add_argument("--all-cells", action="store_true", help="every cell of the type, not just the interface layer")
    parser.add_argument("--no-rods", action="store_true", help="do not draw the long axes")


def run(args) -> int:
    from ..geometry import tessellate
    from ..render import render_cells
    from ._inputs import load_simulated

    points, types, box = load_simulated(args.tissue)
    out = render_cells(tessellate(points, box), types, args.output, cell_type=args.type,
                       interface_only=not args.all_cells, rods=not args.no_rods)
    print(json.dumps({"png": str(out)}))
    return 0
