"""``hitgeom measure STACK --types TYPES.csv -o OUT/``: the signatures of a segmented stack."""

from __future__ import annotations

from pathlib import Path

from ._console import detail, step
from ._inputs import add_input_arguments, load_tissue
from ._outputs import prepare_output, stamp

NAME = "measure"
HELP = ("Measure the HIT signatures of a segmented 3D label volume (TIFF, HDF5, zarr, npy/npz), a "
        "multi-material surface mesh (VTK/VTU/VTP) or a folder of per-cell meshes (LABEL.ply/.obj/.stl).")


#: what ``measure`` writes, and the schema of signatures.json
OUTPUTS = ("signatures.json", "signatures.png", "cells.csv", "cells.parquet", "facets.csv", "facets.parquet",
           "orientation.csv", "heterotypic_facets.csv", "registry.csv", "heights.csv", "cells.ome.tif")
SCHEMA = "hitgeom.signatures/1"


def add_arguments(parser) -> None:
    add_input_arguments(parser, types_required=False)
    parser.add_argument("--a-min", type=float, default=None, help="facet detection threshold in l0^2 (default 0.05)")
    parser.add_argument("--n-boot", type=int, default=1000, help="bootstrap resamples for the CIs (default 1000)")
    parser.add_argument("--parquet", action="store_true", help="write cells/facets as Parquet (needs pyarrow)")
    parser.add_argument("--no-figure", action="store_true", help="skip the PNG of the distributions")
    parser.add_argument("--cell-image", action="store_true",
                        help="also write cells.ome.tif: the per-cell signatures of cells.csv as a float32 image "
                             "aligned with the label stack (one channel per signature, NaN off the cells), to "
                             "open in Fiji or napari over the segmentation")
    parser.add_argument("--json", action="store_true",
                        help="print signatures.json to stdout (instead of the short summary); the files are "
                             "written all the same")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results of an earlier run in OUTPUT (only hitgeom's own files)")
    parser.add_argument("-o", "--output", required=True, help="output directory")


def run(args) -> int:
    from .. import measure
    from .._atomic import atomic_set
    from .._json import dumps
    from ..measure.signatures import A_MIN

    if args.parquet:
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ValueError("--parquet needs pyarrow: pip install pyarrow") from None
    out = prepare_output(args.output, OUTPUTS, overwrite=args.overwrite)
    with step(args, "read and measured the tissue"):
        tissue, spacing, kind = load_tissue(args)
    if args.cell_image and kind != "labels":
        raise ValueError(f"--cell-image paints the cells of a label stack; {args.stack} is a {kind}")
    detail(args, f"tissue: {len(tissue.cells)} cells, unit {tissue.unit}, l0 = {tissue.l0:.4g} {tissue.unit}")
    a_min = A_MIN if args.a_min is None else args.a_min
    with step(args, f"signatures with {args.n_boot} bootstrap resamples"):
        summary = measure.summary(tissue, n_boot=args.n_boot, a_min=a_min)
    summary["_meta"].update({"stack": str(args.stack), "dataset": args.dataset,
                             "spacing_zyx": None if spacing is None else [float(v) for v in spacing]})
    with step(args, "per-cell tables"):
        normals = measure.interface_normals(tissue)
        tables = {"cells": measure.cell_table(tissue, normals=normals), "facets": tissue.facets}
        extra = {"orientation": measure.orientation(tissue, normals=normals),
                 "heterotypic_facets": measure.heterotypic_facets(tissue, a_min=a_min),
                 "registry": measure.registry(tissue, normals=normals),
                 "heights": measure.heights(tissue, normals=normals)}
    record = dumps(stamp(summary, SCHEMA))
    # everything is computed: write the set into a staging directory, then move it into OUT
    with step(args, f"wrote {out}"), atomic_set(out, OUTPUTS) as files:
        for name, df in {**tables, **extra}.items():
            ext = "parquet" if args.parquet and name in tables else "csv"
            if ext == "parquet":
                df.to_parquet(files.path(f"{name}.{ext}"), index=False)
            else:
                df.to_csv(files.path(f"{name}.{ext}"), index=False)
        files.path("signatures.json").write_text(record)
        if not args.no_figure:
            from ..measure.figure import signature_figure

            signature_figure(extra["orientation"], extra["heterotypic_facets"], extra["registry"],
                             extra["heights"], files.path("signatures.png"), title=Path(args.stack).name,
                             reason=measure.exclusions(tissue)["reason"])
        if args.cell_image:
            from ..measure.cell_image import write_cell_image
            from ..measure.io import read_labels

            labels, _ = read_labels(args.stack, dataset=args.dataset)
            channels = write_cell_image(files.path("cells.ome.tif"), labels, tables["cells"], spacing=spacing,
                                        unit=tissue.unit)
            detail(args, f"cells.ome.tif: channels {', '.join(channels)}")
    if args.json:
        print(record)
        return 0
    short = {k: round(v["value"], 4) if v["value"] == v["value"] else None
             for k, v in summary.items() if not k.startswith("_")}
    print(dumps({"output": str(out), "cells": len(tissue.cells),
                 "interface_cells": summary["_meta"]["n_interface_cells"], "signatures": short,
                 "warnings": summary["_meta"]["warnings"]}))
    return 0
