"""Runs: checkpoints that resume bit for bit, atomic outputs, refusal to overwrite."""

import numpy as np
import pandas as pd
import pytest

from hitgeom.sim import SimParams, Simulation

P = SimParams(n=40, s0=5.5, sigma=1.0, steps=30, log_every=5, trajectory_every=10, checkpoint_every=10, seed=3)


def _final(run_dir):
    with np.load(run_dir / "checkpoint.npz") as d:
        return {k: d[k] for k in ("positions", "images", "polarity", "step")}


def test_killed_run_resumes_bit_for_bit(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    Simulation(P, a, progress=False).run()
    # b is "killed" at step 25: only the checkpoint of step 20 survives
    sim = Simulation(P, b, progress=False)
    sim.run(until=20)
    sim._rows.append({"junk": 1})  # work after the last checkpoint is lost with the process
    del sim
    Simulation(None, b, resume=True, progress=False).run()
    fa, fb = _final(a), _final(b)
    for k in fa:
        np.testing.assert_array_equal(fa[k], fb[k])
    la, lb = pd.read_csv(a / "log.csv"), pd.read_csv(b / "log.csv")
    cols = [c for c in la.columns if c != "wall_time_s"]
    pd.testing.assert_frame_equal(la[cols], lb[cols])
    import gsd.hoomd

    with gsd.hoomd.open(str(a / "trajectory.gsd")) as ta, gsd.hoomd.open(str(b / "trajectory.gsd")) as tb:
        assert len(ta) == len(tb) == 4  # steps 0, 10, 20, 30
        np.testing.assert_array_equal(ta[-1].particles.position, tb[-1].particles.position)
    assert (b / "summary.json").exists()


def test_resume_cuts_rows_written_after_the_checkpoint(tmp_path):
    """A kill between writing the log and writing the checkpoint leaves extra rows: cut."""
    d = tmp_path / "r"
    sim = Simulation(P, d, progress=False)
    sim.run(until=10)
    with open(d / "log.csv", "a") as fh:
        fh.write("15,0.15,1.0,1.0,5.5,0.1,0.0,15,0,0.1\n16,0.1")  # a stray row and half a line
    Simulation(None, d, resume=True, progress=False).run()
    log = pd.read_csv(d / "log.csv")
    assert log["step"].tolist() == [0, 5, 10, 15, 20, 25, 30]


def test_new_run_refuses_an_existing_run(tmp_path):
    Simulation(P, tmp_path, progress=False)
    with pytest.raises(ValueError, match="already holds a run"):
        Simulation(P, tmp_path, progress=False)


def test_resume_refuses_other_parameters(tmp_path):
    Simulation(P, tmp_path, progress=False)
    with pytest.raises(ValueError, match="other parameters.*sigma"):
        Simulation(P.replace(sigma=2.0), tmp_path, resume=True, progress=False)


def test_the_periodic_engine_runs_the_same_trajectory_and_may_take_over_on_resume(tmp_path):
    """engine = "periodic" gives the kinetic engine's run to rounding (the same tessellation
    after every step); a run may be resumed with the other engine (only the engine may differ),
    and its params.toml then names the engine it goes on with."""
    a, b = tmp_path / "a", tmp_path / "b"
    Simulation(P, a, progress=False).run()
    sim = Simulation(P.replace(engine="periodic"), b, progress=False)
    sim.run(until=20)
    assert sim.counters["full_rebuilds"] == 2  # the first build, and the reset at the checkpoint of step 10
    resumed = Simulation(P, b, resume=True, progress=False)
    assert resumed.params.engine == "kinetic" and "engine = \"kinetic\"" in (b / "params.toml").read_text()
    resumed.run()
    fa, fb = _final(a), _final(b)
    np.testing.assert_allclose(fb["positions"], fa["positions"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(fb["images"], fa["images"])
    with pytest.raises(ValueError, match="engine must be one of"):
        P.replace(engine="qhull")


def test_resume_needs_a_checkpoint(tmp_path):
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        Simulation(None, tmp_path, resume=True, progress=False)


def test_log_columns(tmp_path):
    sim = Simulation(P.replace(steps=10), tmp_path, progress=False)
    sim.run()
    log = sim.log()
    assert {"step", "energy", "mean_shape_index", "demixing", "msd", "retessellations",
            "wall_time_s"} <= set(log.columns)
    assert log["retessellations"].iloc[-1] == 10
    assert log["msd"].iloc[0] == 0.0


def test_resume_keeps_the_columns_of_a_log_begun_by_an_older_version(tmp_path):
    """A run started before a log column existed (``local_rebuilds``) resumes into a log that
    still parses: new rows follow the old header."""
    d = tmp_path / "r"
    Simulation(P, d, progress=False).run(until=10)
    old = pd.read_csv(d / "log.csv").drop(columns=["local_rebuilds"])
    old.to_csv(d / "log.csv", index=False)
    Simulation(None, d, resume=True, progress=False).run()
    log = pd.read_csv(d / "log.csv")
    assert "local_rebuilds" not in log.columns
    assert log["step"].tolist() == [0, 5, 10, 15, 20, 25, 30]
    assert log["retessellations"].notna().all()


def test_resume_survives_a_trajectory_cut_off_while_written(tmp_path):
    """A GSD file whose last bytes are cut off (a kill in the middle of an in-place append, as
    older versions wrote) no longer stops --resume: it is kept aside, with a warning, and the
    run finishes from its intact checkpoint with its state bit for bit."""
    import gsd.hoomd

    a, b = tmp_path / "a", tmp_path / "b"
    Simulation(P, a, progress=False).run()
    Simulation(P, b, progress=False).run(until=20)
    traj = b / "trajectory.gsd"
    raw = traj.read_bytes()
    traj.write_bytes(raw[: len(raw) - 40])
    with pytest.warns(UserWarning, match="corrupt"):
        Simulation(None, b, resume=True, progress=False).run()
    assert (b / "trajectory.corrupt.gsd").exists()
    fa, fb = _final(a), _final(b)
    for k in fa:
        np.testing.assert_array_equal(fa[k], fb[k])
    with gsd.hoomd.open(str(traj)) as t:
        assert len(t) == 2  # the frames written after the checkpoint: steps 20 and 30


def test_frames_are_appended_atomically(tmp_path, monkeypatch):
    """An append that fails half-way leaves the trajectory as it was."""
    import gsd.hoomd

    from hitgeom.sim import trajectory

    d = tmp_path / "r"
    Simulation(P, d, progress=False).run(until=10)
    before = (d / "trajectory.gsd").read_bytes()

    real_open = gsd.hoomd.open

    class Broken:
        def __init__(self, *a, **k):
            self.inner = real_open(*a, **k)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.inner.close()

        def append(self, frame):
            self.inner.append(frame)
            raise OSError("disk full")

    frame = trajectory.frame_of(Simulation(None, d, resume=True, progress=False).state)
    monkeypatch.setattr(gsd.hoomd, "open", Broken)
    with pytest.raises(OSError, match="disk full"):
        trajectory.append_frames(d / "trajectory.gsd", [frame])
    assert (d / "trajectory.gsd").read_bytes() == before
