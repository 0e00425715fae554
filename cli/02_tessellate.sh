#!/usr/bin/env bash
# The exact periodic Voronoi core: a BCC lattice's cells are truncated octahedra, s = 5.3147.
set -euo pipefail
python - <<'PY'
from hitgeom import data
from hitgeom.geometry import tessellate

t = tessellate(*data.bcc(3))
print(t)
print(f"shape index {t.shape_indices.mean():.4f}, volumes sum to {t.volumes.sum():.6f}")
PY
