"""One calibration run: a bilayer simulation measured over a steady-state window of snapshots.

The run is measured at every snapshot of its protocol; its last ``snapshots`` snapshots are its
window. When the protocol allows extensions, the window is tested for drift
(:mod:`~hitgeom.calibrate.stationarity`) and a run that still drifts goes on, its window moving
with it, until it settles or reaches ``max_steps``; the result says whether it settled, which
signatures drifted and each signature's trend test.

The run lives in ``TABLE_DIR/work/RUN_ID/`` (a :class:`~hitgeom.sim.Simulation` directory plus
``snapshots.json``, the snapshots measured so far) while it runs, and ends as one file,
``TABLE_DIR/runs/RUN_ID.json`` (the run's provenance and one row per snapshot), written
atomically. A run killed at any moment resumes from its last checkpoint without recomputing a
measured snapshot; a finished run is never recomputed.
"""

from __future__ import annotations

import json
import platform
import shutil
import time
from pathlib import Path

import numpy as np

from .._atomic import write_text_atomic
from ..signatures_registry import CALIBRATION_SIGNATURES, ESTIMATE_SIGNATURES
from .campaign import RunSpec
from .provenance import provenance
from .stationarity import window_drift

#: scalar signatures stored for every snapshot (keys of :func:`hitgeom.measure.summary`; the
#: ``calibrated`` entries of :data:`hitgeom.signatures_registry.SIGNATURES`, in table order)
SIGNATURES = CALIBRATION_SIGNATURES


def measure_state(positions, types, box) -> dict:
    """The scalar signatures of an exact periodic tissue (no bootstrap), plus its counts."""
    from .. import measure
    from ..geometry import tessellate

    tess = tessellate(positions, box)
    tissue = measure.Tissue.from_tessellation(tess, types)
    summ = measure.summary(tissue, n_boot=0)
    row = {k: summ[k]["value"] for k in SIGNATURES}
    meta = summ["_meta"]
    row.update({"n_cells": meta["n_cells"], "n_interface_cells": meta["n_interface_cells"],
                "n_bulk_cells": meta["n_bulk_cells"], "n_heterotypic_facets": summ["facet_fraction_below_min"]["n"],
                "mean_shape_index": float(np.mean(tess.shape_indices))})
    return row


def state_name(k: int) -> str:
    """File name of a run's stored state of snapshot ``k``."""
    return f"snapshot_{k}.npz"


def stored_states(work_dir) -> list[Path]:
    """The stored states of a run (``work/RUN_ID/snapshot_K.npz``) in time order (by K, not by
    name: ``snapshot_10`` comes after ``snapshot_9``)."""
    return sorted(Path(work_dir).glob("snapshot_*.npz"), key=lambda p: int(p.stem.split("_")[1]))


def _keep_states(work: Path, window: list[dict], keep: int | None) -> None:
    """Keep the states of ``keep`` snapshots spread evenly over the window (all when None)."""
    chosen = {r["snapshot"] for r in window}
    if keep is not None and keep < len(window):
        idx = np.unique(np.round(np.linspace(0, len(window) - 1, keep)).astype(int))
        chosen = {window[i]["snapshot"] for i in idx}
    for f in work.glob("snapshot_*.npz"):
        if int(f.stem.split("_")[1]) not in chosen:
            f.unlink()


def result_path(outdir, spec: RunSpec) -> Path:
    return Path(outdir) / "runs" / f"{spec.run_id}.json"


def run_calibration(spec: RunSpec, outdir, *, keep_work: bool = False, single_thread: bool = True) -> dict:
    """Simulate and measure one run of a campaign; returns its result (also written to
    ``outdir/runs/RUN_ID.json``). Resumes a run interrupted earlier; returns the stored result
    of a finished one without recomputing it.

    Parameters
    ----------
    spec : RunSpec
    outdir : path
        The table directory.
    keep_work : bool
        Keep the simulation directory (log, final checkpoint) after the run; by default only
        the measured states are kept, as ``work/RUN_ID/snapshot_K.npz`` (positions, types,
        box, step: what :mod:`hitgeom.estimate` validation and ``hitgeom rasterize`` read;
        ``keep_states`` of them over the final window; :func:`stored_states` lists them in
        time order).
    single_thread : bool
        Limit numba to one thread (one run per core is how a sweep uses a machine).
    """
    from ..sim import Simulation, save_state

    outdir = Path(outdir)
    done = result_path(outdir, spec)
    if done.exists():
        return json.loads(done.read_text())
    if single_thread:
        try:
            import numba

            numba.set_num_threads(1)
        except Exception:  # pragma: no cover - numba without threading layer
            pass
    prov = provenance()  # the code this run starts with
    work = outdir / "work" / spec.run_id
    part = work / "snapshots.json"
    sim_dir = work / "sim"
    if (sim_dir / "checkpoint.npz").exists():
        sim = Simulation(spec.params, sim_dir, resume=True, progress=False)
    else:
        sim = Simulation(spec.params, sim_dir, progress=False)
    rows = json.loads(part.read_text()) if part.exists() else []
    targets = list(spec.snapshot_steps)
    while True:
        measured = {r["step"] for r in rows}
        for target in targets:
            if target in measured:
                continue
            state = sim.run(until=target)
            if state.step != target:  # pragma: no cover - run() always reaches a reachable target
                raise RuntimeError(f"{spec.run_id}: simulation stopped at step {state.step}, not {target}")
            k = (target - spec.equilibrate_steps) // spec.snapshot_every - 1
            row = {"snapshot": k, "step": target, "time": target * spec.params.dt,
                   **measure_state(state.positions, state.types, state.box)}
            save_state(work / state_name(k), state, configuration_only=True, compressed=True, step=state.step)
            rows.append(row)
            write_text_atomic(part, json.dumps(rows))
        rows.sort(key=lambda r: r["step"])
        window = rows[-spec.snapshots:]
        test = window_drift(window, SIGNATURES, decisive=ESTIMATE_SIGNATURES) if spec.extend_snapshots else None
        more = spec.extension(len(rows)) if test is not None and not test["settled"] else []
        if not more:
            break
        targets = more
    in_window = {r["step"] for r in window}
    for r in rows:
        r["in_window"] = r["step"] in in_window
    _keep_states(work, window, spec.keep_states)
    state = sim.state
    log = sim.log()
    result = {
        "run_id": spec.run_id, "s0": spec.s0, "sigma": spec.sigma, "replicate": spec.replicate,
        "seed": spec.params.seed, "n": spec.params.n, "steps": int(state.step),
        "equilibrate_steps": spec.equilibrate_steps, "snapshot_every": spec.snapshot_every,
        "params": spec.params.to_dict(), "wall_time_s": float(sim.counters["wall_time_s"]),
        "full_rebuilds": int(sim.counters.get("full_rebuilds", 0)),
        "final_energy_per_cell": float(log["energy_per_cell"].iloc[-1]) if len(log) else float("nan"),
        "host": platform.node(), "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "provenance": prov, "snapshots": rows,
        "window": [int(window[0]["step"]), int(window[-1]["step"])],
        "settled": True if test is None else bool(test["settled"]),
        "drifting": [] if test is None else test["drifting"],
        "stationarity": None if test is None else test["tests"],
    }
    done.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(done, json.dumps(result, indent=1))
    if not keep_work:
        shutil.rmtree(sim_dir, ignore_errors=True)
        part.unlink(missing_ok=True)
    return result
