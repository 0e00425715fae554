"""Time and memory of hitgeom.measure.from_labels against scikit-image's regionprops_table.

Usage: python benchmarks/bench_measure.py [--side 512] [--cells 10000] [--cache DIR]

A periodic Voronoi tissue of ``--cells`` cells is rasterised into a ``side^3`` uint32 label
volume (cached as .npy in ``--cache``), then, in one process, timed and traced (tracemalloc
peak, which numpy's allocations report to) for
``regionprops_table(labels, properties=("label", "area", "centroid", "inertia_tensor"))`` and
for the whole ``from_labels`` measurement (volumes, moments, contacts, flags). Each is run twice:
once timed, once under tracemalloc for the peak.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc
from pathlib import Path

import numpy as np


def _measure(fn):
    """Wall time of a plain run, then the traced peak of a second run (tracing slows
    Python-heavy code, so it is kept out of the timing)."""
    t0 = time.perf_counter()
    out = fn()
    dt = time.perf_counter() - t0
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return out, dt, peak


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--side", type=int, default=512)
    ap.add_argument("--cells", type=int, default=10000)
    ap.add_argument("--cache", default="/tmp")
    args = ap.parse_args(argv)

    try:
        from skimage.measure import regionprops_table
    except ImportError:
        raise SystemExit("bench_measure.py compares with scikit-image: pip install '.[bench]'") from None

    from hitgeom import data, measure

    cache = Path(args.cache) / f"hitgeom_bench_labels_{args.side}_{args.cells}.npy"
    points, box = data.random_points(args.cells, seed=1)
    if cache.exists():
        labels = np.load(cache)
        l0 = (np.prod(box) / args.cells) ** (1 / 3)
        spacing = np.full(3, l0 * args.cells ** (1 / 3) / args.side)
    else:
        labels, spacing = data.rasterize(points, box, voxels_per_l0=args.side / args.cells ** (1 / 3))
        labels = labels.astype(np.uint32)
        np.save(cache, labels)
    types = {i + 1: "AB"[int(points[i, 2] > box[2] / 2)] for i in range(args.cells)}
    _, t_rp, m_rp = _measure(lambda: regionprops_table(labels, properties=("label", "area", "centroid", "inertia_tensor")))
    mb = labels.nbytes / 1e6
    print(f"labels {labels.shape} uint32 ({mb:.0f} MB)")
    print()
    print("| volume | cells | from_labels | regionprops_table (s) | from_labels (s) | time ratio | regionprops peak (MB) "
          "| from_labels peak (MB) | peak / volume bytes |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, kw in (("measurement only (smoothing=0, quality=False)", {"smoothing": 0, "quality": False}),
                     ("default (one smoothing pass, quality control)", {})):
        tissue, t_h, m_h = _measure(lambda: measure.from_labels(labels, spacing, types=types, **kw))
        print(f"| {args.side}^3 uint32 | {len(tissue.cells)} | {name} | {t_rp:.2f} | {t_h:.2f} | {t_h / t_rp:.2f} | "
              f"{m_rp / 1e6:.0f} | {m_h / 1e6:.0f} | {m_h / labels.nbytes:.2f} |", flush=True)


if __name__ == "__main__":
    main()
