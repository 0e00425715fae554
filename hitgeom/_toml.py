"""Reading TOML files with one-line errors."""

from __future__ import annotations

import tomllib
from pathlib import Path


def read_toml(path, what: str = "config") -> dict:
    """The TOML document at ``path``; FileNotFoundError ("no such WHAT file") or ValueError
    (not valid TOML) with a one-line message."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise FileNotFoundError(f"no such {what} file: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path} is not valid TOML: {exc}") from None
