#!/usr/bin/env bash
# A short run of the Voronoi model with tension, a resume, and a minimisation of its end state.
set -euo pipefail
cat > run.toml <<'TOML'
[simulation]
n = 64
s0 = 5.5
sigma = 1.0
steps = 40
log_every = 10
trajectory_every = 20
checkpoint_every = 20
TOML
hitgeom simulate run.toml -o run --no-progress
hitgeom simulate -o run --resume --no-progress      # already finished: nothing to do
# with tension, minima have cusps (the paper's code lost most such minimisations): a minimisation
# that does not converge says so, exits 1 and still writes its state
hitgeom minimize run -o relaxed --method fire --ftol 1e-6 --max-iter 200 --no-progress \
  || echo "not converged within 200 iterations; state kept in relaxed/"
head -3 run/log.csv
