"""The order in which the steady-state campaign and its activity variants are run (resumable).

    python sim/steady_queue.py [WORKERS]

runs, each stage resuming what an earlier call left: the campaign's three s0 = 5.5 points
(sigma = 0.1, 0.6, 2.4, replicate 0); the four activity variants at sigma = 0.6, then at 0.1 and
2.4 (replicate 0); replicate 0 of every grid point; replicate 0 of the held-out runs
(sim/validation_steady.toml, for the acceptance test on a one-replicate table); every replicate;
the held-out runs' second replicates; the variants' second replicates. Results go to sim/campaigns/ (``keep_work``: the checkpoints stay, so a later, stricter
protocol can extend a run); commit them as they land. A stage that fails is reported and the
queue goes on.
"""

import sys
from dataclasses import replace
from pathlib import Path

from hitgeom.calibrate import Campaign, calibrate

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = ("v0-0.05", "v0-0.2", "Dr-0.25", "Dr-4.0")
POINTS = {"s0": (5.5,), "sigma": (0.1, 0.6, 2.4)}


def stage(toml, out, workers, **sub):
    camp = Campaign.from_toml(ROOT / toml)
    if sub:
        camp = replace(camp, **sub)
    print(f"== {toml} -> {out} {sub}", flush=True)
    try:
        calibrate(camp, ROOT / out, n_workers=workers, progress=True, keep_work=True)
    except Exception as exc:  # one stage's failure does not stop the queue
        print(f"stage failed: {type(exc).__name__}: {exc}", flush=True)


def main(workers: int = 1) -> None:
    stage("sim/calibration_steady.toml", "sim/campaigns/steady", workers, replicates=1, **POINTS)
    for sub in ({"sigma": (0.6,)}, {}):
        for v in VARIANTS:
            stage(f"sim/activity/{v}.toml", f"sim/campaigns/activity/{v}", workers, replicates=1, **sub)
    stage("sim/calibration_steady.toml", "sim/campaigns/steady", workers, replicates=1)
    stage("sim/validation_steady.toml", "sim/campaigns/validation", workers, replicates=1)
    stage("sim/calibration_steady.toml", "sim/campaigns/steady", workers)
    stage("sim/validation_steady.toml", "sim/campaigns/validation", workers)
    for v in VARIANTS:
        stage(f"sim/activity/{v}.toml", f"sim/campaigns/activity/{v}", workers)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
