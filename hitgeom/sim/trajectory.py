"""GSD trajectories (HOOMD schema: opens in OVITO, freud, HOOMD-blue) of simulation states."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .._atomic import atomic_path

TYPE_NAMES = ["A", "B"]


def frame_of(state):
    """A ``gsd.hoomd.Frame`` of a :class:`~hitgeom.sim.State`: positions in the centred box
    HOOMD uses, box images, type ids, and the polarities as per-particle log data."""
    import gsd.hoomd

    f = gsd.hoomd.Frame()
    f.configuration.step = int(state.step)
    f.configuration.box = [float(state.box[0]), float(state.box[1]), float(state.box[2]), 0.0, 0.0, 0.0]
    f.particles.N = state.n_cells
    f.particles.types = TYPE_NAMES
    f.particles.typeid = state.types.astype(np.uint32)
    f.particles.position = (state.positions - state.box / 2).astype(np.float32)
    f.particles.image = state.images.astype(np.int32)
    f.log["particles/polarity"] = state.polarity.astype(np.float32)
    return f


def append_frames(path, frames) -> None:
    """Append frames to a GSD file (created if missing), atomically: the frames go to a copy
    that replaces the file, so a run killed while writing leaves the file as it was."""
    import shutil

    import gsd.hoomd

    if not frames:
        return
    path = Path(path)
    with atomic_path(path) as tmp:
        if path.exists():
            shutil.copyfile(path, tmp)
        with gsd.hoomd.open(str(tmp), "a" if path.exists() else "w") as traj:
            for f in frames:
                traj.append(f)


def truncate_frames(path, keep: int) -> None:
    """Keep the first ``keep`` frames of a GSD file (rewritten atomically if it has more)."""
    import gsd.hoomd

    path = Path(path)
    if not path.exists():
        return
    try:
        with gsd.hoomd.open(str(path), "r") as traj:
            if len(traj) <= keep:
                return
            frames = [traj[i] for i in range(keep)]
    except RuntimeError:  # "Corrupt GSD file": cut off by a kill while it was written in place
        kept = path.with_name(path.stem + ".corrupt.gsd")
        path.replace(kept)
        warnings.warn(f"{path.name} was corrupt (cut off while being written); kept as {kept.name}, and the "
                      "trajectory starts again from the checkpoint", stacklevel=2)
        return
    with atomic_path(path) as tmp:
        with gsd.hoomd.open(str(tmp), "w") as out:
            for f in frames:
                out.append(f)
