"""``hitgeom measure STACK --types TYPES.csv -o OUT/``: the signatures of a segmented stack."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

NAME = "measure"
HELP = ("Measure the HIT signatures of a segmented 3D label volume (TIFF, HDF5, zarr, npy/npz), a "
        "multi-material surface mesh (VTK/VTU/VTP) or a folder of per-cell meshes (LABEL.ply/.obj/.stl).")
MESH_SUFFIXES = (".vtk", ".vtu", ".vtp")
CELL_MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off")


def add_arguments(parser) -> None:
    parser.add_argument("stack", help="label volume (z, y, x): .tif .tiff .h5 .hdf5 .zarr .npy .npz; "
                                      "a surface mesh .vtk .vtu .vtp; or a folder of LABEL.ply/.obj/.stl")
    parser.add_argument("--types", required=True,
                        help="cell types: a CSV with columns label,type, or a type image of the same shape")
    parser.add_argument("--spacing", type=float, nargs=3, metavar=("DZ", "DY", "DX"),
                        help="voxel size in micrometres (read from the file when it records it)")
    parser.add_argument("--dataset", help="name of the label array inside an HDF5 / zarr / npz file")
    parser.add_argument("--interface", nargs=2, metavar=("A", "B"),
                        help="the two types of the interface (needed when there are more than two)")
    parser.add_argument("--background", type=int, default=0, help="background label (default 0)")
    parser.add_argument("--a-min", type=float, default=None, help="facet detection threshold in l0^2 (default 0.05)")
    parser.add_argument("--n-boot", type=int, default=1000, help="bootstrap resamples for the CIs")
    parser.add_argument("--parquet", action="store_true", help="write cells/facets as Parquet (needs pyarrow)")
    parser.add_argument("--no-figure", action="store_true", help="skip the PNG of the distributions")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("-o", "--output", required=True, help="output directory")


def run(args) -> int:
    from .. import measure
    from .._atomic import atomic_path, write_text_atomic
    from ..measure.signatures import A_MIN

    if args.parquet:
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ValueError("--parquet needs pyarrow: pip install pyarrow") from None
    stack = Path(args.stack)
    types = args.types
    interface = tuple(args.interface) if args.interface else None
    if stack.suffix.lower() in MESH_SUFFIXES or (stack.is_dir() and stack.suffix.lower() != ".zarr"):
        tissue = _mesh_tissue(stack, types, interface, args.background)
        spacing = None
    else:
        tissue, spacing = _label_tissue(args, types, interface)
    a_min = A_MIN if args.a_min is None else args.a_min
    summary = measure.summary(tissue, n_boot=args.n_boot, a_min=a_min)
    summary["_meta"].update({"stack": str(args.stack),
                             "spacing_zyx": None if spacing is None else [float(v) for v in spacing]})
    tables = {
        "cells": tissue.cells.merge(measure.shape_index(tissue)[["label", "interface", "bulk", "shape_index"]], on="label"),
        "facets": tissue.facets,
    }
    normals = measure.interface_normals(tissue)
    extra = {"orientation": measure.orientation(tissue, normals=normals),
             "heterotypic_facets": measure.heterotypic_facets(tissue, a_min=a_min),
             "registry": measure.registry(tissue, normals=normals),
             "heights": measure.heights(tissue, normals=normals)}
    # everything is computed: now write, each file atomically
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    for name, df in {**tables, **extra}.items():
        ext = "parquet" if args.parquet and name in tables else "csv"
        with atomic_path(out / f"{name}.{ext}") as tmp:
            if ext == "parquet":
                df.to_parquet(tmp, index=False)
            else:
                df.to_csv(tmp, index=False)
    write_text_atomic(out / "signatures.json", json.dumps(summary, indent=2, default=float))
    if not args.no_figure:
        from ..measure.figure import signature_figure

        with atomic_path(out / "signatures.png") as tmp:
            signature_figure(extra["orientation"], extra["heterotypic_facets"], extra["registry"],
                             extra["heights"], Path(str(tmp) + ".png"), title=Path(args.stack).name)
            Path(str(tmp) + ".png").replace(tmp)
    short = {k: round(v["value"], 4) if v["value"] == v["value"] else None
             for k, v in summary.items() if not k.startswith("_")}
    print(json.dumps({"output": str(out), "cells": len(tissue.cells),
                      "interface_cells": summary["_meta"]["n_interface_cells"], "signatures": short,
                      "warnings": summary["_meta"]["warnings"]}, indent=2))
    return 0


def _label_tissue(args, types, interface):
    from .. import measure
    from ..measure.io import read_labels

    labels, spacing = read_labels(args.stack, dataset=args.dataset)
    if args.spacing is not None:
        spacing = np.array(args.spacing)
    elif spacing is None:
        raise ValueError(
            f"{args.stack} does not record its voxel spacing: give it with --spacing DZ DY DX "
            "(micrometres, z first)"
        )
    if Path(types).suffix.lower() in (".tif", ".tiff", ".h5", ".hdf5", ".zarr", ".npy", ".npz"):
        types, _ = read_labels(types)
    tissue = measure.from_labels(labels, spacing, types=types, background=args.background,
                                 interface_types=interface, progress=not args.no_progress)
    return tissue, spacing


def _mesh_tissue(stack: Path, types, interface, background):
    from .. import measure

    if stack.is_dir():
        files = {}
        for f in sorted(stack.iterdir()):
            if f.suffix.lower() in CELL_MESH_SUFFIXES:
                if not f.stem.isdigit():
                    raise ValueError(f"{f.name}: per-cell mesh files must be named by their label, e.g. 12.ply")
                files[int(f.stem)] = f
        if not files:
            raise ValueError(f"{stack} holds no per-cell meshes ({', '.join(CELL_MESH_SUFFIXES)})")
        return measure.from_cell_meshes(files, types=types, interface_types=interface)
    return measure.from_surface_mesh(stack, types=types, background=background, interface_types=interface)
