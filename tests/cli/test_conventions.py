"""Conventions every subcommand keeps: help on every option, --quiet and --verbose, measure --json,
one-line errors."""

import argparse
import json

import pytest

from hitgeom.cli import COMMANDS, build_parser, main

from .conftest import measure_args, one_line


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def test_every_option_of_every_subcommand_has_help():
    subs = _subparsers()
    assert set(subs) == set(COMMANDS)
    missing = [f"{name} {a.option_strings or a.dest}" for name, p in subs.items() for a in p._actions
               if not (a.help and a.help.strip()) and a.help is not argparse.SUPPRESS]
    assert missing == []


def test_every_subcommand_takes_quiet_and_verbose_but_not_both(capsys):
    for name, p in _subparsers().items():
        opts = {o for a in p._actions for o in a.option_strings}
        assert {"-q", "--quiet", "-v", "--verbose"} <= opts, name
    assert main(["info", "--quiet", "--verbose"]) == 2
    assert "not allowed with" in capsys.readouterr().err


def test_quiet_prints_only_the_result(stack, tmp_path, capsys):
    path, types, _, _ = stack
    # progress bars and the override warning would go to stderr: --quiet leaves only the result
    args = ["measure", str(path), "--types", str(types), "-o", str(tmp_path / "q"), "--n-boot", "10", "--no-figure",
            "--spacing", "0.2", "0.2", "0.2", "--override-spacing", "--quiet"]
    assert main(args) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert json.loads(out)["output"] == str(tmp_path / "q")
    assert main(args[:-1] + ["-o", str(tmp_path / "loud")]) == 0
    assert "warning" in capsys.readouterr().err


def test_verbose_says_the_resolved_inputs_and_step_times(stack, tmp_path, capsys):
    path, types, spacing, _ = stack
    assert main(measure_args(path, types, tmp_path / "v", "--no-figure", "--verbose")) == 0
    err = capsys.readouterr().err
    assert f"spacing (z, y, x) {' '.join(f'{v:g}' for v in spacing)} um (from the file)" in err
    assert "unit um, l0 = " in err
    assert "signatures with 10 bootstrap resamples: " in err and err.count(" s\n") >= 3


def test_measure_json_prints_signatures_json_and_writes_the_files(stack, tmp_path, capsys):
    path, types, _, _ = stack
    out = tmp_path / "j"
    assert main(measure_args(path, types, out, "--no-figure", "--json")) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((out / "signatures.json").read_text())
    assert printed["schema"] == "hitgeom.signatures/1" and (out / "cells.csv").exists()


@pytest.mark.parametrize("argv,message", [
    (["measure", "nope.tif", "--types", "t.csv", "-o", "o"], "no such file"),
    (["measure", "STACK", "--types", "t.csv", "-o", "o", "--downsample", "0"], "whole numbers >= 1"),
    (["rasterize", "STACK", "-o", "x.tif"], "not a simulated tissue"),
])
def test_bad_input_is_one_line_and_exit_2(argv, message, stack, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = [str(stack[0]) if a == "STACK" else a for a in argv]
    assert main(argv) == 2
    assert message in one_line(capsys.readouterr().err)


def test_ctrl_c_in_simulate_says_how_to_resume(monkeypatch, capsys):
    from hitgeom.cli import simulate

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(simulate, "run", interrupted)
    assert main(["simulate", "x.toml", "-o", "runs/a"]) == 130
    line = one_line(capsys.readouterr().err)
    assert "interrupted" in line and "hitgeom simulate -o runs/a --resume" in line


@pytest.mark.parametrize("name", ["hitgeom._atomic", "hitgeom.measure.cell_image"])
def test_docstring_examples(name):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
