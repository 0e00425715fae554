"""Time one dynamics step of the Voronoi model against freud's Voronoi on the same points.

Usage: python benchmarks/bench_step.py [--sizes 512 4096] [--steps 100] [--warmup 200]
       [--modes fresh kinetic] [--freud-threads 0]

A fluid bilayer (s0 = 5.5, sigma = 1) is first run for ``--warmup`` steps, then ``--steps``
steps are timed from the same state: with a fresh triangulation every step, and with the
kinetic triangulation kept and repaired between steps (``SimParams(kinetic=True)``). Each step
is tessellation + forces + update, as ``hitgeom.sim.step`` does it; freud's
``Voronoi().compute`` is timed on the positions of every 10th step of the first mode, in the
same process, with ``--freud-threads`` threads (0: freud's default, all cores). hitgeom runs on
one thread.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 4096])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--modes", nargs="+", default=["fresh", "kinetic"], choices=["fresh", "kinetic"])
    ap.add_argument("--freud-threads", type=int, default=0)
    args = ap.parse_args(argv)

    try:
        import freud
    except ImportError:
        raise SystemExit("bench_step.py compares with freud: pip install '.[bench]'") from None

    from hitgeom.geometry.kinetic import KineticTriangulation
    from hitgeom.sim import SimParams, dynamics_generator, initial_state, step

    if args.freud_threads:
        freud.parallel.set_num_threads(args.freud_threads)
    print(f"freud threads: {args.freud_threads or 'all'}; warm-up {args.warmup} steps; {args.steps} timed steps")
    print("| N | mode | ms/step | ratio to freud | freud Voronoi (ms) | full rebuilds | local rebuilds | flips per step "
          "| inverted slivers unfolded per step |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        p = SimParams(n=n, s0=5.5, sigma=1.0, initial="bilayer", seed=1)
        s0 = initial_state(p, seed=p.seed)
        rd = dynamics_generator(p.seed)
        box = s0.box
        warm = KineticTriangulation(box)
        for _ in range(args.warmup):
            s0, _ = step(s0, p, rd, warm)
        fbox = freud.box.Box(*box)
        voro = freud.locality.Voronoi()
        rows, t_freud, rows_reasons = [], [], {}
        for mode in args.modes:
            engine = KineticTriangulation(box) if mode == "kinetic" else None
            rng = np.random.default_rng(7)
            s, times = s0, []
            if engine is not None:
                engine.tessellate(s.positions)  # the first build is not a repair
                engine.counters.update(steps=0, flips=0, full_rebuilds=0, local_rebuilds=0, unfolded=0)
            for k in range(args.steps):
                t0 = time.perf_counter()
                s, _ = step(s, p, rng, engine)
                times.append(time.perf_counter() - t0)
                if mode == args.modes[0] and k % 10 == 0:
                    t0 = time.perf_counter()
                    voro.compute((fbox, s.positions - box / 2))
                    t_freud.append(time.perf_counter() - t0)
            c = engine.counters if engine is not None else None
            rows.append((mode, 1e3 * np.median(times), c))
            rows_reasons[mode] = dict(engine.reasons) if engine is not None else {}
        f = 1e3 * np.median(t_freud)
        for mode, ms, c in rows:
            full = f"{c['full_rebuilds']}/{args.steps}" if c else f"{args.steps}/{args.steps}"
            local = f"{c['local_rebuilds']}" if c else "-"
            flips = f"{c['flips'] / args.steps:.0f}" if c else "-"
            unfolded = f"{c['unfolded'] / args.steps:.1f}" if c else "-"
            print(f"| {n} | {mode} | {ms:.1f} | {ms / f:.2f} | {f:.1f} | {full} | {local} | {flips} | {unfolded} |",
                  flush=True)
        for mode, _, c in rows:
            if c is not None:
                why = rows_reasons[mode]
                print(f"<!-- N = {n} {mode}: why repairs gave up: {why or 'never'} -->", flush=True)


if __name__ == "__main__":
    main()
