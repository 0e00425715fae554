"""--spacing against the spacing a file records: refused when they disagree, unless
--override-spacing; equal to 1e-6 is fine."""

import json

import numpy as np

from hitgeom.cli import main

from .conftest import measure_args, one_line


def test_a_disagreeing_spacing_is_refused_naming_both(stack, tmp_path, capsys):
    path, types, spacing, _ = stack
    out = tmp_path / "out"
    assert main(measure_args(path, types, out, "--spacing", "1", "0.5", "0.5")) == 2
    line = one_line(capsys.readouterr().err)
    assert "--spacing 1 0.5 0.5" in line and " ".join(f"{v:g}" for v in spacing) in line
    assert "--override-spacing" in line
    assert not out.exists()  # refused before anything was written


def test_override_spacing_uses_the_given_one_and_says_so(stack, tmp_path, capsys):
    path, types, spacing, _ = stack
    out = tmp_path / "out"
    assert main(measure_args(path, types, out, "--no-figure", "--spacing", "1", "0.5", "0.5",
                             "--override-spacing")) == 0
    err = capsys.readouterr().err
    assert "--override-spacing" in err and "1 0.5 0.5" in err and "instead of" in err
    meta = json.loads((out / "signatures.json").read_text())["_meta"]
    assert meta["spacing_zyx"] == [1.0, 0.5, 0.5]


def test_a_spacing_equal_to_the_files_is_fine(stack, tmp_path, capsys):
    path, types, spacing, _ = stack
    close = spacing * (1 + 1e-8)
    out = tmp_path / "out"
    assert main(measure_args(path, types, out, "--no-figure", "--spacing", *(str(float(v)) for v in close))) == 0
    err = capsys.readouterr().err
    assert "warning" not in err and "override" not in err
    meta = json.loads((out / "signatures.json").read_text())["_meta"]
    np.testing.assert_allclose(meta["spacing_zyx"], spacing, rtol=1e-6)
    # 1e-5 off is a disagreement
    assert main(measure_args(path, types, tmp_path / "o2", "--spacing", *(str(float(v)) for v in spacing * (1 + 1e-5)))) == 2


def test_override_spacing_alone_and_a_bad_spacing_are_one_line_errors(stack, tmp_path, capsys):
    path, types, _, _ = stack
    assert main(measure_args(path, types, tmp_path / "o", "--override-spacing")) == 2
    assert "needs the spacing" in one_line(capsys.readouterr().err)
    assert main(measure_args(path, types, tmp_path / "o", "--spacing", "0", "1", "1", "--override-spacing")) == 2
    assert "positive" in one_line(capsys.readouterr().err)


def test_estimate_refuses_a_disagreeing_spacing_too(stack, tmp_path, capsys):
    path, types, _, _ = stack
    out = tmp_path / "e"
    assert main(["estimate", str(path), "--types", str(types), "-o", str(out), "--spacing", "2", "1", "1"]) == 2
    assert "--override-spacing" in one_line(capsys.readouterr().err)
    assert not out.exists()
