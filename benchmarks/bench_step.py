"""Time one dynamics step of the Voronoi model against freud's Voronoi on the same points.

Usage: python benchmarks/bench_step.py [--sizes 512 4096] [--steps 50]

A fluid bilayer (s0 = 5.5, sigma = 1) is first run for 100 steps, then ``--steps`` steps are
timed (tessellation + gradients + forces + update, as ``hitgeom.sim.step`` does them); freud's
``Voronoi().compute`` is timed on the positions of every 10th timed step, in the same process.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 4096])
    ap.add_argument("--steps", type=int, default=50)
    args = ap.parse_args(argv)

    import freud

    from hitgeom.sim import SimParams, State, step
    from hitgeom.sim.dynamics import random_unit_vectors
    from hitgeom.sim.initial import initial_state
    from hitgeom.sim.run import _generators

    print("| N | ms per step | freud Voronoi (ms) | ratio | steps on the Qhull fallback |")
    print("|---|---|---|---|---|")
    for n in args.sizes:
        p = SimParams(n=n, s0=5.5, sigma=1.0, initial="bilayer", seed=1)
        ri, rd = _generators(p.seed)
        pts, types, box = initial_state(p, ri)
        s = State(pts, np.zeros((n, 3), dtype=np.int64), random_unit_vectors(n, ri), types, box)
        for _ in range(100):
            s, _ = step(s, p, rd)
        fbox = freud.box.Box(*box)
        voro = freud.locality.Voronoi()
        t_step, t_freud, fallbacks = [], [], 0
        for k in range(args.steps):
            t0 = time.perf_counter()
            s, info = step(s, p, rd)
            t_step.append(time.perf_counter() - t0)
            fallbacks += info.tessellation.diagnostics["method"] != "bowyer-watson"
            if k % 10 == 0:
                centred = s.positions - box / 2
                t0 = time.perf_counter()
                voro.compute((fbox, centred))
                t_freud.append(time.perf_counter() - t0)
        a, b = 1e3 * np.median(t_step), 1e3 * np.median(t_freud)
        print(f"| {n} | {a:.1f} | {b:.1f} | {a / b:.2f} | {fallbacks}/{args.steps} |", flush=True)


if __name__ == "__main__":
    main()
