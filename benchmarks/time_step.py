"""Does the time step change the signatures? The same bilayer start run at dt and at smaller
steps over the same model time, the signatures measured on snapshots at the same times.

    python benchmarks/time_step.py --sigma 0.6 2.4 --dt 0.01 0.0025 --seed 3 4 5 6 --time 60 --measure-from 30

At high tension the explicit Euler step of the model overshoots the cusp of the interface
energy (consecutive displacements of a cell point in opposite directions), so a snapshot catches
interface cells off their mean positions. This prints, per (sigma, dt, seed), the mean and spread
of each signature over the snapshots and the mean cosine between consecutive displacements, and
writes the rows to --out (CSV). Runs at the same seed share their initial state; differences
between seeds at one dt show how far single runs scatter at these times.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

KEYS = ("s_boundary", "s_bulk", "nematic_order", "elongation", "registry", "delta_z",
        "facet_fraction_below_min", "facet_mean_observable_area_l0")


def run(sigma: float, dt: float, *, total_time: float, measure_from: float, every: float, s0: float, n: int,
        seed: int) -> list[dict]:
    from hitgeom.calibrate.runner import measure_state
    from hitgeom.geometry import wrap
    from hitgeom.geometry.kinetic import KineticTriangulation
    from hitgeom.sim import SimParams, dynamics_generator, initial_state, step

    p = SimParams(n=n, s0=s0, sigma=sigma, dt=dt, kinetic=True, seed=seed)
    st = initial_state(p, seed=seed)
    rng = dynamics_generator(seed)
    engine = KineticTriangulation(st.box)
    steps = int(round(total_time / dt))
    first, stride = int(round(measure_from / dt)), int(round(every / dt))
    rows, prev, cosines = [], None, []
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        before = st.unwrapped
        st, _ = step(st, p, rng, engine)
        disp = st.unwrapped - before
        if prev is not None and k > first:
            num = np.einsum("ij,ij->i", disp, prev)
            den = np.linalg.norm(disp, axis=1) * np.linalg.norm(prev, axis=1)
            cosines.append(float(np.mean(num[den > 0] / den[den > 0])))
        prev = disp
        if k >= first and (k - first) % stride == 0:
            row = measure_state(wrap(st.positions, st.box), st.types, st.box)
            rows.append({"sigma": sigma, "dt": dt, "time": k * dt, **{key: row[key] for key in KEYS}})
    wall = time.perf_counter() - t0
    for r in rows:
        r["step_cosine"] = float(np.mean(cosines)) if cosines else float("nan")
        r["wall_s"] = wall
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sigma", type=float, nargs="+", default=[4.0, 20.0])
    ap.add_argument("--dt", type=float, nargs="+", default=[0.01, 0.0025])
    ap.add_argument("--time", type=float, default=60.0, help="model time of each run")
    ap.add_argument("--measure-from", type=float, default=30.0, help="first snapshot time")
    ap.add_argument("--every", type=float, default=2.5, help="time between snapshots")
    ap.add_argument("--s0", type=float, default=5.5)
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("--seed", type=int, nargs="+", default=[1], help="seeds (one run per seed and dt)")
    ap.add_argument("--out", default="time_step.csv")
    a = ap.parse_args(argv)
    rows = []
    for sigma in a.sigma:
        for seed in a.seed:
            for dt in a.dt:
                rows += [{**r, "seed": seed} for r in run(sigma, dt, total_time=a.time, measure_from=a.measure_from,
                                                           every=a.every, s0=a.s0, n=a.n, seed=seed)]
                pd.DataFrame(rows).to_csv(a.out, index=False)
    df = pd.DataFrame(rows)
    summary = df.groupby(["sigma", "dt", "seed"]).agg({**{k: ["mean", "std"] for k in KEYS},
                                                       "step_cosine": "first", "wall_s": "first"})
    with pd.option_context("display.width", 200, "display.max_columns", 40, "display.precision", 4):
        print(summary)


if __name__ == "__main__":
    main()
