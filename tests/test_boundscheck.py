"""The kernels' tests with numba's bounds checking on (NUMBA_BOUNDSCHECK=1), so that an
out-of-bounds read or write in a kernel fails the suite instead of corrupting a campaign.

Numba's on-disk cache ignores the setting (a kernel compiled without checks is reused), so the
subset runs in a fresh process with a cache of its own; it compiles every kernel again (about
two minutes) and then runs the ``kernels``-marked tests that are not ``slow``.
"""

import os
import subprocess
import sys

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


@pytest.mark.slow
def test_kernel_tests_pass_with_bounds_checking(tmp_path):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-x", "-m", "kernels and not slow", "-p", "no:cacheprovider",
         "tests/geometry", "tests/sim/test_dynamics.py", "tests/measure/test_labels.py"],
        cwd=root, capture_output=True, text=True,
        env={**os.environ, "NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(tmp_path / "numba")})
    tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
    assert proc.returncode == 0, tail
    assert " passed" in tail and "error" not in tail.lower().split("passed")[-1]
