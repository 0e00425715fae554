"""What the periodic engine's choice of triangulation to repair does to a step, in a campaign's own states.

    python benchmarks/bench_alternate.py [RUN_DIR ...] [--steps 300] [--repeats 2]

Each RUN_DIR is a calibration run's work directory (``sim/campaigns/steady/work/<run>``: its
``sim/params.toml`` and its last ``snapshot_K.npz``; default: the steady campaign's three
s0 = 5.5 runs). From the snapshot, the run's own dynamics (its s0, sigma, v0, D_r, dt) is
stepped ``--steps`` times with :class:`hitgeom.geometry.periodic.PeriodicEngine` under each
``alternate`` choice ("never": always the latest triangulation; "auto", the default; "always":
always the one of two steps back), the choices interleaved ``--repeats`` times in one process,
the same random numbers for each. Prints a markdown table: median and mean ms per step, flips
per step, the share of steps that repaired the triangulation of two steps back, and the
positions' largest difference from the "never" run after the last step (the trajectories agree
to rounding: every choice gives the same Delaunay triangulation).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = [ROOT / "sim/campaigns/steady/work" / f"s0-5.500_sigma-{s:.4f}_r0" for s in (0.1, 0.6, 2.4)]
CHOICES = ("never", "auto", "always")


def _last_snapshot(run: Path) -> Path:
    snaps = sorted(run.glob("snapshot_*.npz"), key=lambda p: int(p.stem.split("_")[1]))
    if not snaps:
        raise SystemExit(f"{run}: no snapshot_K.npz (give a calibration run's work directory)")
    return snaps[-1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="*", type=Path, default=DEFAULT)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)

    from hitgeom.geometry.periodic import PeriodicEngine
    from hitgeom.sim import SimParams, load_state, step

    print("| run | sigma | dt | alternate | ms/step (median) | ms/step (mean) | flips per step | from two steps back |"
          " max position difference |")
    print("|---|---|---|---|---|---|---|---|---|")
    for run in args.runs:
        p = SimParams.from_toml(run / "sim" / "params.toml")
        start = load_state(_last_snapshot(run))
        res = {c: [] for c in CHOICES}
        last = {}
        for _ in range(args.repeats):
            for choice in CHOICES:
                engine = PeriodicEngine(start.box, alternate=choice)
                rng = np.random.default_rng(7)
                s, times = start, []
                for _ in range(args.steps):
                    t0 = time.perf_counter()
                    s, _ = step(s, p, rng, engine)
                    times.append(time.perf_counter() - t0)
                c = engine.counters
                res[choice].append((times[10:], c["flips"] / args.steps, c["from_previous"] / args.steps))
                last[choice] = s.positions
        for choice in CHOICES:
            t = np.concatenate([r[0] for r in res[choice]])
            flips, prev = res[choice][0][1], res[choice][0][2]
            diff = np.abs(last[choice] - last["never"]).max()
            print(f"| {run.name} | {p.sigma:g} | {p.dt:g} | {choice} | {1e3 * np.median(t):.2f} | {1e3 * np.mean(t):.2f} "
                  f"| {flips:.0f} | {prev:.2f} | {diff:.1e} |", flush=True)


if __name__ == "__main__":
    main()
