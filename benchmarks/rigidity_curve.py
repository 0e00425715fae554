"""The rigidity transition of the 3D Voronoi model (the table in docs/simulation.md).

Usage: python benchmarks/rigidity_curve.py [--n 64] [--seeds 1 2 3]

Minimises random configurations with L-BFGS (polished by FIRE) to max |F| <= 1e-9 and prints
the energy per cell and the mean shape index for each s0.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--s0", type=float, nargs="+", default=[5.0, 5.2, 5.3, 5.4, 5.45, 5.6])
    args = ap.parse_args(argv)

    from hitgeom import data
    from hitgeom.geometry import tessellate
    from hitgeom.sim import minimize

    print("| s0 | seed | energy per cell | mean shape index | converged | evaluations | seconds |")
    print("|---|---|---|---|---|---|---|")
    for s0 in args.s0:
        for seed in args.seeds:
            p, b = data.random_points(args.n, seed=seed)
            t0 = time.perf_counter()
            r = minimize(p, np.zeros(args.n, int), b, s0=s0, method="lbfgs", ftol=1e-9, max_iter=50000)
            s = tessellate(r.points, b).shape_indices.mean()
            print(f"| {s0} | {seed} | {r.energy_per_cell:.4g} | {s:.4f} | {r.converged} | {r.n_evaluations} | "
                  f"{time.perf_counter() - t0:.0f} |", flush=True)


if __name__ == "__main__":
    main()
