"""Where a result came from: hitgeom's version and git commit, and the versions it ran with."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path


@functools.cache
def git_commit() -> str:
    """The git commit of the hitgeom source in use ("unknown" outside a git checkout; a
    "+dirty" suffix when it has uncommitted changes)."""
    src = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "-C", str(src), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10)
        if head.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "-C", str(src), "status", "--porcelain", "--untracked-files=no",
                                "--", "hitgeom"], capture_output=True, text=True, timeout=10)
        return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance() -> dict:
    import numba
    import numpy
    import scipy

    from .._version import __version__

    return {"hitgeom": __version__, "git_commit": git_commit(), "python": sys.version.split()[0],
            "numpy": numpy.__version__, "scipy": scipy.__version__, "numba": numba.__version__}
