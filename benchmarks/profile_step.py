"""Where the time of a kinetic dynamics step goes, stage by stage.

Usage: python benchmarks/profile_step.py [--n 512] [--steps 100] [--warmup 200] [--repeat 1]

A fluid bilayer (s0 = 5.5, sigma = 1) is run ``--warmup`` steps, then ``--steps`` kinetic steps are timed
(``--repeat`` times from a copy of the same warmed-up state and engine, the best time of each
stage kept: the same steps, so two versions of the code can be compared on a busy machine,
e.g. with ``PYTHONPATH`` pointing at a worktree of another commit) with every stage wrapped in a timer (flip repair, local re-triangulation, image check, the
triangulation handed to the geometry, facet rings, facet geometry, cell sums, forces, energy);
"other" is the rest of the step (Python). Printed per step, in ms.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)

    import copy

    from hitgeom.geometry import _gradients, _moments, _rings
    from hitgeom.geometry import kinetic as KM
    from hitgeom.sim import SimParams, dynamics_generator, initial_state, step
    from hitgeom.sim import dynamics as D

    n = args.n
    p = SimParams(n=n, s0=5.5, sigma=1.0, initial="bilayer", seed=1)
    s = initial_state(p, seed=p.seed)
    rd = dynamics_generator(p.seed)
    box = s.box
    engine = KM.KineticTriangulation(box)
    for _ in range(args.warmup):
        s, _ = step(s, p, rd, engine)

    spent = defaultdict(float)

    damaged = []

    def timed(module, name, label):
        f = getattr(module, name)

        def wrapper(*a, **k):
            t0 = time.perf_counter()
            out = f(*a, **k)
            spent[label] += time.perf_counter() - t0
            if label == "local re-triangulation":
                damaged.append(len(a[6]))  # the damaged tetrahedra handed over (seeds)
            return out

        setattr(module, name, wrapper)

    for module, name, label in [(KM.FL, "repair", "flip repair"), (KM.LR, "retriangulate", "local re-triangulation"),
                                (KM, "check_state", "absent-image check"), (KM, "insert_images", "image insertion"),
                                (KM, "triangulation_of", "strip + circumcentres"), (_rings, "facet_rings", "facet rings"),
                                (_moments, "facet_geometry", "facet geometry"), (_moments, "cell_moments", "cell sums"),
                                (_gradients, "weighted_gradient", "forces"), (D, "energy_of", "energy")]:
        timed(module, name, label)
    best, counters = None, None
    for _ in range(args.repeat):
        s1, e1, rd1 = copy.deepcopy((s, engine, rd))
        spent.clear()
        damaged.clear()
        t0 = time.perf_counter()
        for _ in range(args.steps):
            s1, _ = step(s1, p, rd1, e1)
        row = dict(spent)
        row["total"] = time.perf_counter() - t0
        row["other"] = row["total"] - sum(spent.values())
        best = row if best is None else {k: min(best.get(k, np.inf), v) for k, v in row.items()}
        counters = {k: e1.counters[k] - engine.counters[k] for k in engine.counters}
    per = 1e3 / args.steps
    print(f"N = {n}: {best['total'] * per:.2f} ms per kinetic step (best of {args.repeat}; {counters})")
    print(f"  damaged tetrahedra (inverted, flat or stuck) handed to local re-triangulation: "
          f"{sum(damaged) / args.steps:.1f} per step")
    for label, t in sorted(best.items(), key=lambda kv: -kv[1]):
        if label not in ("total", "other"):
            print(f"  {label:24s} {t * per:7.3f} ms")
    print(f"  {'other':24s} {best['other'] * per:7.3f} ms")


if __name__ == "__main__":
    main()
