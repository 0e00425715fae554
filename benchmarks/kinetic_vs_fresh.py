"""The kinetic engine against fresh builds, step after step, at any size and state.

Usage: python benchmarks/kinetic_vs_fresh.py [--n 512] [--warmup 1500] [--steps 300] [--permuted]
       [--engine kinetic] [--sigma 1] [--dt 0.01]

A fluid bilayer (s0 = 5.5, sigma = 1, dt = 0.01 unless given) is run ``--warmup`` steps with the kinetic engine; then, for
``--steps`` steps, the kinetic tessellation of each state is compared with a fresh build of the
same points: face counts, volumes and areas (rtol 1e-11) and forces (largest difference over the
largest force). Prints the steps that differ, the force differences and the engine's counters
(full rebuilds and why). The tests do the same at N <= 216; this is for the sizes and the long
warm-ups that are too slow for them. With ``--permuted`` a fresh build of the same points in a
random order is compared with the fresh build too: the spread of the forces between two exact
builds (the order of the sums), against which the kinetic engine's differences are to be read.
``--engine periodic`` compares the periodic triangulation of the originals instead
(``hitgeom.geometry.periodic.PeriodicEngine``, ``SimParams(engine="periodic")``; the warm-up still runs the kinetic
engine, so both start from the same state).
"""

from __future__ import annotations

import argparse

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("--warmup", type=int, default=1500)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--permuted", action="store_true")
    ap.add_argument("--engine", choices=["kinetic", "periodic"], default="kinetic")
    ap.add_argument("--sigma", type=float, default=1.0)
    ap.add_argument("--dt", type=float, default=0.01)
    args = ap.parse_args(argv)

    from hitgeom.geometry import tessellate
    from hitgeom.geometry.kinetic import KineticTriangulation
    from hitgeom.geometry.periodic import PeriodicEngine
    from hitgeom.sim import SimParams, dynamics_generator, energy_of, initial_state, step

    p = SimParams(n=args.n, s0=5.5, sigma=args.sigma, dt=args.dt, initial="bilayer", seed=1)
    s = initial_state(p, seed=p.seed)
    rd = dynamics_generator(p.seed)
    types, box = s.types, s.box
    kt = KineticTriangulation(box)
    for _ in range(args.warmup):
        s, _ = step(s, p, rd, kt)
    kt = (KineticTriangulation if args.engine == "kinetic" else PeriodicEngine)(box)  # counters from here
    rel, bad, rel_fresh = [], 0, []
    order = np.random.default_rng(0)
    for i in range(args.steps):
        # the engine's tessellation is the one the step itself made (one engine call per step,
        # as in a run: the periodic engine's choice of what to repair follows the steps)
        s_next, info = step(s, p, rd, kt)
        a = info.tessellation
        b = tessellate(s.positions, box, gradients=True)
        same = (np.array_equal(a.n_faces, b.n_faces) and np.allclose(a.volumes, b.volumes, rtol=1e-11, atol=1e-13)
                and np.allclose(a.areas, b.areas, rtol=1e-11, atol=1e-13))
        _, wa = energy_of(a, types, s0=p.s0, sigma=p.sigma)
        _, wb = energy_of(b, types, s0=p.s0, sigma=p.sigma)
        fa, fb = -a.gradient(*wa), -b.gradient(*wb)
        rel.append(np.abs(fa - fb).max() / np.abs(fb).max())
        if args.permuted:
            perm = order.permutation(p.n)
            c = tessellate(s.positions[perm], box, gradients=True)
            _, wc = energy_of(c, types[perm], s0=p.s0, sigma=p.sigma)
            fc = np.empty_like(fb)
            fc[perm] = -c.gradient(*wc)
            rel_fresh.append(np.abs(fc - fb).max() / np.abs(fb).max())
        if not same or rel[-1] > 5e-11:
            bad += 1
            print(f"step {i}: differs (geometry equal: {same}, force difference {rel[-1]:.2e})")
        s = s_next
    c = kt.counters
    if args.engine == "periodic":
        print(f"N = {args.n}, {args.warmup} steps in, periodic engine: {bad} of {args.steps} steps differ from a "
              f"fresh build; force difference max {max(rel):.1e}, median {np.median(rel):.1e} of the largest force")
        if rel_fresh:
            print(f"two fresh builds (points in another order): force difference max {max(rel_fresh):.1e}, "
                  f"median {np.median(rel_fresh):.1e} of the largest force")
        print(f"engine calls {c['steps']}: repaired {c['repairs']} ({c['from_previous']} from the triangulation "
              f"of two steps back), rebuilt {c['full_rebuilds']} (the first build included), handed over "
              f"{c['handed_over']}; flips per step {c['flips'] / args.steps:.0f}; "
              f"regions re-triangulated {c['local_rebuilds']}, moves bisected {c['bisections']}; "
              f"why repairs gave up: {kt.reasons or 'never'}")
        worst = np.argsort(rel)[::-1][:5]
        print("largest force differences at steps " + ", ".join(f"{i} ({rel[i]:.1e})" for i in worst))
        return
    print(f"N = {args.n}, {args.warmup} steps in: {bad} of {args.steps} steps differ from a fresh build; "
          f"force difference max {max(rel):.1e}, median {np.median(rel):.1e} of the largest force")
    if rel_fresh:
        print(f"two fresh builds (points in another order): force difference max {max(rel_fresh):.1e}, "
              f"median {np.median(rel_fresh):.1e} of the largest force")
    print(f"full rebuilds {c['full_rebuilds']} (the first build included), local re-triangulations "
          f"{c['local_rebuilds']}, flips per step {c['flips'] / args.steps:.0f} (of which inverted slivers "
          f"unfolded {c['unfolded'] / args.steps:.1f}); why repairs gave up: "
          f"{kt.reasons or 'never'}")


if __name__ == "__main__":
    main()
