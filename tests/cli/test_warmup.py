"""First run: kernels cached with numba (cache=True), cold caches detected from numba's own cache
index, compiled by ``hitgeom warmup`` or with one line on a command's first use."""

import importlib
import json
import os
import pkgutil
import subprocess
import sys


import hitgeom
from hitgeom.cli import main, warmup

from .conftest import measure_args


def _dispatchers():
    from numba.core.dispatcher import Dispatcher

    for info in pkgutil.walk_packages(hitgeom.__path__, "hitgeom."):
        if info.name.split(".")[1] not in ("geometry", "sim", "measure"):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if isinstance(obj, Dispatcher) and obj.__module__ == info.name:
                yield info.name, name, obj


def test_every_kernel_is_cached_and_the_warmup_covers_them():
    uncached, outside = [], set()
    for module, name, disp in _dispatchers():
        if type(disp._cache).__name__ == "NullCache":
            uncached.append(f"{module}.{name}")
        if disp.targetoptions.get("inline", "never") == "never" and module not in warmup.MODULES:
            outside.add(module)
    assert uncached == []
    # reached only by rare repairs, or (the periodic engine's flip repair) only by runs with
    # engine = "periodic": compiled when needed
    assert outside <= {"hitgeom.geometry._local", "hitgeom.geometry._periodic_flips",
                       "hitgeom.geometry._periodic_local"}


def test_a_warm_cache_is_seen_as_warm(capsys):
    warmup.compile_kernels()  # this process has them now, and numba wrote its cache
    assert warmup.cold_kernels() == []
    assert main(["warmup", "--check"]) == 0
    assert capsys.readouterr().out.strip() == "warm"


def _hitgeom(*args, cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    return subprocess.run([sys.executable, "-m", "hitgeom", *args], capture_output=True, text=True, env=env)


def test_an_empty_numba_cache_is_seen_as_cold(tmp_path):
    """A fresh cache directory (as after an install): every kernel is cold; nothing compiles."""
    r = _hitgeom("warmup", "--check", "--verbose", cache_dir=tmp_path / "numba")
    assert r.returncode == 1, r.stderr
    report = json.loads(r.stdout)
    assert not report["warm"] and len(report["cold_kernels"]) == len(warmup.kernels())


def test_a_cold_cache_is_compiled_first_with_one_line(stack, tmp_path, capsys, monkeypatch):
    path, types, _, _ = stack
    calls = []
    monkeypatch.setattr(warmup, "cold_kernels", lambda: ["_kernels.facet_rings"])
    monkeypatch.setattr(warmup, "compile_kernels", lambda: calls.append(1) or 2.4)
    assert main(measure_args(path, types, tmp_path / "o", "--no-figure")) == 0
    err = capsys.readouterr().err
    assert calls == [1]
    line = [ln for ln in err.splitlines() if "compiling kernels" in ln]
    assert line == [f"hitgeom: compiling kernels (first run only, ~{warmup.TYPICAL_S} s) ... done in 2 s"]
    assert main(measure_args(path, types, tmp_path / "q", "--no-figure", "--quiet")) == 0
    assert capsys.readouterr().err == "" and calls == [1, 1]
