"""Atomic file writes: write a temporary file beside the target, fsync, then rename over it.

A reader (or a resumed run) sees either the old file or the new one, never half of one; a set of
files (:func:`atomic_set`) is written into a staging directory and moved into place only when
all of them were written.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text_atomic(path, text: str) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)


class AtomicSet:
    """Files of one result set, written into a staging directory and moved into ``out`` together
    only when every one of them was written.

    Use :func:`atomic_set`. ``path(name)`` gives where to write ``name``; when the block ends
    without an exception the earlier files of the set (``names``) that this run did not write are
    removed and the new ones moved into ``out``; on an exception the staging directory is removed
    and ``out`` keeps what it held (the earlier set, or nothing). A directory ``out`` that does
    not exist yet appears in one rename, complete; into an existing one (which may hold files
    that are not hitgeom's: those are left alone) the files are moved one by one after all were
    written, so only a kill during those renames could leave a mix.
    """

    def __init__(self, out, names=()):
        self.out = Path(out)
        self.names = tuple(names)
        self.written = []
        self._fresh = not self.out.exists()
        if self._fresh:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            self.staging = self.out.with_name(f".{self.out.name}.hitgeom-tmp-{os.getpid()}")
        else:
            self.staging = self.out / f".hitgeom-tmp-{os.getpid()}"
        if self.staging.exists():  # left by a killed process of the same pid
            shutil.rmtree(self.staging)
        self.staging.mkdir()

    def path(self, name: str) -> Path:
        """Where to write the file ``name`` of the set (in the staging directory)."""
        if name not in self.written:
            self.written.append(name)
        return self.staging / name

    def commit(self) -> list:
        """Move the written files into ``out``; returns the earlier files removed."""
        written = [n for n in self.written if (self.staging / n).exists()]
        for n in written:
            with open(self.staging / n, "rb") as fh:
                os.fsync(fh.fileno())
        if self._fresh and not self.out.exists():
            os.rename(self.staging, self.out)
            return []
        gone = []
        for n in self.names:
            f = self.out / n
            if n not in written and f.is_file():
                f.unlink()
                gone.append(n)
        for n in written:
            os.replace(self.staging / n, self.out / n)
        shutil.rmtree(self.staging, ignore_errors=True)
        return gone

    def discard(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)


@contextlib.contextmanager
def atomic_set(out, names=()):
    """Write a set of files into directory ``out`` all together or not at all (:class:`AtomicSet`).

    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp()) / "out"
    >>> with atomic_set(d, ["a.txt", "b.txt"]) as files:
    ...     _ = files.path("a.txt").write_text("1")
    >>> sorted(p.name for p in d.iterdir())
    ['a.txt']
    """
    s = AtomicSet(out, names)
    try:
        yield s
    except BaseException:
        s.discard()
        raise
    else:
        try:
            s.commit()
        finally:
            s.discard()
