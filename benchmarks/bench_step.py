"""Time one dynamics step of the Voronoi model against freud's Voronoi on the same points.

Usage: python benchmarks/bench_step.py [--sizes 512 4096] [--steps 100] [--warmup 200]
       [--modes fresh kinetic] [--freud-threads 0] [--passes]

A fluid bilayer (s0 = 5.5, sigma = 1) is first run for ``--warmup`` steps, then ``--steps``
steps are timed from the same state: with a fresh triangulation every step, and with the
kinetic triangulation kept and repaired between steps (``SimParams(kinetic=True)``). Each step
is tessellation + forces + update, as ``hitgeom.sim.step`` does it. The modes take turns in
chunks of ``CHUNK`` steps (each on its own trajectory), so that a slow spell of a shared machine
falls on all of them alike; freud's ``Voronoi().compute`` is timed once per chunk of the first
mode, on its positions, in the same process, with ``--freud-threads`` threads (0: freud's
default, all cores). hitgeom runs on one thread.

``--modes periodic`` (not in the default modes) times the periodic triangulation of the originals
(``hitgeom.geometry.periodic.PeriodicEngine``, ``SimParams(engine="periodic")``): its
"full rebuilds" are fresh builds after a failed repair, "local rebuilds" the regions it
re-triangulated where flips could not mend the triangulation (the moves it split in halves
because that failed are printed after the table). ``--passes`` then also prints, per size, the
median time of each of its passes on the final state of the timed steps (ms).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

#: steps each mode runs before the next takes its turn
CHUNK = 10


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 4096])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--modes", nargs="+", default=["fresh", "kinetic"], choices=["fresh", "kinetic", "periodic"])
    ap.add_argument("--freud-threads", type=int, default=0)
    ap.add_argument("--passes", action="store_true", help="per-pass times of the periodic engine")
    args = ap.parse_args(argv)

    try:
        import freud
    except ImportError:
        raise SystemExit("bench_step.py compares with freud: pip install '.[bench]'") from None

    from hitgeom.geometry.kinetic import KineticTriangulation
    from hitgeom.geometry.periodic import PeriodicEngine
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
        # the modes take turns in chunks of CHUNK steps, each on its own trajectory from the same
        # state, so that the machine's slow spells fall on all of them alike
        runs = {}
        for mode in args.modes:
            engine = {"kinetic": KineticTriangulation, "periodic": PeriodicEngine}.get(mode, lambda b: None)(box)
            if engine is not None:
                engine.tessellate(s0.positions)  # the first build is not a repair
                engine.counters.update({k: 0 for k in engine.counters})
            runs[mode] = {"engine": engine, "rng": np.random.default_rng(7), "state": s0, "times": []}
        for k0 in range(0, args.steps, CHUNK):
            for mode in args.modes:
                r = runs[mode]
                for k in range(k0, min(k0 + CHUNK, args.steps)):
                    t0 = time.perf_counter()
                    r["state"], _ = step(r["state"], p, r["rng"], r["engine"])
                    r["times"].append(time.perf_counter() - t0)
                if mode == args.modes[0]:
                    t0 = time.perf_counter()
                    voro.compute((fbox, r["state"].positions - box / 2))
                    t_freud.append(time.perf_counter() - t0)
        for mode in args.modes:
            r = runs[mode]
            engine = r["engine"]
            rows.append((mode, 1e3 * np.median(r["times"]), _counters(engine)))
            rows_reasons[mode] = dict(engine.reasons) if engine is not None else {}
            if mode == "periodic" and args.passes:
                passes = _periodic_passes(engine, r["state"], p)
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
                halves = f"; moves bisected {c['bisections']}" if mode == "periodic" else ""
                print(f"<!-- N = {n} {mode}: why repairs gave up: {why or 'never'}{halves} -->", flush=True)
        if "periodic" in args.modes and args.passes:
            print(f"<!-- N = {n} periodic passes (ms): "
                  + ", ".join(f"{k} {v:.3f}" for k, v in passes.items()) + " -->", flush=True)


def _counters(engine):
    """The table's counters of a kinetic or periodic engine (None for fresh builds)."""
    if engine is None:
        return None
    c = engine.counters
    return {"full_rebuilds": c["full_rebuilds"], "local_rebuilds": c["local_rebuilds"], "flips": c["flips"],
            "unfolded": c.get("unfolded", 0), "bisections": c.get("bisections", 0)}


def _periodic_passes(engine, s, p, repeats=30):
    """Median time (ms) of each pass of the periodic engine on the state ``s``."""
    from hitgeom.geometry import _periodic_build as PB
    from hitgeom.geometry import _periodic_voronoi as PV
    from hitgeom.sim import energy_of

    tri = engine.tri
    tri.repair(s.positions)
    X, box, n, K = tri.points, tri.box, tri.n_points, tri.n_tets
    V, O, NB, NF, E, FE = tri._V, tri._O, tri._NB, tri._NF, tri._E, tri._FE
    H, _, _, _, _ = PB.circumcentres(X, box, V, O, K)
    avec, cnum, wsum, _ = PV.face_geometry(X, box, V, O, NB, NF, H, E, FE, K, n)
    v = tri.voronoi()
    _, w = energy_of(v, s.types, s0=p.s0, sigma=p.sigma)
    pos = s.positions.copy()
    work = {
        "circumcentres": lambda: PB.circumcentres(X, box, V, O, K),
        "face geometry": lambda: PV.face_geometry(X, box, V, O, NB, NF, H, E, FE, K, n),
        "facet table": lambda: PV.facet_table(X, box, FE, avec, cnum, wsum, 1e-12, n),
        "voronoi (all three)": tri.voronoi,
        "energy weights": lambda: energy_of(v, s.types, s0=p.s0, sigma=p.sigma),
        "forces": lambda: v.gradient(*w),
        "flip repair, no move": lambda: tri.repair(pos),  # last: it makes v stale
    }
    out = {}
    for name, fn in work.items():
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        out[name] = 1e3 * float(np.median(ts))
    out["tetrahedra per point"] = K / n
    return out


if __name__ == "__main__":
    main()
