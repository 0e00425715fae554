"""The hitgeom command: in process (main([...])) and as installed / python -m."""

import json
import subprocess
import sys

from hitgeom import __version__
from hitgeom.cli import main


def test_version(capsys):
    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out


def test_info_json(capsys):
    assert main(["info", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["hitgeom"] == __version__
    assert report["versions"]["numba"]
    assert report["numba"]["threading_layer"]
    ovule = report["bundled_data"]["plantseg_sample_ovule.h5"]
    assert ovule["exists"] and ovule["bytes"] > 100_000


def test_no_command_is_usage_error(capsys):
    assert main([]) == 2


def test_unknown_option_exit_2(capsys):
    assert main(["info", "--nonsense"]) == 2
    assert "unrecognized arguments" in capsys.readouterr().err


def test_python_dash_m():
    out = subprocess.run([sys.executable, "-m", "hitgeom", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and __version__ in out.stdout


def test_ctrl_c_inside_a_numba_kernel_is_an_interruption(monkeypatch, capsys):
    """Ctrl-C while a numba kernel runs arrives as a SystemError whose context is the
    KeyboardInterrupt: the command says "interrupted" and exits 130, without a traceback."""
    from hitgeom.cli import simulate

    def interrupted_kernel(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("CPUDispatcher(<function step>) returned a result with an exception set")

    monkeypatch.setattr(simulate, "run", interrupted_kernel)
    assert main(["simulate", "x.toml", "-o", "out"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
