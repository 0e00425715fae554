"""hitgeom estimate / calibrate / rasterize from the command line: outputs and clean errors."""

import json

import numpy as np
import pandas as pd
import pytest

from hitgeom.cli import main

CAMPAIGN = """
[campaign]
name = "cli"
seed = 5
replicates = 1
s0 = [5.5, 5.7]
sigma = [0.0, 0.3, 2.0]
[protocol]
equilibrate_steps = 40
snapshots = 3
snapshot_every = 20
[simulation]
n = 216
kinetic = true
"""


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    d = tmp_path_factory.mktemp("cal")
    (d / "c.toml").write_text(CAMPAIGN)
    assert main(["calibrate", str(d / "c.toml"), "-o", str(d / "table"), "--workers", "1", "--no-progress"]) == 0
    return d / "table"


def test_calibrate_dry_run_lists_pending_runs(table, capsys):
    assert main(["calibrate", str(table.parent / "c.toml"), "-o", str(table), "--dry-run"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["runs"] == 6 and out["pending"] == 0


def test_estimate_a_simulated_tissue_writes_json_and_figure(table, tmp_path, capsys, saved_figures):
    snap = table / "work" / "s0-5.500_sigma-2.0000_r0" / "snapshot_2.npz"
    out = tmp_path / "est"
    assert main(["estimate", str(snap), "--calibration", str(table), "-o", str(out), "--n-boot", "200"]) == 0
    printed = capsys.readouterr().out
    assert "sigma" in printed and "interface cells" in printed
    rec = json.loads((out / "estimate.json").read_text())
    assert {"map", "median", "ci68", "ci95", "below_detection"} <= set(rec["sigma"])
    assert rec["input"]["kind"] == "tessellation"
    assert rec["sigma"]["ci95"][0] <= rec["sigma"]["median"] <= rec["sigma"]["ci95"][1]
    assert (out / "estimate.png").exists() and (out / "signatures.csv").exists()
    # the figure: each combined signature's panel shows its measured value, the last the posterior
    fig = saved_figures["estimate.png"]
    sig = pd.read_csv(out / "signatures.csv").set_index("signature")
    panels = [ax for ax in fig.axes if ax.axison]
    assert [ax.get_title() for ax in panels[:-1]] == list(rec["signatures"])
    for ax in panels[:-1]:
        measured = [ln for ln in ax.get_lines() if ln.get_label() == "measured (bootstrap sd)"]
        assert len(measured) == 1 and ax.get_xscale() == "log"
        np.testing.assert_allclose(measured[0].get_ydata(), sig.loc[ax.get_title(), "value"])
    post = panels[-1]
    assert post.get_ylabel() == "posterior density in log10" and post.get_xlabel() == "sigma + 0.01"
    (line,) = post.get_lines()
    u = np.log10(np.asarray(line.get_xdata(), float))  # a density in u = log10(sigma + 0.01)
    y = np.asarray(line.get_ydata(), float)
    assert np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(u)) == pytest.approx(1.0, abs=0.02)
    assert fig.get_suptitle() == snap.name
    # --json prints the same record
    assert main(["estimate", str(snap), "--calibration", str(table), "-o", str(out), "--json", "--no-figure",
                 "--n-boot", "200", "--overwrite"]) == 0
    assert json.loads(capsys.readouterr().out)["sigma"] == rec["sigma"]


@pytest.mark.slow  # over 8 s: the full suite runs it
def test_rasterize_then_estimate_the_label_stack(table, tmp_path, capsys):
    snap = table / "work" / "s0-5.700_sigma-2.0000_r0" / "snapshot_2.npz"
    stack = tmp_path / "stack.ome.tif"
    assert main(["rasterize", str(snap), "-o", str(stack), "--voxels-per-l0", "8", "--z-factor", "2",
                 "--shift", "0", "0", "0.25", "--l0-um", "7.3"]) == 0
    capsys.readouterr()
    types = tmp_path / "stack_types.csv"
    assert types.exists()
    out = tmp_path / "est"
    code = main(["estimate", str(stack), "--types", str(types), "--calibration", str(table), "-o", str(out),
                 "--n-boot", "200", "--no-progress", "--no-figure"])
    assert code == 0
    rec = json.loads((out / "estimate.json").read_text())
    assert rec["input"]["kind"] == "labels"
    np.testing.assert_allclose(rec["input"]["spacing_zyx"], np.array([0.25, 0.125, 0.125]) * 7.3, rtol=1e-12)
    assert rec["input"]["unit"] == "um" and abs(rec["input"]["l0"] / 7.3 - 1) < 0.05
    # the stack is a finite field of view: no label wraps around, so quality control flags none
    assert rec["quality"]["counts"]["pieces"] == 0
    # an existing stack is not overwritten silently
    assert main(["rasterize", str(snap), "-o", str(stack)]) == 2
    assert "exists" in capsys.readouterr().err


@pytest.mark.parametrize("args,message", [
    (["estimate"], "give a STACK"),
    (["estimate", "nope.tif", "--types", "t.csv"], "no such file"),
    (["estimate", "--example", "x.tif"], "either a STACK or --example"),
    (["calibrate", "missing.toml", "-o", "x"], "no such campaign file"),
    (["rasterize", "missing.npz", "-o", "x.tif"], "no such file"),
])
def test_bad_input_gives_one_line_and_exit_code_2(args, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_a_table_of_another_format_or_too_few_interface_cells_exit_2(table, tmp_path, capsys):
    import shutil

    bad = tmp_path / "old"
    shutil.copytree(table, bad, ignore=shutil.ignore_patterns("work"))
    meta = json.loads((bad / "calibration.json").read_text())
    (bad / "calibration.json").write_text(json.dumps({**meta, "format": 99}))
    snap = table / "work" / "s0-5.500_sigma-2.0000_r0" / "snapshot_2.npz"
    assert main(["estimate", str(snap), "--calibration", str(bad), "-o", str(tmp_path / "e")]) == 2
    assert "format 99" in capsys.readouterr().err
    # a bilayer of 32 cells has fewer interface cells than an estimate needs
    from hitgeom.sim import SimParams, initial_state

    start = initial_state(SimParams(n=16), seed=0)
    pts, types, box = start.positions, start.types, start.box
    np.savez(tmp_path / "small.npz", positions=pts, types=types, box=box)
    assert main(["estimate", str(tmp_path / "small.npz"), "--calibration", str(table), "-o", str(tmp_path / "e")]) == 2
    assert "interface cells" in capsys.readouterr().err
    # ... and the answer is recorded: verdict too_few_cells, no sigma, the cells counted
    rec = json.loads((tmp_path / "e" / "estimate.json").read_text())
    assert rec["verdict"] == "too_few_cells" and rec["sigma"] is None
    assert rec["n_interface_cells"] < rec["needed_interface_cells"] == 20
    assert rec["input"]["stack"].endswith("small.npz") and rec["schema"] == "hitgeom.estimate/1"


def test_export_a_snapshot_for_paraview(table, tmp_path, capsys):
    import meshio

    snap = table / "work" / "s0-5.500_sigma-0.3000_r0" / "snapshot_0.npz"
    assert main(["export", str(snap), "-o", str(tmp_path / "cells.vtu")]) == 0
    m = meshio.read(tmp_path / "cells.vtu")
    assert {"cell", "type", "volume", "shape_index"} <= set(m.cell_data)
    assert main(["export", str(tmp_path / "cells.vtu"), "-o", str(tmp_path / "x.vtu")]) == 2
    assert "not a simulated tissue" in capsys.readouterr().err
