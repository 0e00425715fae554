"""A simulation run: state + step + writers on intervals, with checkpoints that resume exactly.

Run directory::

    params.toml       the parameters (written once)
    checkpoint.npz    state, random generator state, how many log rows / frames belong to it
    log.csv           one row per log interval (step, time, energy, shape index, DP, MSD, ...)
    trajectory.gsd    frames at the trajectory interval (HOOMD schema; OVITO, freud)
    summary.json      written when the run has finished

Log rows and frames are kept in memory between checkpoints and written, in that order, just
before the checkpoint itself, which is replaced atomically. A kill at any moment therefore loses
at most one checkpoint interval; on resume, rows or frames past the checkpoint (a kill between
the writes) are cut, so the resumed run continues bit for bit as if never interrupted.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .._atomic import write_text_atomic
from .dynamics import State, StepInfo, forces, step
from .initial import _generators, dynamics_generator, initial_state  # noqa: F401 (_generators: old private name)
from .io import load_state, save_state
from .observables import demixing, mean_square_displacement
from .params import SimParams
from .trajectory import append_frames, frame_of, truncate_frames

LOG_COLUMNS = ["step", "time", "energy", "energy_per_cell", "mean_shape_index", "demixing",
               "msd", "retessellations", "qhull_fallbacks", "flips", "local_rebuilds", "full_rebuilds",
               "wall_time_s"]


def _fmt(v) -> str:
    """A log value as CSV text that reads back to the same number."""
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


class Simulation:
    """A run of the Voronoi model in a directory.

    Parameters
    ----------
    params : SimParams
    outdir : path
        Run directory (created). It must not hold a run already unless ``resume``.
    resume : bool
        Continue the run in ``outdir`` from its checkpoint; ``params`` must be those it was
        started with (``None`` reads them from ``outdir/params.toml``).
    progress : bool
        Show a progress bar with ETA (tqdm, on stderr).

    Examples
    --------
    >>> import tempfile
    >>> from hitgeom.sim import SimParams, Simulation
    >>> p = SimParams(n=32, steps=4, log_every=2, trajectory_every=0, checkpoint_every=2)
    >>> sim = Simulation(p, tempfile.mkdtemp(), progress=False)
    >>> sim.run().step
    4
    """

    def __init__(self, params: SimParams | None, outdir, *, resume: bool = False, progress: bool = True):
        self.outdir = Path(outdir)
        self.progress = progress
        ckpt = self.outdir / "checkpoint.npz"
        if resume:
            if not ckpt.exists():
                raise FileNotFoundError(f"{self.outdir} holds no checkpoint to resume from")
            stored = SimParams.from_toml(self.outdir / "params.toml")
            if params is not None:
                diff = [k for k, v in params.to_dict().items() if stored.to_dict()[k] != v and k != "engine"]
                if diff:
                    raise ValueError(
                        f"the run in {self.outdir} was started with other parameters ({', '.join(diff)}); "
                        "resume it with its own params.toml or start a new run elsewhere"
                    )
                if params.engine != stored.engine:  # the same tessellations: a run may change engines
                    stored = replace(stored, engine=params.engine)
                    write_text_atomic(self.outdir / "params.toml", stored.to_toml())
            self.params = stored
            self._load(ckpt)
        else:
            if params is None:
                raise ValueError("params are needed to start a new run")
            if ckpt.exists():
                raise ValueError(
                    f"{self.outdir} already holds a run; resume it (--resume) or choose another directory"
                )
            self.params = params
            # the initial state first: a config it refuses leaves no directory behind
            self.state = initial_state(params, params.seed)
            self.rng = dynamics_generator(params.seed)
            self.outdir.mkdir(parents=True, exist_ok=True)
            write_text_atomic(self.outdir / "params.toml", params.to_toml())
            self.reference = self.state.unwrapped.copy()
            self.counters = {"retessellations": 0, "qhull_fallbacks": 0, "wall_time_s": 0.0,
                             "log_rows": 0, "frames": 0}
            self._rows, self._frames = [], []
            for name in ("log.csv", "trajectory.gsd"):
                (self.outdir / name).unlink(missing_ok=True)
            self._checkpoint()

    # ------------------------------------------------------------------ checkpoints
    def _checkpoint(self) -> None:
        """Write pending log rows and frames, then the checkpoint (atomically)."""
        if self._rows:
            log = self.outdir / "log.csv"
            new = not log.exists()
            columns = LOG_COLUMNS
            if not new:  # a log begun by an older version keeps its own columns
                with open(log) as fh:
                    columns = fh.readline().strip().split(",")
            with open(log, "a") as fh:
                if new:
                    fh.write(",".join(columns) + "\n")
                for row in self._rows:
                    fh.write(",".join(_fmt(row[c]) if c in row else "" for c in columns) + "\n")
            self.counters["log_rows"] += len(self._rows)
            self._rows = []
        if self._frames:
            append_frames(self.outdir / "trajectory.gsd", self._frames)
            self.counters["frames"] += len(self._frames)
            self._frames = []
        save_state(self.outdir / "checkpoint.npz", self.state, reference=self.reference,
                   rng=json.dumps(self.rng.bit_generator.state), counters=json.dumps(self.counters))

    def _load(self, ckpt: Path) -> None:
        self.state, extra = load_state(ckpt, with_extra=True)
        self.reference = extra["reference"]
        self.rng = np.random.Generator(np.random.PCG64())
        self.rng.bit_generator.state = json.loads(str(extra["rng"]))
        self.counters = json.loads(str(extra["counters"]))
        self._rows, self._frames = [], []
        # cut what a kill between the writes left past the checkpoint
        log = self.outdir / "log.csv"
        if log.exists():
            lines = log.read_text().splitlines(keepends=True)
            if len(lines) > 1 + self.counters["log_rows"]:
                write_text_atomic(log, "".join(lines[: 1 + self.counters["log_rows"]]))
        truncate_frames(self.outdir / "trajectory.gsd", self.counters["frames"])

    # ------------------------------------------------------------------ running
    def _observe(self, state: State, info: StepInfo) -> dict:
        tess = info.tessellation
        n = state.n_cells
        row = {
            "step": state.step, "time": state.step * self.params.dt, "energy": info.energy,
            "energy_per_cell": info.energy / n,
            "mean_shape_index": float(np.mean(tess.shape_indices)) if tess is not None else float("nan"),
            "demixing": float(np.mean(demixing(tess, state.types))) if tess is not None else float("nan"),
            "msd": mean_square_displacement(state.unwrapped, self.reference),
        }
        row.update({k: self.counters.get(k, 0) for k in ("retessellations", "qhull_fallbacks", "flips",
                                                           "local_rebuilds", "full_rebuilds",
                                                           "wall_time_s")})
        return row

    def _due(self, every: int, s: int) -> bool:
        return every > 0 and s % every == 0

    def run(self, until: int | None = None) -> State:
        """Run to ``params.steps`` (or to step ``until``, for a partial run); returns the state."""
        p = self.params
        target = p.steps if until is None else min(int(until), p.steps)
        bar = None
        if self.progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=p.steps, initial=self.state.step, unit="step", desc="simulate", dynamic_ncols=True)
        t0 = time.perf_counter()
        wall0 = self.counters["wall_time_s"]
        engine = None
        if p.kinetic and p.engine == "periodic":
            from ..geometry.periodic import PeriodicEngine

            engine = PeriodicEngine(self.state.box)
        elif p.kinetic:
            from ..geometry.kinetic import KineticTriangulation

            engine = KineticTriangulation(self.state.box)
        try:
            while self.state.step < target:
                s = self.state.step
                if engine is not None and s % p.checkpoint_every == 0:
                    engine.reset()  # rebuild where a resumed run would: bit-for-bit resume
                rebuilds = engine.counters["full_rebuilds"] if engine is not None else 0
                local = engine.counters["local_rebuilds"] if engine is not None else 0
                new, info = step(self.state, p, self.rng, engine)
                if engine is not None:
                    self.counters["flips"] = self.counters.get("flips", 0) + engine.last_flips
                    self.counters["local_rebuilds"] = (self.counters.get("local_rebuilds", 0)
                                                       + engine.counters["local_rebuilds"] - local)
                    self.counters["full_rebuilds"] = (self.counters.get("full_rebuilds", 0)
                                                      + engine.counters["full_rebuilds"] - rebuilds)
                elif info.tessellation is not None:
                    self.counters["full_rebuilds"] = self.counters.get("full_rebuilds", 0) + 1
                if info.tessellation is not None:
                    self.counters["retessellations"] += 1
                    if info.tessellation.diagnostics["method"].startswith("qhull"):
                        self.counters["qhull_fallbacks"] += 1
                self.counters["wall_time_s"] = wall0 + time.perf_counter() - t0
                if self._due(p.log_every, s):
                    self._rows.append(self._observe(self.state, info))
                if self._due(p.trajectory_every, s):
                    self._frames.append(frame_of(self.state))
                self.state = new
                if bar is not None:
                    bar.update(1)
                if self.state.step % p.checkpoint_every == 0 or self.state.step == target:
                    if self.state.step == p.steps:
                        self._finish_rows()
                    self._checkpoint()
        finally:
            if bar is not None:
                bar.close()
        if self.state.step == p.steps:
            self._summary()
        return self.state

    def _finish_rows(self) -> None:
        """Log and store the final state too, when it falls on an interval."""
        s, p = self.state, self.params
        if self._due(p.log_every, s.step):
            _, info = forces(s, p)
            self._rows.append(self._observe(s, info))
        if self._due(p.trajectory_every, s.step):
            self._frames.append(frame_of(s))

    def _summary(self) -> None:
        summary = {"params": self.params.to_dict(), "final_step": self.state.step,
                   "counters": self.counters, "files": sorted(x.name for x in self.outdir.iterdir()
                                                             if not x.name.startswith("."))}
        write_text_atomic(self.outdir / "summary.json", json.dumps(summary, indent=2))

    def log(self):
        """The log table (pandas DataFrame) written so far."""
        import pandas as pd

        path = self.outdir / "log.csv"
        return pd.read_csv(path) if path.exists() else pd.DataFrame(columns=LOG_COLUMNS)
