#!/usr/bin/env bash
# hitgeom paper: recompute the paper's results, each into its own folder of CSV tables and PNG
# figures (drop --quick for the full versions; docs/paper-comparison.md has the numbers).
set -euo pipefail
hitgeom paper prisms -o paper/prisms --quick          # 6 / 8 new facets of a pushed hexagonal prism
cat paper/prisms/prism_counts.csv
hitgeom paper nine-cell -o paper/nine-cell            # the SM's 2D cusp coefficient gamma0 (sqrt 2 - 1)
hitgeom paper bcc -o paper/bcc --quick --no-progress  # BCC toy: ground-state registry versus sigma
cat paper/bcc/bcc_sigma_c.csv
hitgeom paper restoring --sweep -o paper/restoring-sweep --quick --no-progress  # resumable: rerun to continue
cat paper/restoring-sweep/restoring_sweep_summary.csv
hitgeom paper sorting -o paper/sorting --quick --no-progress   # DP(t) from a mixed start; rerun resumes
cat paper/sorting/sorting_summary.csv
hitgeom paper dp-max -o paper/dp-max --quick --no-progress
cat paper/dp-max/dp_max_fit.csv
hitgeom paper bilayer -o paper/bilayer --quick --no-progress   # figures 2, 3, 6 from the calibration sweep
ls paper/bilayer
