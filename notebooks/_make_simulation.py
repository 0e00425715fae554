"""Writes notebooks/02_simulation.ipynb."""

import nbformat as nbf

cells = [
    nbf.v4.new_markdown_cell("""# Simulating a tissue with interfacial tension

A run of the paper's 3D Voronoi model from Python: a bilayer (two cell types split by z in a
periodic box) with heterotypic interfacial tension sigma, self-propelled dynamics with
fluctuations, a run directory with checkpoints, then the signatures of the final state, its
tessellation for ParaView and a synthetic segmentation of it.

`QUICK` (the test suite sets `HITGEOM_QUICK=1`) makes the run short."""),
    nbf.v4.new_code_cell("""import os, tempfile
QUICK = os.environ.get("HITGEOM_QUICK", "0") == "1"
STEPS = 300 if QUICK else 6000

import matplotlib.pyplot as plt
from hitgeom.sim import SimParams, Simulation
from hitgeom import measure
from hitgeom.geometry import tessellate

params = SimParams(n=216, s0=5.5, sigma=1.0, steps=STEPS, kinetic=True, log_every=50,
                   trajectory_every=STEPS // 4, checkpoint_every=STEPS // 4, seed=7)
run_dir = tempfile.mkdtemp(prefix="hitgeom-run-")
sim = Simulation(params, run_dir, progress=False)
state = sim.run()
log = sim.log()
log.tail()"""),
    nbf.v4.new_markdown_cell("The log: energy per cell relaxing from the Poisson start, the mean shape index, the demixing parameter, the mean square displacement. `trajectory.gsd` opens in OVITO; a killed run continues with `Simulation(None, run_dir, resume=True)` (or `hitgeom simulate -o RUN --resume`)."),
    nbf.v4.new_code_cell("""fig, ax = plt.subplots(1, 3, figsize=(12, 3.2))
ax[0].plot(log["time"], log["energy_per_cell"]); ax[0].set_xlabel("time"); ax[0].set_ylabel("energy per cell")
ax[1].plot(log["time"], log["mean_shape_index"]); ax[1].set_xlabel("time"); ax[1].set_ylabel("mean shape index")
ax[2].plot(log["time"], log["msd"]); ax[2].set_xlabel("time"); ax[2].set_ylabel("MSD")
fig.tight_layout()"""),
    nbf.v4.new_markdown_cell("## The signatures of the final state\n\nExact tessellation, then the same measurement a segmented stack gets."),
    nbf.v4.new_code_cell("""tess = tessellate(state.positions, state.box)
tissue = measure.Tissue.from_tessellation(tess, state.types)
sig = measure.summary(tissue, n_boot=200)
{k: round(v["value"], 3) for k, v in sig.items() if not k.startswith("_")}"""),
    nbf.v4.new_code_cell("""o = measure.orientation(tissue)
fig, ax = plt.subplots(figsize=(4, 3))
ax.hist(o["theta_deg"], bins=18, range=(0, 90), density=True)
ax.set_xlabel("long axis to the interface normal (deg)"); ax.set_ylabel("pdf")"""),
    nbf.v4.new_markdown_cell("## For viewers and for the label path\n\nThe tessellation as a VTU file of cell polygons (ParaView: colour by `type` or `shape_index`), and a rasterised label stack — the synthetic segmentation `hitgeom estimate` is validated on."),
    nbf.v4.new_code_cell("""from hitgeom.geometry.export import to_vtk
from hitgeom import data
vtu = to_vtk(tess, os.path.join(run_dir, "cells.vtu"), cell_data={"type": state.types})
labels, spacing = data.rasterize(state.positions, state.box, voxels_per_l0=8, z_factor=2)
print(vtu, labels.shape, spacing)"""),
]
nb = nbf.v4.new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}})
nbf.write(nb, "notebooks/02_simulation.ipynb")
