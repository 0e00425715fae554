"""States on disk: one npz layout that checkpoints, snapshots and minimised states share.

An npz state holds the arrays ``positions`` (N, 3), ``types`` (N,) and ``box`` (3,), and, for a
full state, ``images``, ``polarity``, ``step`` and ``time`` too; anything else in the file
(a checkpoint's random generator state, a snapshot's model parameters) is extra. Every reader
of simulated tissues in hitgeom (``hitgeom measure``, ``estimate``, ``render``, ...) reads the
first three.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._atomic import atomic_path
from .dynamics import State

#: the arrays every npz state holds
CONFIGURATION_FIELDS = ("positions", "types", "box")
#: the arrays of a full state, in file order
STATE_FIELDS = ("positions", "images", "polarity", "types", "box", "step", "time")


def save_state(path, state: State, *, configuration_only: bool = False, compressed: bool = False,
               **extra) -> Path:
    """Write a state to an npz file, atomically (a reader sees the old file or the new one).

    Parameters
    ----------
    path : path
        The file (written as given: no ``.npz`` is appended).
    state : State
    configuration_only : bool, optional
        Write only ``positions``, ``types`` and ``box`` (a configuration: a minimised state or a
        snapshot to measure), not the dynamics' ``images``, ``polarity``, ``step`` and ``time``.
    compressed : bool, optional
        Deflate the arrays (``numpy.savez_compressed``).
    **extra : array_like
        More arrays to store beside the state (strings are stored as 0-d unicode arrays and
        read back without pickling).

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from hitgeom.sim import SimParams, initial_state, load_state, save_state
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "state.npz"
    >>> s = initial_state(SimParams(n=16), seed=0)
    >>> bool((load_state(save_state(f, s)).positions == s.positions).all())
    True
    """
    names = CONFIGURATION_FIELDS if configuration_only else STATE_FIELDS
    clash = set(names) & set(extra)
    if clash:
        raise ValueError(f"extra arrays {sorted(clash)} would replace the state's own; give them other names")
    arrays = {k: getattr(state, k) for k in names}
    arrays.update(extra)
    path = Path(path)
    save = np.savez_compressed if compressed else np.savez
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        save(fh, **arrays)
    return path


def load_state(path, *, with_extra: bool = False):
    """Read a state from an npz file written by :func:`save_state` (or any npz with
    ``positions``, ``types`` and ``box``).

    Parameters
    ----------
    path : path
    with_extra : bool, optional
        Also return the file's other arrays.

    Returns
    -------
    State
        What the file holds; a configuration alone gives no box crossings, zero polarity and
        step 0 (:meth:`State.from_configuration`).
    extra : dict of str to ndarray
        Only with ``with_extra``: the other arrays, by name.

    Raises
    ------
    ValueError
        If the file lacks ``positions``, ``types`` or ``box``.
    """
    with np.load(path, allow_pickle=False) as d:
        missing = [k for k in CONFIGURATION_FIELDS if k not in d.files]
        if missing:
            raise ValueError(f"{path} is not a state: it has no {', '.join(missing)} "
                             f"(an npz state holds {', '.join(CONFIGURATION_FIELDS)})")
        state = State.from_configuration(d["positions"], d["types"], d["box"],
                                         step=int(d["step"]) if "step" in d.files else 0,
                                         time=float(d["time"]) if "time" in d.files else 0.0)
        if "images" in d.files and "polarity" in d.files:
            state = State(positions=d["positions"], images=d["images"], polarity=d["polarity"], types=d["types"],
                          box=d["box"], step=state.step, time=state.time)
        extra = {k: d[k] for k in d.files if k not in STATE_FIELDS}
    return (state, extra) if with_extra else state
