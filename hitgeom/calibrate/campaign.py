"""A calibration campaign: the (s0, sigma) grid, replicates and the steady-state protocol.

A campaign file is TOML::

    [campaign]
    name = "default"
    seed = 2026                  # campaign seed; each run's seed derives from it and its grid point
    replicates = 2               # independent runs per grid point
    s0 = [5.3, 5.4, 5.5, 5.6, 5.7]
    sigma = [0.0, 0.03, 0.1, 0.3, 1.0, 2.0, 4.0]

    [protocol]
    equilibrate_steps = 50000    # bilayer start -> steady state (not measured)
    snapshots = 20               # the measurement window: this many snapshots ...
    snapshot_every = 2500        # ... this many steps apart
    extend_snapshots = 10        # a window that still drifts moves on by this many snapshots ...
    max_steps = 200000           # ... until the run settles or reaches this many steps
    keep_states = 4              # states kept per run (evenly over the final window)
    dt_sigma = 4.0               # above this tension: dt / m and m times the steps, m = ceil(sigma / dt_sigma)

    [simulation]                 # any SimParams field except s0, sigma, seed, steps, initial
    n = 512
    kinetic = true
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .._toml import read_toml
from ..sim.params import SimParams
from .stationarity import BATCHES

#: SimParams fields a campaign sets per run; the [simulation] table may not set them
_PER_RUN = ("s0", "sigma", "seed", "steps", "initial", "types", "trajectory_every", "checkpoint_every")


@dataclass(frozen=True)
class RunSpec:
    """One simulation of a campaign: a grid point, a replicate and its parameters."""

    run_id: str
    s0: float
    sigma: float
    replicate: int
    params: SimParams
    equilibrate_steps: int
    snapshot_every: int
    snapshots: int
    extend_snapshots: int = 0
    max_steps: int | None = None
    keep_states: int | None = None

    @property
    def snapshot_steps(self) -> list[int]:
        """The steps of the first window (extensions add ``extend_snapshots`` more each)."""
        return [self.equilibrate_steps + k * self.snapshot_every for k in range(1, self.snapshots + 1)]

    def extension(self, measured: int) -> list[int]:
        """The steps of the next extension after ``measured`` snapshots; empty when the run may
        not be extended (no extensions in the protocol, or ``max_steps`` reached)."""
        if self.extend_snapshots <= 0:
            return []
        steps = [self.equilibrate_steps + k * self.snapshot_every
                 for k in range(measured + 1, measured + self.extend_snapshots + 1)]
        limit = self.max_steps if self.max_steps is not None else steps[-1]
        return steps if steps[-1] <= limit else []


@dataclass(frozen=True)
class Campaign:
    """A sweep of bilayer steady-state simulations over (s0, sigma) x replicates.

    Parameters
    ----------
    s0, sigma : tuple of float
        Grid of preferred shape indices and heterotypic tensions (sigma >= 0, in units of
        the energy per l0^2 as in the model).
    replicates : int
        Independent runs per grid point (different seeds).
    equilibrate_steps, snapshot_every, snapshots : int
        Protocol: the run is measured at ``equilibrate_steps + k * snapshot_every`` for
        ``k = 1 .. snapshots``; its last ``snapshots`` snapshots are its measurement window.
    extend_snapshots : int
        When the window still drifts (:mod:`hitgeom.calibrate.stationarity`), the run goes on
        for this many more snapshots and the window moves with it (0: no test, no extension).
    max_steps : int, optional
        No extension beyond this step; a run still drifting there is reported as unsettled and
        kept out of the table's averages. Default: the first window's end.
    keep_states : int, optional
        States stored per run (``work/RUN_ID/snapshot_K.npz``), evenly over the final window;
        default all of the window's.
    dt_sigma : float, optional
        Tension above which the time step shrinks: a run at ``sigma > dt_sigma`` steps with
        ``dt / m``, ``m = ceil(sigma / dt_sigma)`` (:meth:`time_step_divisor`), and every step
        count of its protocol is ``m`` times larger, so it covers the same model times (the
        explicit Euler step overshoots the interface's cusp by about ``dt * sigma``; see
        docs/calibration.md, "The time step"). Default: one step for every tension.
    base : SimParams
        Everything else of the model (n, v0, Dr, dt, kv, kinetic ...).
    seed : int
        Campaign seed.
    name : str
    """

    s0: tuple
    sigma: tuple
    replicates: int = 2
    equilibrate_steps: int = 10000
    snapshot_every: int = 2000
    snapshots: int = 5
    extend_snapshots: int = 0
    max_steps: int | None = None
    keep_states: int | None = None
    dt_sigma: float | None = None
    base: SimParams = field(default_factory=SimParams)
    seed: int = 0
    name: str = "campaign"

    def __post_init__(self):
        def fail(msg):
            raise ValueError(f"campaign: {msg}")

        for name in ("s0", "sigma"):
            vals = getattr(self, name)
            if len(vals) == 0:
                fail(f"the {name} grid is empty")
            if any(not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) for v in vals):
                fail(f"{name} must be a list of numbers; got {list(vals)}")
            if len(set(vals)) != len(vals):
                fail(f"{name} has repeated values: {list(vals)}")
        if min(self.sigma) < 0:
            fail("sigma must be >= 0")
        for name in ("replicates", "equilibrate_steps", "snapshot_every", "snapshots", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                fail(f"{name} must be an integer; got {v!r}")
        if self.replicates < 1 or self.snapshots < 1 or self.snapshot_every < 1 or self.equilibrate_steps < 0:
            fail("replicates, snapshots and snapshot_every must be >= 1, equilibrate_steps >= 0")
        for name in ("extend_snapshots", "max_steps", "keep_states"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
                fail(f"{name} must be a non-negative integer; got {v!r}")
        first_end = self.equilibrate_steps + self.snapshots * self.snapshot_every
        if self.max_steps is not None and self.max_steps < first_end:
            fail(f"max_steps ({self.max_steps}) is shorter than the first window, which ends at step {first_end}")
        if self.extend_snapshots and self.snapshots < 2 * BATCHES:
            fail(f"a window tested for drift needs at least {2 * BATCHES} snapshots ({BATCHES} batches of 2)")
        if self.dt_sigma is not None and (isinstance(self.dt_sigma, bool) or not isinstance(self.dt_sigma, (int, float))
                                          or not math.isfinite(self.dt_sigma) or self.dt_sigma <= 0):
            fail(f"dt_sigma must be a positive number; got {self.dt_sigma!r}")
        if self.keep_states is not None and not 1 <= self.keep_states <= self.snapshots:
            fail(f"keep_states must be between 1 and snapshots ({self.snapshots}); got {self.keep_states}")
        object.__setattr__(self, "s0", tuple(sorted(float(v) for v in self.s0)))
        object.__setattr__(self, "sigma", tuple(sorted(float(v) for v in self.sigma)))
        for s0 in self.s0:  # let SimParams judge every grid value now, not hours into a sweep
            replace(self.base, s0=s0)

    @classmethod
    def from_toml(cls, path) -> "Campaign":
        return cls.from_dict(read_toml(path, "campaign"), source=str(path))

    @classmethod
    def from_dict(cls, data: dict, source: str = "campaign") -> "Campaign":
        unknown = sorted(set(data) - {"campaign", "protocol", "simulation"})
        if unknown:
            raise ValueError(f"{source}: unknown table(s) {', '.join(unknown)}; use [campaign], [protocol], [simulation]")
        camp = dict(data.get("campaign", {}))
        for key in ("s0", "sigma"):
            if key not in camp:
                raise ValueError(f"{source}: [campaign] needs a list {key} = [...]")
        proto = dict(data.get("protocol", {}))
        known = {"equilibrate_steps", "snapshot_every", "snapshots", "extend_snapshots", "max_steps", "keep_states",
                 "dt_sigma"}
        if set(proto) - known:
            raise ValueError(f"{source}: unknown [protocol] key(s) {', '.join(sorted(set(proto) - known))}; "
                             f"known: {', '.join(sorted(known))}")
        simd = dict(data.get("simulation", {}))
        fixed = sorted(set(simd) & set(_PER_RUN))
        if fixed:
            raise ValueError(f"{source}: [simulation] may not set {', '.join(fixed)} (the campaign sets them per run)")
        known_c = {"name", "seed", "replicates", "s0", "sigma"}
        if set(camp) - known_c:
            raise ValueError(f"{source}: unknown [campaign] key(s) {', '.join(sorted(set(camp) - known_c))}")
        base = SimParams.from_dict({**simd, "initial": "bilayer", "log_every": simd.get("log_every", 500)})
        return cls(s0=tuple(camp["s0"]), sigma=tuple(camp["sigma"]), replicates=camp.get("replicates", 2),
                   seed=camp.get("seed", 0), name=str(camp.get("name", Path(source).stem)), base=base, **proto)

    def to_dict(self) -> dict:
        sim = {k: v for k, v in self.base.to_dict().items() if k not in _PER_RUN}
        return {"campaign": {"name": self.name, "seed": self.seed, "replicates": self.replicates,
                             "s0": list(self.s0), "sigma": list(self.sigma)},
                "protocol": {"equilibrate_steps": self.equilibrate_steps, "snapshot_every": self.snapshot_every,
                             "snapshots": self.snapshots, "extend_snapshots": self.extend_snapshots,
                             "max_steps": self.max_steps, "keep_states": self.keep_states,
                             "dt_sigma": self.dt_sigma},
                "simulation": sim}

    @property
    def steps(self) -> int:
        """Steps of a run that settles in its first window."""
        return self.equilibrate_steps + self.snapshots * self.snapshot_every

    @property
    def max_run_steps(self) -> int:
        """The most steps a run may take."""
        return self.max_steps if self.max_steps is not None else self.steps

    def time_step_divisor(self, sigma: float) -> int:
        """``m``: a run at ``sigma`` steps with ``dt / m`` and ``m`` times the protocol's step counts
        (1 up to ``dt_sigma``, then ``ceil(sigma / dt_sigma)``)."""
        if self.dt_sigma is None or sigma <= self.dt_sigma:
            return 1
        return int(math.ceil(sigma / self.dt_sigma - 1e-9))

    def run_seed(self, s0: float, sigma: float, replicate: int) -> int:
        """The seed of one run: a function of the campaign seed and the run's own values only,
        so that adding grid points never changes the runs already made."""
        key = [self.seed, int(round(s0 * 1e6)), int(round(sigma * 1e9)), replicate]
        return int(np.random.SeedSequence(key).generate_state(1, dtype=np.uint32)[0])

    def runs(self) -> list[RunSpec]:
        """Every run of the campaign, replicates last (so a partial sweep covers the grid first);
        the first replicate in grid order, later ones in :func:`spread_order` (so a partial
        replicate samples the whole grid)."""
        out = []
        grid = [(s0, sigma) for s0 in self.s0 for sigma in self.sigma]
        for rep in range(self.replicates):
            for s0, sigma in (grid if rep == 0 else [grid[k] for k in spread_order(len(grid))]):
                m = self.time_step_divisor(sigma)
                eq, every = m * self.equilibrate_steps, m * self.snapshot_every
                ckpt = math.gcd(every, eq) if eq else every
                p = replace(self.base, s0=s0, sigma=sigma, seed=self.run_seed(s0, sigma, rep),
                            steps=m * self.max_run_steps, initial="bilayer", types="default",
                            trajectory_every=0, checkpoint_every=ckpt, dt=self.base.dt / m)
                out.append(RunSpec(run_id=run_id(s0, sigma, rep), s0=s0, sigma=sigma, replicate=rep,
                                   params=p, equilibrate_steps=eq, snapshot_every=every, snapshots=self.snapshots,
                                   extend_snapshots=self.extend_snapshots,
                                   max_steps=None if self.max_steps is None else m * self.max_steps,
                                   keep_states=self.keep_states))
        return out


def spread_order(n: int) -> list[int]:
    """A permutation of range(n) that strides through it by the integer nearest n / golden ratio
    coprime with n, so that any prefix is spread evenly over the sequence."""
    if n <= 2:
        return list(range(n))
    target = n / ((1 + 5 ** 0.5) / 2)
    stride = min((k for k in range(1, n) if math.gcd(k, n) == 1), key=lambda k: abs(k - target))
    return [(k * stride) % n for k in range(n)]


def run_id(s0: float, sigma: float, replicate: int) -> str:
    """File-system-safe name of a run, e.g. ``s0-5.500_sigma-0.3000_r1``."""
    return f"s0-{s0:.3f}_sigma-{sigma:.4f}_r{replicate}"
