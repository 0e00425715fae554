"""``hitgeom info``: versions, numba threading, the calibration table, bundled data."""

from __future__ import annotations

import importlib
import json
import platform

NAME = "info"
HELP = "Show versions of hitgeom and its dependencies, numba's threading layer and the bundled data."

_PACKAGES = ("numpy", "scipy", "numba", "llvmlite", "pandas", "freud")


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def collect() -> dict:
    """The ``hitgeom info`` report as a dict."""
    from .. import __version__
    from ..data import BUNDLED, bundled

    versions = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            versions[name] = importlib.import_module(name).__version__
        except ImportError:
            versions[name] = None
    import numba

    threading = _threading_layer()
    files = bundled()
    return {
        "calibration": _calibration(),
        "hitgeom": __version__,
        "platform": platform.platform(),
        "versions": versions,
        "numba": {"threads": numba.config.NUMBA_NUM_THREADS, "threading_layer": threading},
        "bundled_data": {
            name: {"path": str(p), "exists": p.exists(), "bytes": p.stat().st_size if p.exists() else None,
                   "description": BUNDLED[name]}
            for name, p in files.items()
        },
    }


def _calibration() -> dict:
    """What the shipped calibration table holds (or why it cannot be read)."""
    from ..calibrate import CalibrationTable, default_table_path

    path = default_table_path()
    try:
        t = CalibrationTable.load(path)
    except ValueError as exc:
        return {"path": str(path), "error": str(exc)}
    return {"path": str(path), "runs": int(len(t.runs)), "s0": [float(v) for v in t.s0_grid],
            "sigma": [float(v) for v in t.sigma_grid], "n": sorted(int(v) for v in t.runs["n"].unique()),
            "cpu_hours": round(float(t.meta.get("cpu_hours", 0.0)), 2),
            "replicated_points": int((t.aggregate["n_runs"] > 1).sum()) if "n_runs" in t.aggregate else 0}


def _threading_layer() -> str:
    """Run a tiny parallel kernel so numba picks its threading layer, and report it."""
    import numba
    import numpy as np

    @numba.njit(parallel=True, cache=False)
    def _probe(x):
        s = 0.0
        for i in numba.prange(x.shape[0]):
            s += x[i]
        return s

    try:
        _probe(np.ones(8))
        return numba.threading_layer()
    except Exception as exc:  # pragma: no cover - depends on the installed threading libraries
        return f"unavailable ({exc})"


def run(args) -> int:
    report = collect()
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"hitgeom {report['hitgeom']}  ({report['platform']})")
    print("versions:")
    for k, v in report["versions"].items():
        print(f"  {k:10s} {v if v is not None else 'not installed'}")
    nb = report["numba"]
    print(f"numba: {nb['threads']} threads, threading layer {nb['threading_layer']}")
    cal = report["calibration"]
    if "error" in cal:
        print(f"calibration table: unreadable ({cal['error']})")
    else:
        print(f"calibration table: {cal['runs']} runs, N = {cal['n']}, s0 {cal['s0']}, sigma {cal['sigma']} "
              f"({cal['cpu_hours']} CPU-hours; {cal['replicated_points']} grid points with replicate runs)")
    print("bundled data:")
    for name, d in report["bundled_data"].items():
        state = f"{d['bytes']} bytes" if d["exists"] else "MISSING"
        print(f"  {name}: {d['description']} [{state}]")
    return 0
