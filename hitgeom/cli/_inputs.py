"""The tissue inputs shared by ``hitgeom measure`` and ``hitgeom estimate``: a label volume, a
surface mesh, a folder of cell meshes, or an exact simulated tessellation (a run directory, an
``.npz`` with positions / types / box, or the last frame of a ``.gsd`` trajectory)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..measure.labels import SMOOTHING
from ._console import detail, kernels_ready, progress, say

MESH_SUFFIXES = (".vtk", ".vtu", ".vtp")
CELL_MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off")
LABEL_SUFFIXES = (".tif", ".tiff", ".h5", ".hdf5", ".zarr", ".npy", ".npz")


def add_input_arguments(parser, *, types_required: bool = False, stack_optional: bool = False) -> None:
    parser.add_argument("stack", nargs="?" if stack_optional else None, help="label volume (z, y, x): .tif .tiff .h5 .hdf5 .zarr .npy .npz; "
                                      "a surface mesh .vtk .vtu .vtp; a folder of LABEL.ply/.obj/.stl; or a "
                                      "simulated tissue: a run directory, .npz with positions/types/box, .gsd")
    parser.add_argument("--types", required=types_required,
                        help="cell types: a CSV with columns label,type, or a type image of the same shape "
                             "(not needed for a simulated tissue)")
    parser.add_argument("--spacing", type=float, nargs=3, metavar=("DZ", "DY", "DX"),
                        help="voxel size in micrometres, for a file that does not record it (one that disagrees "
                             "with the file's is refused unless --override-spacing)")
    parser.add_argument("--override-spacing", action="store_true",
                        help="use --spacing even where the file records another spacing")
    parser.add_argument("--dataset", help="name of the label array inside an HDF5 / zarr / npz file")
    parser.add_argument("--interface", nargs=2, metavar=("A", "B"),
                        help="the two types of the interface (needed when there are more than two)")
    parser.add_argument("--background", type=int, default=0, help="background label (default 0)")
    parser.add_argument("--smoothing", type=int, default=SMOOTHING, metavar="PASSES",
                        help=f"passes of the majority filter that denoises label boundaries before measuring "
                             f"(default {SMOOTHING}; 0 measures the labels as they are)")
    parser.add_argument("--downsample", type=int, nargs="+", metavar="K",
                        help="measure every K-th voxel (one K for all axes, or KZ KY KX): for stacks much finer "
                             "than a cell needs (more than ~16 voxels per cell length)")
    parser.add_argument("--keep-flagged", action="store_true",
                        help="keep the cells that quality control flags (in pieces, merged, split, background-like) "
                             "in the statistics; by default they are left out")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def add_simulated_arguments(parser, output_help: str) -> None:
    """The positional TISSUE (a simulated tissue) and ``-o OUTPUT`` of export / render / rasterize."""
    parser.add_argument("tissue", help="a run directory, an .npz with positions/types/box, or a .gsd trajectory")
    parser.add_argument("-o", "--output", required=True, help=output_help)


def _simulated(stack: Path):
    """(positions, types, box) of a simulated tissue, or None when ``stack`` is not one."""
    if stack.is_dir() and (stack / "checkpoint.npz").exists():
        stack = stack / "checkpoint.npz"
    if stack.suffix.lower() == ".npz" and stack.exists():
        with np.load(stack, allow_pickle=False) as d:
            if {"positions", "types", "box"} <= set(d.files):
                return d["positions"], d["types"], d["box"]
        return None
    if stack.suffix.lower() == ".gsd":
        import gsd.hoomd

        with gsd.hoomd.open(str(stack), "r") as traj:
            if len(traj) == 0:
                raise ValueError(f"{stack} holds no frames")
            f = traj[-1]
            box = np.asarray(f.configuration.box[:3], float)
            return np.mod(np.asarray(f.particles.position, float) + box / 2, box), f.particles.typeid.astype(int), box
    return None


def load_simulated(path):
    """(positions, types, box) of a simulated tissue at ``path``, or a one-line error."""
    src = Path(path)
    if not src.exists():
        raise FileNotFoundError(f"no such file or directory: {src}")
    sim = _simulated(src)
    if sim is None:
        raise ValueError(f"{src} is not a simulated tissue (a run directory, an .npz with positions, types and "
                         "box, or a .gsd trajectory)")
    return sim


def load_tissue(args):
    """(tissue, spacing or None, source kind) from the parsed input arguments."""
    from .. import measure

    stack = Path(args.stack)
    if not stack.exists():
        raise FileNotFoundError(f"no such file or directory: {stack}")
    interface = tuple(args.interface) if args.interface else None
    sim = _simulated(stack)
    if sim is not None:
        from ..geometry import tessellate

        points, types, box = sim
        kernels_ready(args)
        detail(args, f"input: a simulated tissue of {len(points)} cells (lengths in l0)")
        return measure.Tissue.from_tessellation(tessellate(points, box), types), None, "tessellation"
    if args.types is None:
        raise ValueError("give the cell types with --types TYPES.csv (columns label,type) or a type image")
    if stack.suffix.lower() in MESH_SUFFIXES or (stack.is_dir() and stack.suffix.lower() != ".zarr"):
        return _mesh_tissue(stack, args.types, interface, args.background), None, "mesh"
    tissue, spacing = _label_tissue(args, args.types, interface)
    return tissue, spacing, "labels"


def _label_tissue(args, types, interface):
    from .. import measure
    from ..measure.io import read_labels
    from ..measure.labels import check_labels

    labels, recorded = read_labels(args.stack, dataset=args.dataset)
    check_labels(labels)  # a float image is no segmentation, whatever its spacing
    spacing = resolve_spacing(args, recorded)
    detail(args, f"input: labels {tuple(labels.shape)} {labels.dtype}, spacing (z, y, x) "
                 f"{_fmt(spacing)} um ({'from the file' if args.spacing is None else '--spacing'})")
    if Path(types).suffix.lower() in LABEL_SUFFIXES:
        types, _ = read_labels(types)
    steps = _steps(args.downsample)
    kernels_ready(args)
    tissue = measure.from_labels(labels, spacing, types=types, background=args.background,
                                 interface_types=interface, smoothing=args.smoothing, keep_flagged=args.keep_flagged,
                                 downsample=steps, progress=progress(args))
    return tissue, spacing


def _fmt(values) -> str:
    return " ".join(f"{v:g}" for v in values)


def resolve_spacing(args, recorded):
    """The spacing (dz, dy, dx) in micrometres to measure with: the one the file records, or
    ``--spacing`` where the file records none (or agrees with it to 1e-6). A ``--spacing`` that
    disagrees with the file is refused unless ``--override-spacing``."""
    name = Path(args.stack).name
    if getattr(args, "override_spacing", False) and args.spacing is None:
        raise ValueError("--override-spacing needs the spacing to use: --spacing DZ DY DX (micrometres, z first)")
    if args.spacing is None:
        if recorded is None:
            raise ValueError(f"{args.stack} does not record its voxel spacing: give it with --spacing DZ DY DX "
                             "(micrometres, z first)")
        return np.asarray(recorded, float)
    given = np.array(args.spacing, float)
    if not (np.all(np.isfinite(given)) and np.all(given > 0)):
        raise ValueError(f"--spacing {_fmt(given)}: voxel sizes are positive lengths in micrometres")
    if recorded is not None and not np.allclose(given, recorded, rtol=1e-6, atol=0):
        if not args.override_spacing:
            raise ValueError(f"--spacing {_fmt(given)} um disagrees with the spacing {_fmt(recorded)} um that {name} "
                             "records: pass --override-spacing to use the given one (or leave --spacing out)")
        say(args, f"warning: --override-spacing: measuring with --spacing {_fmt(given)} um instead of the spacing "
                  f"{_fmt(recorded)} um that {name} records")
    return given


def _steps(values):
    """--downsample K or KZ KY KX as strides (z, y, x), or None."""
    if not values:
        return None
    if len(values) not in (1, 3):
        raise ValueError(f"--downsample takes one K or three (KZ KY KX); got {len(values)} numbers")
    if min(values) < 1:
        raise ValueError(f"--downsample {' '.join(map(str, values))}: strides are whole numbers >= 1")
    return tuple(values) * 3 if len(values) == 1 else tuple(values)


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
