"""The ``hitgeom`` command line.

Each subcommand is one module in this package exposing ``NAME``, ``HELP``, ``add_arguments(parser)``
and ``run(args) -> int``; adding a command means adding a module and listing it in
:data:`COMMANDS`. The CLI is a thin layer: parse, call the public API, write files. Bad input
raises ``ValueError`` (or ``OSError`` for files) in the API; here it becomes a one-line message on
stderr and exit code 2. Every subcommand takes ``--quiet`` and ``--verbose`` (:mod:`._console`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from .._version import __version__
from ._console import common_parser

#: subcommand modules, in the order ``hitgeom --help`` lists them
COMMANDS = ("info", "estimate", "measure", "simulate", "minimize", "calibrate", "rasterize", "export", "render",
            "paper", "warmup")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hitgeom",
        description="Estimate heterotypic interfacial tension from the 3D geometry of cells.",
    )
    parser.add_argument("--version", action="version", version=f"hitgeom {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    common = common_parser()
    for name in COMMANDS:
        mod = importlib.import_module(f".{name}", __name__)
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP, parents=[common])
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on usage errors, 0 on --help / --version
        return int(exc.code or 0)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    if args.quiet and hasattr(args, "no_progress"):
        args.no_progress = True
    try:
        with warnings.catch_warnings():
            if args.quiet:
                warnings.simplefilter("ignore")
            return int(args._run(args) or 0)
    except BrokenPipeError:
        # the reader of our output went away (``hitgeom ... | head``): not an error of ours
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (ValueError, OSError) as exc:
        print(f"hitgeom {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hitgeom {args.command}: interrupted{_resume_hint(args)}", file=sys.stderr)
        return 130
    except SystemError as exc:
        # Ctrl-C while a numba kernel runs surfaces as "CPUDispatcher(...) returned a result with
        # an exception set", the KeyboardInterrupt as its context: an interruption all the same
        if _interrupted(exc):
            print(f"hitgeom {args.command}: interrupted{_resume_hint(args)}", file=sys.stderr)
            return 130
        raise


def _resume_hint(args) -> str:
    """How to continue an interrupted resumable command."""
    if args.command == "simulate":
        return f"; continue with: hitgeom simulate -o {args.output} --resume"
    if args.command in ("calibrate", "paper"):
        return "; rerun the same command to continue where it stopped"
    return ""


def _interrupted(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is in the chain of ``exc``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False
