"""What a command says besides its result, on stderr: ``--quiet`` (errors and the final result
only) and ``--verbose`` (the resolved inputs and the time of each step), shared by every
subcommand through one parent parser."""

from __future__ import annotations

import argparse
import contextlib
import sys
import time


def common_parser() -> argparse.ArgumentParser:
    """The options every subcommand takes (``parents=[common_parser()]``)."""
    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("messages")
    excl = group.add_mutually_exclusive_group()
    excl.add_argument("-q", "--quiet", action="store_true",
                      help="print only errors and the final result (no progress bars, notes or warnings)")
    excl.add_argument("-v", "--verbose", action="store_true",
                      help="print more on stderr: the resolved inputs (spacing, unit, calibration) and the time "
                           "of each step")
    return parser


def _name(args) -> str:
    return f"hitgeom {getattr(args, 'command', '') or ''}".rstrip()


def say(args, message: str) -> None:
    """A note or warning on stderr, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(message, file=sys.stderr, flush=True)


def detail(args, message: str) -> None:
    """A line on stderr with ``--verbose`` only."""
    if getattr(args, "verbose", False):
        print(f"{_name(args)}: {message}", file=sys.stderr, flush=True)


@contextlib.contextmanager
def step(args, what: str):
    """Time the block; with ``--verbose`` say how long ``what`` took."""
    t0 = time.perf_counter()
    yield
    detail(args, f"{what}: {time.perf_counter() - t0:.2f} s")


def progress(args) -> bool:
    """Whether to show progress bars: not with ``--no-progress`` or ``--quiet``."""
    return not (getattr(args, "no_progress", False) or getattr(args, "quiet", False))


def kernels_ready(args) -> None:
    """Before a command's first kernel call: compile the numba kernels when their cache is cold,
    with one line on stderr (:func:`hitgeom.cli.warmup.ensure_compiled`)."""
    from .warmup import ensure_compiled

    took = ensure_compiled(quiet=getattr(args, "quiet", False))
    if took is None:
        detail(args, "numba kernels: cached")
