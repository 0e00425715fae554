"""Writes notebooks/01_quickstart.ipynb (run it, then execute the notebook to fill its outputs)."""

import nbformat as nbf

cells = [
    nbf.v4.new_markdown_cell("""# hitgeom quick start: the tension of a segmented stack

This notebook measures the geometric signatures of heterotypic interfacial tension (HIT) on a
segmented 3D label stack and estimates the tension sigma with its uncertainty, using the
calibration table shipped with hitgeom.

The stack is the bundled example: a simulated bilayer of the 3D Voronoi model at **sigma = 0.8,
s0 = 5.55** (neither on the calibration grid), rasterised at 12 voxels per cell length with z
spacing 2x — a synthetic segmentation whose true answer we know. Replace the two paths by your own
stack and its `label,type` CSV.

`QUICK = True` (or the environment variable `HITGEOM_QUICK=1`, which the test suite sets) uses
fewer bootstrap resamples."""),
    nbf.v4.new_code_cell("""import os
QUICK = os.environ.get("HITGEOM_QUICK", "0") == "1"
N_BOOT = 200 if QUICK else 1000

import matplotlib.pyplot as plt
from hitgeom import data, measure, estimate
from hitgeom.measure.io import read_labels

stack, types_csv = data.path("example_stack.ome.tif"), data.path("example_types.csv")
labels, spacing = read_labels(stack)
print(labels.shape, labels.dtype, "spacing (z, y, x):", spacing)"""),
    nbf.v4.new_markdown_cell("## Measure\n\nA `Tissue` from the label volume: cells and facets with their geometry (cells touching the image border are flagged and left out of every statistic)."),
    nbf.v4.new_code_cell("""tissue = measure.from_labels(labels, spacing, types=str(types_csv), progress=False)
sig = measure.summary(tissue, n_boot=N_BOOT)
print(sig["_meta"]["n_interface_cells"], "interface cells,", sig["_meta"]["n_bulk_cells"], "bulk cells")
{k: round(v["value"], 3) for k, v in sig.items() if not k.startswith("_")}"""),
    nbf.v4.new_markdown_cell("Per-cell tables: the long-axis angle to the local interface normal, the registry of interface pairs, the heterotypic facet areas."),
    nbf.v4.new_code_cell("""normals = measure.interface_normals(tissue)
o = measure.orientation(tissue, normals=normals)
r = measure.registry(tissue, normals=normals)
f = measure.heterotypic_facets(tissue)
fig, ax = plt.subplots(1, 3, figsize=(12, 3.2))
ax[0].hist(o["theta_deg"], bins=18, range=(0, 90)); ax[0].set_xlabel("long axis to normal (deg)")
ax[1].hist(r["registry"], bins=20); ax[1].set_xlabel("registry R")
ax[2].hist(f["area_l0"], bins=30); ax[2].set_xlabel("heterotypic facet area (l0^2)")
fig.tight_layout()"""),
    nbf.v4.new_markdown_cell("## Estimate\n\nThe posterior of (s0, sigma) from the eight signatures, their joint bootstrap covariance, the calibration spread rescaled to this tissue's number of interface cells and the voxelisation error of a label stack (`docs/estimate.md`)."),
    nbf.v4.new_code_cell("""from hitgeom.estimate.systematics import label_systematics

result = estimate.estimate(tissue, n_boot=N_BOOT, systematics=label_systematics(spacing))
print(result.statement)
print("s0:", round(result.s0["map"], 3), result.s0["ci95"])
for w in result.warnings:
    print("warning:", w)
result.table()"""),
    nbf.v4.new_code_cell("""fig = result.figure(title="bundled example (true sigma = 0.8, s0 = 5.55)")"""),
    nbf.v4.new_markdown_cell("The same from the shell: `hitgeom estimate --example` (or `hitgeom estimate STACK --types TYPES.csv -o OUT/`) writes `estimate.json`, `signatures.csv` and `estimate.png`."),
]
nb = nbf.v4.new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}})
nbf.write(nb, "notebooks/01_quickstart.ipynb")
