"""The allocator setting of the kinetic engine (hitgeom.geometry._memory)."""

import os
import platform
import subprocess
import sys

import pytest

CODE = "from hitgeom.geometry._memory import retain_freed_memory as r; print(r(), r())"


def _run(env_value):
    env = dict(os.environ)
    env.pop("HITGEOM_MALLOPT", None)
    if env_value is not None:
        env["HITGEOM_MALLOPT"] = env_value
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, env=env, check=True)
    return out.stdout.split()


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc only")
def test_thresholds_are_set_once_on_glibc():
    assert _run(None) == ["True", "True"]


def test_the_environment_can_leave_the_allocator_alone():
    assert _run("0") == ["False", "False"]
