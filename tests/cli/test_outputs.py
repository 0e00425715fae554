"""Output directories and files: writability checked before any work, earlier results refused
unless --overwrite (which replaces only hitgeom's own files), results written all or nothing."""

import json
import os

import numpy as np
import pytest

from hitgeom._atomic import atomic_set
from hitgeom.cli import main

from .conftest import measure_args, one_line

# ------------------------------------------------------------------ the set writer


def test_atomic_set_into_a_new_directory_is_all_or_nothing(tmp_path):
    out = tmp_path / "new"
    with pytest.raises(RuntimeError):
        with atomic_set(out, ["a", "b"]) as files:
            files.path("a").write_text("1")
            raise RuntimeError("failed before b")
    assert not out.exists() and list(tmp_path.iterdir()) == []
    with atomic_set(out, ["a", "b"]) as files:
        files.path("a").write_text("1")
        files.path("b").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == ["a", "b"]


def test_atomic_set_keeps_the_earlier_set_on_failure_and_foreign_files_always(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a").write_text("old a")
    (out / "b").write_text("old b")
    (out / "mine.txt").write_text("not hitgeom's")
    with pytest.raises(OSError):
        with atomic_set(out, ["a", "b"]) as files:
            files.path("a").write_text("new a")
            raise OSError("disk full")
    assert (out / "a").read_text() == "old a" and (out / "b").read_text() == "old b"
    assert sorted(p.name for p in out.iterdir()) == ["a", "b", "mine.txt"]  # no staging left behind
    with atomic_set(out, ["a", "b"]) as files:
        files.path("a").write_text("new a")
    assert (out / "a").read_text() == "new a" and not (out / "b").exists()  # b was of the earlier set
    assert (out / "mine.txt").read_text() == "not hitgeom's"
    assert sorted(p.name for p in out.iterdir()) == ["a", "mine.txt"]


# ------------------------------------------------------------------ measure / estimate


def test_an_earlier_run_is_refused_then_replaced_with_overwrite(stack, tmp_path, capsys):
    path, types, _, _ = stack
    out = tmp_path / "out"
    assert main(measure_args(path, types, out)) == 0
    (out / "notes.txt").write_text("my notes")
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    capsys.readouterr()
    assert main(measure_args(path, types, out, "--no-figure")) == 2
    line = one_line(capsys.readouterr().err)
    assert line.endswith("holds results of an earlier run (signatures.json, signatures.png, cells.csv, ...): "
                         "pass --overwrite to replace them, or choose another -o")
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before  # untouched
    assert main(measure_args(path, types, out, "--no-figure", "--overwrite")) == 0
    names = {p.name for p in out.iterdir()}
    assert "signatures.png" not in names  # the earlier run's file this run does not write is gone
    assert {"signatures.json", "cells.csv", "notes.txt"} <= names
    assert (out / "notes.txt").read_text() == "my notes"
    assert not [n for n in names if "hitgeom-tmp" in n]


def test_a_failure_while_writing_leaves_the_earlier_set(stack, tmp_path, capsys, monkeypatch):
    path, types, _, _ = stack
    out = tmp_path / "out"
    assert main(measure_args(path, types, out, "--no-figure")) == 0
    earlier = {p.name: p.read_bytes() for p in out.iterdir()}
    import hitgeom.measure.figure as fig

    def broken(*a, **k):
        raise OSError("No space left on device")

    monkeypatch.setattr(fig, "signature_figure", broken)
    capsys.readouterr()
    assert main(measure_args(path, types, out, "--overwrite", "--n-boot", "20")) == 2
    assert "No space left" in one_line(capsys.readouterr().err)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == earlier
    # into a new directory: nothing at all
    assert main(measure_args(path, types, tmp_path / "fresh")) == 2
    assert not (tmp_path / "fresh").exists()
    assert not [p for p in tmp_path.iterdir() if "hitgeom-tmp" in p.name]


def _deny(monkeypatch, root):
    """os.access says no for paths under ``root`` (the tests run as root, whom chmod does not stop)."""
    real = os.access

    def access(p, mode, *a, **k):
        if str(p).startswith(str(root)):
            return False
        return real(p, mode, *a, **k)

    monkeypatch.setattr(os, "access", access)


def _no_work(monkeypatch):
    """Fail loudly if a command starts its work."""
    import hitgeom.cli._inputs as inputs
    import hitgeom.sim as sim

    def started(*a, **k):
        raise AssertionError("the work started before the output was checked")

    import hitgeom.cli.estimate as cli_estimate
    import hitgeom.cli.measure as cli_measure

    # where the loaders are used, too: a command module that imported one by name keeps its own
    # reference (and one first imported here would keep the patch for good)
    for mod, name in ((inputs, "load_tissue"), (inputs, "load_simulated"), (sim.SimParams, "from_toml"),
                      (cli_estimate, "load_tissue"), (cli_measure, "load_tissue")):
        monkeypatch.setattr(mod, name, started)
    import hitgeom.calibrate as cal
    monkeypatch.setattr(cal.Campaign, "from_toml", started)


@pytest.mark.parametrize("argv", [
    ["measure", "STACK", "--types", "t.csv", "-o", "RO/out"],
    ["estimate", "STACK", "--types", "t.csv", "-o", "RO/out"],
    ["simulate", "c.toml", "-o", "RO/run"],
    ["minimize", "c.toml", "-o", "RO/min"],
    ["calibrate", "c.toml", "-o", "RO/table"],
    ["rasterize", "t.npz", "-o", "RO/stack.ome.tif"],
    ["export", "t.npz", "-o", "RO/cells.vtu"],
    ["render", "t.npz", "-o", "RO/r.png"],
    ["paper", "bcc", "-o", "RO/bcc", "--quick"],
], ids=lambda a: a[0])
def test_an_unwritable_output_is_refused_before_any_work(argv, stack, tmp_path, monkeypatch, capsys):
    ro = tmp_path / "RO"
    ro.mkdir()
    argv = [str(stack[0]) if a == "STACK" else str(tmp_path / a) if a.startswith("RO/") else a for a in argv]
    _deny(monkeypatch, ro)
    _no_work(monkeypatch)
    assert main(argv) == 2
    assert "cannot write" in one_line(capsys.readouterr().err)


# ------------------------------------------------------------------ rasterize, minimize, simulate


@pytest.fixture
def tissue(tmp_path):
    from hitgeom.sim import SimParams, initial_state

    start = initial_state(SimParams(n=64), seed=2)
    pts, types, box = start.positions, start.types, start.box
    np.savez(tmp_path / "t.npz", positions=pts, types=types, box=box)
    return tmp_path / "t.npz"


def test_rasterize_refuses_an_existing_stack_or_types_unless_overwrite(tissue, tmp_path, capsys):
    stack = tmp_path / "s.ome.tif"
    args = ["rasterize", str(tissue), "-o", str(stack), "--voxels-per-l0", "6"]
    assert main(args) == 0
    assert (tmp_path / "s_types.csv").exists()
    capsys.readouterr()
    first = stack.stat().st_mtime_ns
    assert main(args) == 2
    assert "--overwrite" in one_line(capsys.readouterr().err)
    assert stack.stat().st_mtime_ns == first
    assert main(args + ["--overwrite"]) == 0 and stack.stat().st_mtime_ns != first
    assert main(args + ["--force"]) == 0  # the former name
    # a types CSV of the same name (perhaps the user's own) is not replaced either
    other = tmp_path / "o.ome.tif"
    (tmp_path / "o_types.csv").write_text("label,type\n")
    capsys.readouterr()
    assert main(["rasterize", str(tissue), "-o", str(other)]) == 2
    assert "o_types.csv exists" in one_line(capsys.readouterr().err)
    assert not other.exists() and (tmp_path / "o_types.csv").read_text() == "label,type\n"


def test_minimize_writes_one_set_and_refuses_an_earlier_one(tissue, tmp_path, capsys):
    out = tmp_path / "min"
    args = ["minimize", str(_config(tmp_path)), "-o", str(out), "--max-iter", "5", "--no-progress"]
    assert main(args) in (0, 1)  # 1: not converged in 5 iterations, the state is written all the same
    assert sorted(p.name for p in out.iterdir()) == ["minimized.gsd", "minimized.npz", "result.json"]
    capsys.readouterr()
    assert main(args) == 2
    assert "result.json" in one_line(capsys.readouterr().err)
    assert main(args + ["--overwrite"]) in (0, 1)


def _config(tmp_path):
    f = tmp_path / "run.toml"
    f.write_text("[simulation]\nn = 32\ns0 = 5.5\nsigma = 1.0\nsteps = 10\nlog_every = 5\ntrajectory_every = 10\n"
                 "checkpoint_every = 5\nseed = 2\n")
    return f


def test_simulate_overwrite_starts_anew_and_resume_still_continues(tmp_path, capsys):
    cfg = _config(tmp_path)
    out = tmp_path / "run"
    assert main(["simulate", str(cfg), "-o", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["simulate", str(cfg), "-o", str(out), "--no-progress"]) == 2
    line = one_line(capsys.readouterr().err)
    assert "already holds a run" in line and "--resume" in line and "--overwrite" in line
    first = np.load(out / "checkpoint.npz")["positions"]
    assert main(["simulate", str(cfg), "-o", str(out), "--no-progress", "--overwrite", "--steps", "5"]) == 0
    assert json.loads(capsys.readouterr().out)["step"] == 5
    assert main(["simulate", "-o", str(out), "--resume", "--overwrite"]) == 2
    one_line(capsys.readouterr().err)
    # --resume is untouched: a finished run resumes to its end; an unfinished one continues
    assert main(["simulate", "-o", str(out), "--resume", "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["step"] == 5
    assert first.shape == np.load(out / "checkpoint.npz")["positions"].shape
