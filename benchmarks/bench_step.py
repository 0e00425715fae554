"""Time one dynamics step of the Voronoi model against freud's Voronoi on the same points.

Usage: python benchmarks/bench_step.py [--sizes 512 4096] [--steps 100]

A fluid bilayer (s0 = 5.5, sigma = 1) is first run for 200 steps, then ``--steps`` steps are
timed twice from the same state: with a fresh triangulation every step, and with the kinetic
triangulation kept and repaired between steps (``SimParams(kinetic=True)``). Each step is
tessellation + gradients + forces + update, as ``hitgeom.sim.step`` does it; freud's
``Voronoi().compute`` is timed on the positions of every 10th step, in the same process.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 4096])
    ap.add_argument("--steps", type=int, default=100)
    args = ap.parse_args(argv)

    import freud

    from hitgeom.geometry.kinetic import KineticTriangulation
    from hitgeom.sim import SimParams, State, step
    from hitgeom.sim.dynamics import random_unit_vectors
    from hitgeom.sim.initial import initial_state
    from hitgeom.sim.run import _generators

    print("| N | fresh ms/step | ratio to freud | kinetic ms/step | ratio to freud | freud Voronoi (ms) | "
          "kinetic full rebuilds | flips per step |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        p = SimParams(n=n, s0=5.5, sigma=1.0, initial="bilayer", seed=1)
        ri, rd = _generators(p.seed)
        pts, types, box = initial_state(p, ri)
        s0 = State(pts, np.zeros((n, 3), dtype=np.int64), random_unit_vectors(n, ri), types, box)
        for _ in range(200):
            s0, _ = step(s0, p, rd)
        fbox = freud.box.Box(*box)
        voro = freud.locality.Voronoi()
        results, t_freud = {}, []
        for mode in ("fresh", "kinetic"):
            engine = KineticTriangulation(box) if mode == "kinetic" else None
            rng = np.random.default_rng(7)
            s, times = s0, []
            if engine is not None:
                engine.tessellate(s.positions)  # the first build is not a repair
                engine.counters.update(steps=0, flips=0, full_rebuilds=0)
            for k in range(args.steps):
                t0 = time.perf_counter()
                s, _ = step(s, p, rng, engine)
                times.append(time.perf_counter() - t0)
                if mode == "fresh" and k % 10 == 0:
                    t0 = time.perf_counter()
                    voro.compute((fbox, s.positions - box / 2))
                    t_freud.append(time.perf_counter() - t0)
            results[mode] = (1e3 * np.median(times), engine)
        f = 1e3 * np.median(t_freud)
        fresh, kin = results["fresh"][0], results["kinetic"][0]
        c = results["kinetic"][1].counters
        print(f"| {n} | {fresh:.1f} | {fresh / f:.2f} | {kin:.1f} | {kin / f:.2f} | {f:.1f} | "
              f"{c['full_rebuilds']}/{args.steps} | {c['flips'] / args.steps:.0f} |", flush=True)


if __name__ == "__main__":
    main()
