"""``hitgeom warmup``: compile hitgeom's numba kernels once, on a tiny tissue, and say how long it took.

The kernels are compiled with ``cache=True``: numba writes the machine code beside the package
(or in its user cache when that is not writable, or in ``NUMBA_CACHE_DIR``), so the compile
happens once per install. Whether the cache is cold is read from numba's own cache index of each
kernel (:func:`cold_kernels`): an index that is missing, written by another numba version or for
an older source file counts as cold, exactly when numba would compile again.
"""

from __future__ import annotations

import importlib
import sys
import tempfile
import time

NAME = "warmup"
HELP = ("Compile hitgeom's numba kernels now (on a tiny tissue) so that the first real command does not "
        "spend minutes compiling; prints the measured time. Needed once per install.")

#: the modules whose kernels the warmup compiles: what tessellate (both engines), measure and a
#: kinetic run use. The local re-triangulation of the kinetic engine, reached only when flips
#: cannot mend a region, and the periodic engine's flip repair (``_periodic_flips``, minutes to
#: compile; a run with ``engine = "periodic"`` and a fresh periodic build where a near-tie needs
#: a flip reach it) are compiled when they are first needed
MODULES = ("hitgeom.geometry._bowyer_watson", "hitgeom.geometry._flips", "hitgeom.geometry._simplex",
           "hitgeom.geometry._verify", "hitgeom.geometry._grid", "hitgeom.geometry._rings", "hitgeom.geometry._moments",
           "hitgeom.geometry._gradients", "hitgeom.geometry._images", "hitgeom.geometry._triangulate",
           "hitgeom.geometry._periodic_build", "hitgeom.geometry._periodic_insert",
           "hitgeom.geometry._periodic_voronoi", "hitgeom.geometry.kinetic", "hitgeom.sim.dynamics",
           "hitgeom.measure.smoothing")
#: the time a cold compile took on two cores (hitgeom warmup, numba 0.6x): the estimate the
#: first-run message gives
TYPICAL_S = 90


def kernels() -> dict:
    """The cached numba dispatchers of :data:`MODULES` that are compiled on their own (those
    inlined into their callers are left out), by ``module.function``."""
    from numba.core.dispatcher import Dispatcher

    found = {}
    for name in MODULES:
        mod = importlib.import_module(name)
        for attr, obj in vars(mod).items():
            if isinstance(obj, Dispatcher) and obj.__module__ == name and type(obj._cache).__name__ != "NullCache" \
                    and obj.targetoptions.get("inline", "never") == "never":
                found[f"{name.rsplit('.', 1)[1]}.{attr}"] = obj
    return found


def cold_kernels() -> list:
    """The kernels of :func:`kernels` that numba's cache holds no valid machine code for."""
    cold = []
    for name, disp in kernels().items():
        try:
            index = disp._cache._cache_file._load_index()  # {} when missing, stale or of another numba
        except Exception:  # pragma: no cover - a numba whose cache internals differ: say cold, honestly unsure
            index = {}
        if not index:
            cold.append(name)
    return cold


def compile_kernels() -> float:
    """Call every kernel of :data:`MODULES` on tiny tissues (64 cells, and 200 for the periodic
    triangulation); returns the seconds taken."""
    import numpy as np

    from .. import data, measure
    from ..geometry import tessellate
    from ..geometry.periodic import INSERT_MIN, PeriodicTriangulation
    from ..sim import SimParams, Simulation, energy_and_forces, minimize

    t0 = time.perf_counter()
    points, box = data.random_points(64, seed=0)
    types = (points[:, 2] >= box[2] / 2).astype(np.int64)
    t = tessellate(points, box, gradients=True)
    t.gradient(2 * (t.volumes - 1), 2 * (t.areas - 5.5))
    many, big = data.random_points(INSERT_MIN + 72, seed=0)  # the periodic triangulation's path
    t = tessellate(many, big)
    t.gradient(2 * (t.volumes - 1), 2 * (t.areas - 5.5))
    t.centroids  # noqa: B018 - the facet rings
    PeriodicTriangulation.from_points(many, big).check()
    energy_and_forces(points, types, box, s0=5.5, sigma=1.0)
    minimize(points, types, box, s0=5.5, sigma=1.0, method="fire", max_iter=20, polish=False)
    with tempfile.TemporaryDirectory(prefix="hitgeom-warmup-") as tmp:
        p = SimParams(n=64, steps=20, log_every=10, trajectory_every=20, checkpoint_every=20, seed=0, kinetic=True)
        Simulation(p, f"{tmp}/run", progress=False).run()
    labels, spacing = data.rasterize(points, box, voxels_per_l0=5)
    measure.from_labels(labels, spacing, types={i + 1: "AB"[v] for i, v in enumerate(types)}, smoothing=1,
                        progress=False)
    return time.perf_counter() - t0


def ensure_compiled(*, quiet: bool = False) -> float | None:
    """Before a command's work: when the kernel cache is cold, compile the kernels with one line on
    stderr (``compiling kernels (first run only, ~N s) ... done in T s``); returns the seconds
    taken, or None when the cache was warm."""
    if not cold_kernels():
        return None
    if not quiet:
        print(f"hitgeom: compiling kernels (first run only, ~{TYPICAL_S} s) ...", end="", file=sys.stderr, flush=True)
    took = compile_kernels()
    if not quiet:
        print(f" done in {took:.0f} s", file=sys.stderr, flush=True)
    return took


def add_arguments(parser) -> None:
    parser.add_argument("--check", action="store_true",
                        help="only say whether the kernel cache is warm (exit 0) or cold (exit 1); compile nothing")


def run(args) -> int:
    from .._json import dumps

    cold = cold_kernels()
    if args.check:
        print(dumps({"warm": not cold, "cold_kernels": cold}) if getattr(args, "verbose", False) else
              ("warm" if not cold else f"cold: {len(cold)} of {len(kernels())} kernels not compiled"))
        return 0 if not cold else 1
    took = compile_kernels()
    left = cold_kernels()
    print(dumps({"compiled": len(cold), "kernels": len(kernels()), "seconds": round(took, 2),
                 "cache_was_cold": bool(cold), "still_cold": left}))
    return 0
