"""Output directories of the commands: checked before the work (writable, holding no earlier
results unless ``--overwrite``), written as one set (:func:`hitgeom._atomic.atomic_set`)."""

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


def earlier_results(out, names) -> list:
    """The files of ``names`` (a command's outputs) that directory ``out`` holds."""
    out = Path(out)
    return [n for n in names if (out / n).is_file()] if out.is_dir() else []


def prepare_output(path, names, *, overwrite: bool = False) -> Path:
    """Before any work: ``path`` must be a writable directory (or creatable) and hold none of a
    command's outputs ``names`` of an earlier run, unless ``overwrite`` (the earlier files are
    then replaced when the new set is complete; files that are not hitgeom's are left alone)."""
    out = check_writable(path)
    found = earlier_results(out, names)
    if found and not overwrite:
        names = ", ".join(found[:3]) + (", ..." if len(found) > 3 else "")
        raise ValueError(f"{out} holds results of an earlier run ({names}): pass --overwrite to replace them, or "
                         "choose another -o")
    return out


def prepare_file(path, *, overwrite: bool = False, what: str = "output", option: str = "-o") -> Path:
    """Before any work: an output file ``path`` whose directory can be written, and which does not
    exist yet unless ``overwrite``."""
    f = Path(path)
    if f.is_dir():
        raise ValueError(f"{f} is a directory: give a file name for the {what}")
    if f.exists() and not overwrite:
        raise ValueError(f"{f} exists: pass --overwrite to replace it, or choose another {option}")
    check_writable(f.parent if str(f.parent) else ".")
    return f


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
