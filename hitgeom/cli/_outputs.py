"""Output directories of the commands: checked before the work, cleaned of stale files after."""

from __future__ import annotations

import os
from pathlib import Path

from .._version import __version__


def check_writable(path) -> Path:
    """Refuse, before any computation, an output directory that cannot be written (one-line
    error); nothing is created here, so a run that fails later leaves no empty directory."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out} exists and is not a directory: give another output directory")
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise OSError(f"cannot write to {out}: {probe} is not a writable directory")
    return out


def remove_stale(out: Path, written, known) -> list:
    """Remove the outputs of an earlier run in ``out`` (names in ``known``) that this run did
    not write (``written``): a directory then holds one run's results. Returns their names."""
    stale = sorted(set(known) - set(written))
    gone = []
    for name in stale:
        f = Path(out) / name
        if f.is_file():
            f.unlink()
            gone.append(name)
    return gone


def stamp(record: dict, schema: str) -> dict:
    """``record`` with the schema of the file and the hitgeom version that wrote it first."""
    return {"schema": schema, "hitgeom_version": __version__, **record}
