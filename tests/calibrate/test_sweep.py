"""Calibration runs and sweeps: measured snapshots, bit-for-bit resume, no recomputation,
tidy tables with provenance."""

import json

import numpy as np
import pandas as pd
import pytest

from hitgeom.calibrate import CalibrationTable, Campaign, calibrate, measure_state, pending_runs, run_calibration
from hitgeom.calibrate.runner import state_name
from hitgeom.calibrate.table import TABLE_FORMAT
from hitgeom.geometry import tessellate
from hitgeom.measure import Tissue, summary
from hitgeom.sim import Simulation

TINY = {"campaign": {"name": "tiny", "seed": 3, "replicates": 2, "s0": [5.5, 5.7], "sigma": [0.0, 1.0]},
        "protocol": {"equilibrate_steps": 20, "snapshots": 3, "snapshot_every": 10},
        "simulation": {"n": 48, "kinetic": True}}


def test_measure_state_is_the_summary_of_the_exact_tissue():
    from hitgeom.sim import SimParams, initial_state

    p = SimParams(n=64, sigma=1.0)
    start = initial_state(p, seed=1)
    pts, types, box = start.positions, start.types, start.box
    row = measure_state(pts, types, box)
    ref = summary(Tissue.from_tessellation(tessellate(pts, box), types), n_boot=0)
    for k in ("s_boundary", "nematic_order", "registry", "delta_z", "facet_fraction_below_min"):
        assert row[k] == pytest.approx(ref[k]["value"], rel=1e-12)
    assert row["n_interface_cells"] == ref["_meta"]["n_interface_cells"] > 0


def test_an_interrupted_run_resumes_to_the_same_result(tmp_path):
    spec = Campaign.from_dict(TINY).runs()[1]
    whole = run_calibration(spec, tmp_path / "a")
    # the same run killed after its first snapshot and a partial step: resume from the checkpoint
    part = tmp_path / "b"
    work = part / "work" / spec.run_id
    sim = Simulation(spec.params, work / "sim", progress=False)
    sim.run(until=spec.snapshot_steps[0])
    row = {"snapshot": 0, "step": spec.snapshot_steps[0], "time": spec.snapshot_steps[0] * spec.params.dt,
           **measure_state(sim.state.positions, sim.state.types, sim.state.box)}
    (work / "snapshots.json").write_text(json.dumps([row]))
    # killed after the next checkpoint, before its snapshot was measured
    sim.run(until=spec.snapshot_steps[1])
    resumed = run_calibration(spec, part)
    assert [r["step"] for r in resumed["snapshots"]] == spec.snapshot_steps
    for a, b in zip(whole["snapshots"], resumed["snapshots"]):
        assert json.dumps(a) == json.dumps(b)  # bit for bit (NaN included)
    # a finished run is returned, not recomputed
    stamp = (part / "runs" / f"{spec.run_id}.json").stat().st_mtime_ns
    assert json.dumps(run_calibration(spec, part)) == json.dumps(resumed)
    assert (part / "runs" / f"{spec.run_id}.json").stat().st_mtime_ns == stamp
    assert not (work / "sim").exists() and (work / state_name(2)).exists()


@pytest.mark.slow  # over 8 s: the full suite runs it
def test_sweep_on_dask_resumes_without_recomputing_and_writes_tidy_tables(tmp_path):
    camp = Campaign.from_dict(TINY)
    out = tmp_path / "table"
    table = calibrate(camp, out, n_workers=2, progress=False)
    assert pending_runs(camp, out) == []
    assert len(table.snapshots) == 8 * 3 and len(table.runs) == 8 and len(table.aggregate) == 4
    agg = table.aggregate.set_index(["s0", "sigma"])
    assert (agg["n_runs"] == 2).all() and (agg["n_snapshots"] == 6).all()
    # the aggregate is the mean and spread of the snapshot rows
    g = table.snapshots[(table.snapshots.s0 == 5.5) & (table.snapshots.sigma == 1.0)]["registry"]
    assert agg.loc[(5.5, 1.0), "registry_mean"] == pytest.approx(g.mean())
    assert agg.loc[(5.5, 1.0), "registry_std"] == pytest.approx(g.std(ddof=1))
    assert agg.loc[(5.5, 1.0), "registry_sem"] >= g.std(ddof=1) / np.sqrt(len(g)) - 1e-15
    # provenance
    assert table.meta["format"] == TABLE_FORMAT and table.meta["campaign"]["campaign"]["name"] == "tiny"
    assert {"hitgeom", "git_commit", "seed", "steps", "n", "wall_time_s", "params"} <= set(table.runs.columns)
    assert json.loads(table.runs["params"][0])["n"] == 48
    # lose one result: only that run is computed again
    gone = out / "runs" / f"{camp.runs()[5].run_id}.json"
    gone.unlink()
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    again = calibrate(camp, out, n_workers=1, progress=False)
    assert gone.exists()
    assert all(p.stat().st_mtime_ns == stamps[p.name] for p in (out / "runs").iterdir() if p.name in stamps)
    pd.testing.assert_frame_equal(again.snapshots, table.snapshots)
    loaded = CalibrationTable.load(out, require=["registry"])
    pd.testing.assert_frame_equal(loaded.aggregate, table.aggregate, check_exact=False, rtol=1e-9, check_dtype=False)
    from hitgeom.calibrate.figure import calibration_figure

    fig = calibration_figure(table, out / "curves.png")
    assert (out / "curves.png").exists()
    _check_calibration_figure(fig, table)
    # another protocol may not be mixed into the same directory; another engine may
    other = Campaign.from_dict({**TINY, "protocol": {**TINY["protocol"], "snapshots": 4}})
    with pytest.raises(ValueError, match="another \\[protocol\\]"):
        calibrate(other, out, progress=False)
    engine = Campaign.from_dict({**TINY, "simulation": {**TINY.get("simulation", {}), "engine": "periodic"}})
    pd.testing.assert_frame_equal(calibrate(engine, out, n_workers=1, progress=False).snapshots, table.snapshots)
    model = Campaign.from_dict({**TINY, "simulation": {**TINY.get("simulation", {}), "dt": 0.005}})
    with pytest.raises(ValueError, match="another \\[simulation\\]"):
        calibrate(model, out, progress=False)


def _check_calibration_figure(fig, table):
    """One panel per signature, one error-bar line per s0 through the grid-point means."""
    from hitgeom.measure.bootstrap import ESTIMATE_SIGNATURES

    names = [k for k in ESTIMATE_SIGNATURES + ("demixing",) if f"{k}_mean" in table.aggregate.columns]
    panels = [ax for ax in fig.axes if ax.axison]
    assert [ax.get_title() for ax in panels] == names
    agg = table.aggregate.sort_values(["s0", "sigma"])
    for ax, k in zip(panels, names):
        assert ax.get_xscale() == "log" and ax.get_xlabel() == "sigma + 0.01"
        assert [c.get_label() for c in ax.containers] == [f"s0 = {s0:g}" for s0 in (5.5, 5.7)]
        for c, s0 in zip(ax.containers, (5.5, 5.7)):
            g = agg[agg["s0"] == s0]
            np.testing.assert_allclose(np.asarray(c.lines[0].get_xdata(), float), g["sigma"] + 0.01)
            np.testing.assert_allclose(np.asarray(c.lines[0].get_ydata(), float), g[f"{k}_mean"])
    assert fig.get_suptitle().startswith(f"calibration: {len(table.runs)} runs, N = [48]")


def test_tables_of_another_format_or_without_a_signature_are_refused(tmp_path):
    camp = Campaign.from_dict({**TINY, "campaign": {**TINY["campaign"], "replicates": 1, "sigma": [1.0]}})
    out = tmp_path / "t"
    calibrate(camp, out, n_workers=1, progress=False)
    with pytest.raises(ValueError, match="lacks the signature"):
        CalibrationTable.load(out, require=["no_such_signature"])
    meta = json.loads((out / "calibration.json").read_text())
    (out / "calibration.json").write_text(json.dumps({**meta, "format": 0}))
    with pytest.raises(ValueError, match="format 0"):
        CalibrationTable.load(out)
    (out / "calibration.json").write_text(json.dumps({**meta, "created_with": {**meta["created_with"], "hitgeom": "0.0.9"}}))
    with pytest.raises(ValueError, match="made by hitgeom 0.0.9"):
        CalibrationTable.load(out)
    with pytest.raises(ValueError, match="not a calibration table"):
        CalibrationTable.load(tmp_path)


def test_a_failing_run_does_not_stop_the_others(tmp_path, monkeypatch):
    """A run that raises is reported after the others finished; the table holds the rest and a
    rerun retries only the failed one."""
    import hitgeom.calibrate.sweep as sweep

    camp = Campaign.from_dict({**TINY, "campaign": {**TINY["campaign"], "replicates": 1}})
    bad = camp.runs()[2].run_id
    real = sweep.run_calibration

    def flaky(spec, outdir, **kw):
        if spec.run_id == bad:
            raise FloatingPointError("simulated failure")
        return real(spec, outdir, **kw)

    monkeypatch.setattr(sweep, "run_calibration", flaky)
    out = tmp_path / "t"
    with pytest.raises(ValueError, match=r"1 run\(s\) failed .* FloatingPointError: simulated failure"):
        calibrate(camp, out, scheduler=None, n_workers=1, progress=False)
    assert len(CalibrationTable.load(out).runs) == 3
    assert [s.run_id for s in pending_runs(camp, out)] == [bad]
    monkeypatch.setattr(sweep, "run_calibration", real)
    assert len(calibrate(camp, out, n_workers=1, progress=False).runs) == 4
