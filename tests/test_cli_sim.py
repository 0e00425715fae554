"""hitgeom simulate / minimize from the command line: outputs, resume, clean errors."""

import json

import numpy as np
import pandas as pd

from hitgeom.cli import main


def _config(tmp_path, **kw):
    d = dict(n=32, s0=5.5, sigma=1.0, steps=20, log_every=5, trajectory_every=10, checkpoint_every=10, seed=2)
    d.update(kw)
    lines = ["[simulation]"] + [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in d.items()]
    f = tmp_path / "run.toml"
    f.write_text("\n".join(lines) + "\n")
    return f


def test_simulate_writes_a_run(tmp_path, capsys):
    cfg = _config(tmp_path)
    out = tmp_path / "run"
    assert main(["simulate", str(cfg), "-o", str(out), "--no-progress"]) == 0
    assert {"params.toml", "checkpoint.npz", "log.csv", "trajectory.gsd", "summary.json"} <= {p.name for p in out.iterdir()}
    log = pd.read_csv(out / "log.csv")
    assert log["step"].tolist() == [0, 5, 10, 15, 20]
    report = json.loads(capsys.readouterr().out)
    assert report["step"] == 20


def test_simulate_twice_into_one_directory_is_refused(tmp_path, capsys):
    cfg = _config(tmp_path)
    out = tmp_path / "run"
    assert main(["simulate", str(cfg), "-o", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["simulate", str(cfg), "-o", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "already holds a run" in err and "Traceback" not in err


def test_resume_finishes_a_partial_run(tmp_path):
    cfg = _config(tmp_path)
    full = tmp_path / "full"
    assert main(["simulate", str(cfg), "-o", str(full), "--no-progress"]) == 0
    from hitgeom.sim import SimParams, Simulation

    p = SimParams.from_toml(cfg)
    cut = tmp_path / "cut"
    Simulation(p, cut, progress=False).run(until=10)
    assert main(["simulate", "-o", str(cut), "--resume", "--no-progress"]) == 0
    a = np.load(full / "checkpoint.npz")["positions"]
    b = np.load(cut / "checkpoint.npz")["positions"]
    np.testing.assert_array_equal(a, b)


def test_bad_config_is_a_one_line_error(tmp_path, capsys):
    cfg = _config(tmp_path, sigma=-1.0)
    assert main(["simulate", str(cfg), "-o", str(tmp_path / "x"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "sigma must be >= 0" in err and len(err.splitlines()) == 1
    assert main(["simulate", str(tmp_path / "missing.toml"), "-o", str(tmp_path / "y")]) == 2


def test_minimize_command(tmp_path, capsys):
    cfg = _config(tmp_path, s0=5.8, sigma=0.0, initial="random")
    out = tmp_path / "min"
    rc = main(["minimize", str(cfg), "-o", str(out), "--method", "lbfgs", "--ftol", "1e-8", "--no-progress"])
    assert rc == 0
    res = json.loads((out / "result.json").read_text())
    assert res["converged"] and res["max_force"] <= 1e-8
    assert (out / "minimized.npz").exists() and (out / "minimized.gsd").exists()


def test_minimize_at_fixed_topology_and_by_steepest_descent(tmp_path, capsys):
    """A fluid (s0 = 5.8) relaxes to zero energy: at fixed topology the rounds are reported, and
    a steepest-descent step that is too large for the tolerance stops at --max-iter (exit 1)."""
    cfg = _config(tmp_path, s0=5.8, sigma=0.0, initial="random")
    out = tmp_path / "fixed"
    assert main(["minimize", str(cfg), "-o", str(out), "--method", "fixed-topology", "--ftol", "1e-8",
                 "--no-progress"]) == 0
    res = json.loads((out / "result.json").read_text())
    assert res["converged"] and res["rounds"] and res["rounds"][-1]["violations"] == 0
    assert main(["minimize", str(cfg), "-o", str(tmp_path / "sd"), "--method", "steepest", "--max-iter", "20",
                 "--no-progress"]) == 1
    res = json.loads((tmp_path / "sd" / "result.json").read_text())
    assert res["n_evaluations"] == 21 and res["message"] == "reached max_iter = 20"
    assert main(["minimize", str(cfg), "-o", str(tmp_path / "bad"), "--method", "steepest", "--dt", "0"]) == 2
    assert "--dt must be positive" in capsys.readouterr().err


def test_impossible_lattice_leaves_nothing(tmp_path, capsys):
    cfg = _config(tmp_path, n=100, initial="bcc")
    out = tmp_path / "run"
    assert main(["simulate", str(cfg), "-o", str(out), "--no-progress"]) == 2
    assert "2 m^3" in capsys.readouterr().err
    assert not out.exists()
