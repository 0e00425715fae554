"""A fresh numba cache, as after an install: a first command compiles every kernel once and says
so, and the kernels' tests pass with numba's bounds checking on (NUMBA_BOUNDSCHECK=1), so that
an out-of-bounds read or write in a kernel fails the suite instead of corrupting a campaign.

Numba's on-disk cache ignores the setting (a kernel compiled without checks is reused), so both
run in fresh processes with a cache of their own; the first command's compilation (about a
minute on two cores) is done with the checks on and fills the cache the kernels' tests then use
(:func:`checked_cache`), so every kernel is compiled once for the two.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest


KERNEL = """import numba, numpy as np

@numba.njit(cache=True)
def get(a, i):
    return a[i]

try:
    get(np.zeros(3), 5)
    print("read")
except IndexError:
    print("caught")
"""


def _run(script, cache, **env):
    base = {k: v for k, v in os.environ.items() if k != "NUMBA_BOUNDSCHECK"}
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          env={**base, "NUMBA_CACHE_DIR": str(cache), **env}).stdout.strip()


def test_bounds_checking_needs_a_cache_of_its_own_and_then_catches_a_bad_index(tmp_path):
    """What the subset relies on: NUMBA_BOUNDSCHECK=1 turns a read past the end of an array in
    a cached njit kernel into an IndexError, but only when the kernel is compiled afresh: a
    kernel cached without the checks is reused as it is."""
    script = tmp_path / "kernel.py"
    script.write_text(KERNEL)
    assert _run(script, tmp_path / "plain") == "read"
    assert _run(script, tmp_path / "plain", NUMBA_BOUNDSCHECK="1") == "read"  # the cached kernel
    assert _run(script, tmp_path / "checked", NUMBA_BOUNDSCHECK="1") == "caught"


def _hitgeom(*args, cache_dir):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir), "NUMBA_BOUNDSCHECK": "1"}
    return subprocess.run([sys.executable, "-m", "hitgeom", *args], capture_output=True, text=True, env=env)


@pytest.fixture(scope="module")
def checked_cache(tmp_path_factory):
    """A fresh cache, and the first command run in it (``hitgeom export`` of a small tissue)."""
    from hitgeom import data

    tmp = tmp_path_factory.mktemp("fresh_cache")
    pts, box = data.random_points(64, seed=1)
    np.savez(tmp / "t.npz", positions=pts, types=np.arange(64) % 2, box=box)
    cache = tmp / "numba"
    first = _hitgeom("export", str(tmp / "t.npz"), "-o", str(tmp / "a.vtu"), cache_dir=cache)
    return cache, tmp, first


@pytest.mark.slow
def test_a_cold_cache_compiles_once_with_its_time(checked_cache):
    """In a fresh numba cache a command says it is compiling and how long it took; afterwards
    the cache is warm and nothing is said."""
    cache, tmp, r = checked_cache
    assert r.returncode == 0, r.stderr
    line = [ln for ln in r.stderr.splitlines() if "compiling kernels" in ln]
    assert len(line) == 1 and "(first run only, ~" in line[0] and line[0].endswith(" s") and "done in" in line[0]
    assert _hitgeom("warmup", "--check", cache_dir=cache).returncode == 0
    r = _hitgeom("export", str(tmp / "t.npz"), "-o", str(tmp / "b.vtu"), cache_dir=cache)
    assert r.returncode == 0 and "compiling" not in r.stderr
    r = _hitgeom("warmup", cache_dir=cache)
    report = json.loads(r.stdout)
    assert r.returncode == 0 and not report["cache_was_cold"] and report["still_cold"] == []


@pytest.mark.slow
def test_kernel_tests_pass_with_bounds_checking(checked_cache):
    cache, _, first = checked_cache
    assert first.returncode == 0, first.stderr
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-x", "-m", "kernels and not slow", "-p", "no:cacheprovider",
         "tests/geometry", "tests/sim/test_dynamics.py", "tests/measure/test_labels.py"],
        cwd=root, capture_output=True, text=True,
        env={**os.environ, "NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(cache)})
    tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
    assert proc.returncode == 0, tail
    assert " passed" in tail and "error" not in tail.lower().split("passed")[-1]
