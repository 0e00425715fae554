"""Every walkthrough script in cli/ runs and exits 0."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).parents[1] / "cli").glob("*.sh"))


def test_there_are_walkthroughs():
    assert SCRIPTS


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_walkthrough_runs(script, tmp_path):
    env = dict(os.environ)
    # the scripts call `python` and `hitgeom`: take them from this interpreter's environment
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    assert shutil.which("hitgeom", path=env["PATH"]), "install the package: the hitgeom command is missing"
    out = subprocess.run(["bash", str(script)], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip()
