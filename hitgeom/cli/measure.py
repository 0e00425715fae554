"""``hitgeom measure STACK --types TYPES.csv -o OUT/``: the signatures of a segmented stack."""

from __future__ import annotations

from pathlib import Path

from ._inputs import add_input_arguments, load_tissue
from ._outputs import check_writable, remove_stale, stamp

NAME = "measure"
HELP = ("Measure the HIT signatures of a segmented 3D label volume (TIFF, HDF5, zarr, npy/npz), a "
        "multi-material surface mesh (VTK/VTU/VTP) or a folder of per-cell meshes (LABEL.ply/.obj/.stl).")


#: what ``measure`` writes, and the schema of signatures.json
OUTPUTS = ("signatures.json", "signatures.png", "cells.csv", "cells.parquet", "facets.csv", "facets.parquet",
           "orientation.csv", "heterotypic_facets.csv", "registry.csv", "heights.csv")
SCHEMA = "hitgeom.signatures/1"


def add_arguments(parser) -> None:
    add_input_arguments(parser, types_required=False)
    parser.add_argument("--a-min", type=float, default=None, help="facet detection threshold in l0^2 (default 0.05)")
    parser.add_argument("--n-boot", type=int, default=1000, help="bootstrap resamples for the CIs")
    parser.add_argument("--parquet", action="store_true", help="write cells/facets as Parquet (needs pyarrow)")
    parser.add_argument("--no-figure", action="store_true", help="skip the PNG of the distributions")
    parser.add_argument("-o", "--output", required=True, help="output directory")


def run(args) -> int:
    from .. import measure
    from .._atomic import atomic_path, write_text_atomic
    from .._json import dumps
    from ..measure.signatures import A_MIN

    if args.parquet:
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ValueError("--parquet needs pyarrow: pip install pyarrow") from None
    out = check_writable(args.output)
    tissue, spacing, _ = load_tissue(args)
    a_min = A_MIN if args.a_min is None else args.a_min
    summary = measure.summary(tissue, n_boot=args.n_boot, a_min=a_min)
    summary["_meta"].update({"stack": str(args.stack),
                             "spacing_zyx": None if spacing is None else [float(v) for v in spacing]})
    tables = {
        "cells": tissue.cells.merge(measure.shape_index(tissue)[["label", "interface", "bulk", "shape_index",
                                                                 "surface_reliable"]], on="label"),
        "facets": tissue.facets,
    }
    normals = measure.interface_normals(tissue)
    extra = {"orientation": measure.orientation(tissue, normals=normals),
             "heterotypic_facets": measure.heterotypic_facets(tissue, a_min=a_min),
             "registry": measure.registry(tissue, normals=normals),
             "heights": measure.heights(tissue, normals=normals)}
    # everything is computed: now write, each file atomically
    out.mkdir(parents=True, exist_ok=True)
    written = ["signatures.json"]
    for name, df in {**tables, **extra}.items():
        ext = "parquet" if args.parquet and name in tables else "csv"
        written.append(f"{name}.{ext}")
        with atomic_path(out / f"{name}.{ext}") as tmp:
            if ext == "parquet":
                df.to_parquet(tmp, index=False)
            else:
                df.to_csv(tmp, index=False)
    write_text_atomic(out / "signatures.json", dumps(stamp(summary, SCHEMA)))
    if not args.no_figure:
        from ..measure.figure import signature_figure

        with atomic_path(out / "signatures.png") as tmp:
            signature_figure(extra["orientation"], extra["heterotypic_facets"], extra["registry"],
                             extra["heights"], Path(str(tmp) + ".png"), title=Path(args.stack).name,
                             reason=measure.exclusions(tissue)["reason"])
            Path(str(tmp) + ".png").replace(tmp)
        written.append("signatures.png")
    remove_stale(out, written, OUTPUTS)
    short = {k: round(v["value"], 4) if v["value"] == v["value"] else None
             for k, v in summary.items() if not k.startswith("_")}
    print(dumps({"output": str(out), "cells": len(tissue.cells),
                 "interface_cells": summary["_meta"]["n_interface_cells"], "signatures": short,
                 "warnings": summary["_meta"]["warnings"]}))
    return 0

