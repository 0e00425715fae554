#!/usr/bin/env bash
# A (tiny) calibration campaign on a local Dask cluster, interrupted and resumed, then used.
set -euo pipefail
cat > campaign.toml <<'TOML'
[campaign]
name = "walkthrough"
seed = 1
replicates = 1
s0 = [5.5, 5.7]
sigma = [0.0, 0.5, 2.0]
[protocol]
equilibrate_steps = 40
snapshots = 3
snapshot_every = 20
[simulation]
n = 216
kinetic = true
TOML
hitgeom calibrate campaign.toml -o table --dry-run | head -5
hitgeom calibrate campaign.toml -o table --workers 2 --no-progress
rm table/runs/s0-5.500_sigma-0.5000_r0.json             # lose a result: only that run is redone
hitgeom calibrate campaign.toml -o table --workers 1 --no-progress
head -3 table/aggregate.csv | cut -c1-120
# a simulated snapshot (or a rasterised one: hitgeom rasterize) estimated against this table: one
# of the sigma = 2 runs, the table's top, reads "at or above the calibrated range: sigma > ..."
hitgeom estimate table/work/s0-5.700_sigma-2.0000_r0/snapshot_2.npz --calibration table -o est --no-figure
