"""Strict JSON for every record hitgeom writes: NaN and infinities become null (JSON has no
NaN, and strict parsers refuse the bare ``NaN`` Python's json module writes), numpy scalars
and arrays become numbers and lists."""

from __future__ import annotations

import json
import math

import numpy as np


def strict(obj):
    """``obj`` with every non-finite float replaced by None and numpy types made plain."""
    if isinstance(obj, dict):
        return {str(k): strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return strict(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def dumps(obj, **kwargs) -> str:
    """``json.dumps`` of :func:`strict` (obj), refusing anything that is not strict JSON."""
    return json.dumps(strict(obj), allow_nan=False, indent=kwargs.pop("indent", 2), **kwargs)
