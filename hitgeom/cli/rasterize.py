"""``hitgeom rasterize TISSUE -o STACK.ome.tif``: a simulated tissue as a segmented label stack."""

from __future__ import annotations

import json

import numpy as np

from ._inputs import add_simulated_arguments

NAME = "rasterize"
HELP = ("Rasterise a simulated tissue (run directory, .npz or .gsd) into a label OME-TIFF with its "
        "voxel spacing and a types CSV: the synthetic segmentation the label path is validated on.")


def add_arguments(parser) -> None:
    add_simulated_arguments(parser, "label stack to write (.tif / .ome.tif)")
    parser.add_argument("--types-out", help="types CSV to write (label, type, and the simulated cell each label "
                                            "shows; default: STACK_types.csv beside the stack)")
    parser.add_argument("--overwrite", "--force", action="store_true", dest="overwrite",
                        help="replace an existing stack and types CSV (--force is the former name)")
    parser.add_argument("--voxels-per-l0", type=float, default=12.0, help="in-plane voxels per cell length (default 12)")
    parser.add_argument("--z-factor", type=float, default=1.0, help="z spacing / in-plane spacing (default 1)")
    parser.add_argument("--shift", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("FX", "FY", "FZ"),
                        help="shift the periodic tissue by these fractions of the box first (e.g. 0 0 0.25 "
                             "moves a bilayer's interfaces away from the stack's z faces)")
    parser.add_argument("--normal", type=float, nargs=3, default=(0.0, 0.0, 1.0), metavar=("NX", "NY", "NZ"),
                        help="where the tissue's z axis (a bilayer's interface normal) points in the stack "
                             "(default 0 0 1); a tilted view is a finite field of view of the periodic tissue")
    parser.add_argument("--periodic", action="store_true",
                        help="rasterise the periodic box itself (cells on its faces wrap around, in two pieces) "
                             "instead of a finite field of view of the tissue, whose border cells are cut as in "
                             "any image")
    parser.add_argument("--l0-um", type=float, default=1.0, metavar="L0",
                        help="the cell length l0 in micrometres: the spacing is written in um as if the tissue's "
                             "cells were L0 um across (default 1: lengths in l0)")


def run(args) -> int:
    import pandas as pd
    import tifffile

    from .. import data
    from .._atomic import atomic_path
    from ._inputs import load_simulated
    from ._outputs import prepare_file

    if not 2.0 <= args.voxels_per_l0 <= 64.0:
        raise ValueError(f"--voxels-per-l0 {args.voxels_per_l0} is absurd: use 6-24 (12 is typical)")
    if not 0.25 <= args.z_factor <= 8.0:
        raise ValueError(f"--z-factor {args.z_factor} is absurd: use 1-4 (confocal stacks are ~2-3)")
    if not args.l0_um > 0:
        raise ValueError(f"--l0-um {args.l0_um} must be a positive length in micrometres")
    out = prepare_file(args.output, overwrite=args.overwrite, what="label stack")
    stem = out.name.split(".")[0]
    tpath = prepare_file(args.types_out if args.types_out else out.with_name(f"{stem}_types.csv"),
                         overwrite=args.overwrite, what="types CSV", option="--types-out")
    if tpath.resolve() == out.resolve():
        raise ValueError(f"--types-out {tpath} is the stack itself: give another name")
    points, types, box = load_simulated(args.tissue)
    points = np.mod(np.asarray(points, float) + np.asarray(args.shift) * box, box)
    if args.periodic:
        if tuple(args.normal) != (0.0, 0.0, 1.0):
            raise ValueError("--normal tilts a field of view: it does not apply to --periodic")
        labels, spacing = data.rasterize(points, box, voxels_per_l0=args.voxels_per_l0, z_factor=args.z_factor)
        cells = np.arange(len(points))
    else:
        labels, spacing, cells = data.rasterize_view(points, box, normal=args.normal, voxels_per_l0=args.voxels_per_l0,
                                                     z_factor=args.z_factor)
    spacing = spacing * args.l0_um
    dtype = np.uint16 if labels.max() < 65536 else np.uint32
    names = np.array(["A", "B"])[np.asarray(types, int)[cells]]
    out.parent.mkdir(parents=True, exist_ok=True)
    tpath.parent.mkdir(parents=True, exist_ok=True)
    # the stack and its types as a pair: both written to temporary names, then both renamed
    with atomic_path(tpath) as ttmp, atomic_path(out) as tmp:
        tifffile.imwrite(tmp, labels.astype(dtype), ome=True, compression="zlib",
                         metadata={"axes": "ZYX", "PhysicalSizeZ": float(spacing[0]),
                                   "PhysicalSizeY": float(spacing[1]), "PhysicalSizeX": float(spacing[2]),
                                   "PhysicalSizeZUnit": "µm", "PhysicalSizeYUnit": "µm", "PhysicalSizeXUnit": "µm"})
        pd.DataFrame({"label": np.arange(1, len(names) + 1), "type": names, "cell": cells}).to_csv(ttmp, index=False)
    print(json.dumps({"stack": str(out), "types": str(tpath), "shape_zyx": list(labels.shape),
                      "spacing_zyx_um": [float(v) for v in spacing], "l0_um": args.l0_um,
                      "labels": int(len(names)), "periodic": bool(args.periodic)}, indent=2))
    return 0
