"""Time hitgeom.geometry.tessellate against freud's Voronoi on the same random points.

Usage: python benchmarks/bench_tessellate.py [--quick] [--sizes 512 4096 ...] [--seeds 3]

Numba kernels are compiled (and cached) in a warm-up call before anything is timed. Each size
is timed on several random configurations (seeds), each configuration several times; the table
reports the mean over configurations of the median over repeats. ``tessellate`` runs hitgeom's
numba Bowyer-Watson (its default); the Qhull column times the fallback engine on the same points.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np


def _median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 4096, 32768])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="N = 512 only, one seed")
    args = ap.parse_args(argv)
    if args.quick:
        args.sizes, args.seeds = [512], 1

    try:
        import freud
    except ImportError:
        raise SystemExit("bench_tessellate.py compares with freud: pip install '.[bench]'") from None
    import numba
    import scipy

    from hitgeom import __version__, data
    from hitgeom.geometry import tessellate

    tessellate(*data.random_points(64, seed=0), gradients=True)  # compile / load the cache

    print(f"hitgeom {__version__}, freud {freud.__version__}, scipy {scipy.__version__}, "
          f"numba {numba.__version__}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cpus, numba threads {numba.config.NUMBA_NUM_THREADS}")
    print()
    print("| N | freud Voronoi (ms) | tessellate (ms) | ratio | tessellate + gradients (ms) | ratio | "
          "us per cell (geometry) | engine | tessellate, Qhull engine (ms) | ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        repeats = max(2, int(4096 * 3 / n))
        tf, tg, tgg, tq, engines = [], [], [], [], set()
        for seed in range(args.seeds):
            points, box = data.random_points(n, seed=1000 + seed)
            fbox = freud.box.Box(*box)
            centred = points - box / 2
            voro = freud.locality.Voronoi()
            tf.append(_median_time(lambda: voro.compute((fbox, centred)), repeats))
            tg.append(_median_time(lambda: tessellate(points, box), repeats))
            tgg.append(_median_time(lambda: tessellate(points, box, gradients=True), repeats))
            tq.append(_median_time(lambda: tessellate(points, box, method="qhull"), max(1, repeats // 2)))
            engines.add(tessellate(points, box).diagnostics["method"])
        f, g, gg, q = (1e3 * float(np.mean(x)) for x in (tf, tg, tgg, tq))
        print(f"| {n} | {f:.1f} | {g:.1f} | {g / f:.2f} | {gg:.1f} | {gg / f:.2f} | "
              f"{1e3 * g / n:.1f} | {', '.join(sorted(engines))} | {q:.1f} | {q / f:.2f} |", flush=True)


if __name__ == "__main__":
    main()
