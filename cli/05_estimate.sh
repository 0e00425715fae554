#!/usr/bin/env bash
# The main job: the tension of a segmented stack, with its interval, from the shipped calibration.
set -euo pipefail
# 1. the bundled example: a simulated bilayer at sigma = 0.8, s0 = 5.55, rasterised into a
#    label OME-TIFF (12 voxels per cell length, z spacing 2x) with a types CSV
hitgeom estimate --example -o example-estimate --no-progress
python -c "import json; d = json.load(open('example-estimate/estimate.json')); print('sigma.map', d['sigma']['map'], 'ci95', d['sigma']['ci95'], 's0.map', d['s0']['map'])"
# 2. the same on your own stack: labels + a label,type CSV (spacing read from the file, or --spacing DZ DY DX)
#    hitgeom estimate stack.tif --types types.csv -o my-estimate
# 3. a known s0 narrows the answer; --json prints the record for scripts
hitgeom estimate --example --s0 5.55 --json --no-figure -o example-s0 --no-progress > example-s0.json
python -c "import json; d = json.load(open('example-s0.json')); print(d['statement'])"
