#!/usr/bin/env bash
# hitgeom measure on the bundled PlantSeg ovule (HDF5; the spacing is read from the file). The
# stack has no type annotation, so this walkthrough splits the cells into two types by a plane.
set -euo pipefail
stack=$(python -c "from hitgeom import data; print(data.path('plantseg_sample_ovule.h5'))")
python - "$stack" <<'PY'
import sys
import h5py
import numpy as np
import pandas as pd

with h5py.File(sys.argv[1]) as f:
    lab = f["label"][:]
z, y, x = np.nonzero(lab)
cx = pd.Series(x).groupby(lab[z, y, x]).mean()
pd.DataFrame({"label": cx.index, "type": np.where(cx < cx.median(), "inner", "outer")}).to_csv("types.csv", index=False)
PY
hitgeom measure "$stack" --types types.csv -o ovule --n-boot 100 --no-progress
ls ovule
head -3 ovule/cells.csv
